// Run kind `optimize`: free geometry by NLopt (optim/continuous.hpp), compared with the
// analytic bound and, optionally, with the best sensor set of a platform.
#include <fmt/format.h>

#include <cmath>

#include <gyroarray/geometry/platform.hpp>
#include <gyroarray/io/array_yaml.hpp>
#include <gyroarray/io/report.hpp>
#include <gyroarray/io/search_spec.hpp>
#include <gyroarray/optim/continuous.hpp>
#include <gyroarray/optim/search.hpp>

#include "run_kinds.hpp"

namespace gyroarray::batch {

using namespace gyroarray::io;

void register_optimize_kind() {
  register_run_kind("optimize", [](const YNode& run, const YNode&, PreparedRun& pr) {
    expect_optimize_keys(run, {"kind", "name", "sweep", "compare_platform", "compare_cone"});
    const OptimizeSpec os = parse_optimize_spec(run);
    const optim::GeometryProblem& gp = os.problem;
    const optim::OptimizeOptions& oo = os.options;
    const std::string& sensor = os.sensor;
    const Eigen::Vector3d sig = os.sigma_dps;
    const long long n = os.n;
    std::string compare = run.get_string("compare_platform", "");
    std::shared_ptr<optim::SearchProblem> cmp;
    if (!compare.empty()) {
      if (!gp.fixed.empty() || gp.dimension == geometry::Dimension::kPlanar)
        run["compare_platform"].fail("a platform comparison needs a spatial array without fixed sensors");
      YAML::Node spec;
      spec["platform"] = compare;
      spec["sensor"] = sensor;
      if (sensor == "triad") {
        for (int i = 0; i < 3; ++i) spec["sigma_dps"].push_back(sig(i));
      } else {
        spec["sigma_dps"] = sig(0);
      }
      cmp = std::make_shared<optim::SearchProblem>(parse_search_problem(YNode(spec, run.file(), run.path() + ".compare_platform")));
    }
    const bool compare_cone = run.get_bool("compare_cone", false);
    if (compare_cone && (sensor != "single-axis" || !gp.fixed.empty() ||
                         gp.dimension == geometry::Dimension::kPlanar))
      run["compare_cone"].fail("the cone comparison is for free single-axis sensors of a spatial array");
    pr.cost = static_cast<double>(oo.starts) * static_cast<double>(n);
    const std::size_t index = pr.index;
    pr.execute = [gp, oo, cmp, n, index, compare_cone, sig](const RunContext& ctx) {
      optim::OptimizeOptions o = oo;
      o.seed = ctx.seed * 0x9E3779B97F4A7C15ull + index;
      const optim::OptimizeResult r = optim::optimize_geometry(gp, o);
      RunOutput out;
      Group& g = out.group;
      out.group.attributes["status"] = r.status;
      g.datasets["success"] = Dataset::scalar(r.success ? 1 : 0, "1");
      g.datasets["value"] = Dataset::scalar(r.value, objective_units(gp.objective.kind), "objective at the optimum");
      if (r.bound) g.datasets["bound"] = Dataset::scalar(*r.bound, "(deg/s)^2", "d^2 / sum(1/sigma^2)");
      if (r.gap_rel) g.datasets["gap_rel"] = Dataset::scalar(*r.gap_rel, "1", "value / bound - 1");
      g.datasets["evaluations"] = Dataset::scalar(r.evaluations, "1");
      g.datasets["min_angle_violation"] = Dataset::scalar(r.min_angle_violation_deg, "deg",
                                                          "shortfall of the smallest axis angle below min_axis_angle_deg");
      std::vector<double> azel, rv, starts_v;
      for (const auto& a : r.az_el_deg) { azel.push_back(a(0)); azel.push_back(a(1)); }
      for (const auto& v : r.rotation_vectors_rad) for (int i = 0; i < 3; ++i) rv.push_back(v(i));
      if (!azel.empty()) g.datasets["az_el"] = Dataset::matrix(azel, azel.size() / 2, 2, "deg", "azimuth, elevation of each free single-axis sensor");
      if (!rv.empty()) g.datasets["rotation_vectors"] = Dataset::matrix(rv, rv.size() / 3, 3, "rad", "R_body_sensor of each free triad");
      std::string statuses;
      for (const auto& s : r.starts) {
        starts_v.push_back(s.value);
        statuses += fmt::format("start {}: {} ({} evaluations, value {:.12g})\n", s.start, s.status, s.evaluations, s.value);
      }
      g.datasets["start_values"] = Dataset::vector(starts_v, objective_units(gp.objective.kind));
      g.texts["start_statuses"] = statuses;
      double mean_sigma = std::nan("");
      if (r.success) {
        const geometry::SensorArray a = r.array();
        put_array(g, a);
        const geometry::Analysis an = geometry::analyze(a);
        put_analysis(g.group("analytic"), an);
        mean_sigma = an.mean_sigma_dps;
      }
      double platform_best = std::nan("");
      if (cmp) {
        optim::SearchOptions so;
        so.min_size = so.max_size = static_cast<int>(n);
        so.threads = ctx.threads;
        const optim::SearchSummary s = optim::exhaustive_search(*cmp, gp.objective, so);
        platform_best = s.by_size.front().best.value;
        g.datasets["platform_best_value"] = Dataset::scalar(platform_best, objective_units(gp.objective.kind),
                                                            "best set of n sensors on the comparison platform");
        g.attributes["platform_best_set"] = [&] {
          std::string l;
          for (int i : s.by_size.front().best.sites) l += (l.empty() ? "" : "; ") + cmp->sites[static_cast<std::size_t>(i)].label;
          return l;
        }();
      }
      double cone_best = std::nan(""), cone_angle = std::nan("");
      if (compare_cone) {
        // Best cone of n axes (equally spaced in azimuth) over the half-angle, 0.05 deg grid.
        for (int i = 1; i < 1800; ++i) {
          const double alpha = 0.05 * i;
          std::vector<geometry::Sensor> s;
          for (const auto& ax : geometry::cone_axes(static_cast<int>(n), alpha))
            s.push_back(geometry::single_axis_along(ax));
          const double v = optim::array_objective(gp.objective, geometry::SensorArray(s, sig(0)));
          if (std::isfinite(v) && !(v >= cone_best)) {
            cone_best = v;
            cone_angle = alpha;
          }
        }
        g.datasets["cone_best_value"] = Dataset::scalar(cone_best, objective_units(gp.objective.kind),
                                                        "best cone arrangement of n axes");
        g.datasets["cone_best_half_angle"] = Dataset::scalar(cone_angle, "deg");
      }
      out.summary = {{"n", std::to_string(n)},
                     {"objective", optim::to_string(gp.objective.kind)},
                     {"success", r.success ? "yes" : "no"},
                     {"status", r.status},
                     {"value", num(r.value)},
                     {"bound", r.bound ? num(*r.bound) : ""},
                     {"gap_rel", r.gap_rel ? num(*r.gap_rel) : ""},
                     {"mean_sigma_dps", num(mean_sigma)},
                     {"platform_best_value", cmp ? num(platform_best) : ""},
                     {"cone_best_value", compare_cone ? num(cone_best) : ""}};
      out.table = fmt::format("  {} free {} ; objective {} ; {} ({} starts, {} evaluations, {:.2f} s)\n",
                              n, gp.free.front().kind == optim::FreeKind::kTriad ? "triads" : "single-axis sensors",
                              optim::to_string(gp.objective.kind), r.status, r.starts.size(), r.evaluations, r.seconds);
      out.table += fmt::format("  value {:.12g}", r.value);
      if (r.bound) out.table += fmt::format("   bound {:.12g}   gap {:.3g}", *r.bound, r.gap_rel ? *r.gap_rel : 0.0);
      if (cmp) out.table += fmt::format("   best platform set {:.12g}", platform_best);
      if (compare_cone) out.table += fmt::format("   best cone {:.12g} (half-angle {:.2f} deg)", cone_best, cone_angle);
      out.table += "\n";
      for (std::size_t i = 0; i < r.az_el_deg.size(); ++i)
        out.table += fmt::format("    sensor {:>2}: az {:9.4f} deg  el {:9.4f} deg\n", i + 1, r.az_el_deg[i](0), r.az_el_deg[i](1));
      for (std::size_t i = 0; i < r.rotation_vectors_rad.size(); ++i)
        out.table += fmt::format("    triad {:>2}: rotation vector [{:.6f}, {:.6f}, {:.6f}] rad\n", i + 1,
                                 r.rotation_vectors_rad[i](0), r.rotation_vectors_rad[i](1), r.rotation_vectors_rad[i](2));
      return out;
    };
  });
}

}  // namespace gyroarray::batch
