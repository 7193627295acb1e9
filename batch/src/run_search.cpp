// Run kind `exhaustive_search`: the exact best and worst sensor sets on a platform for
// every array size, their ties and the distribution of the objective (optim/search.hpp).
#include <fmt/format.h>

#include <chrono>
#include <cmath>

#include <gyroarray/geometry/platform.hpp>
#include <gyroarray/io/report.hpp>
#include <gyroarray/io/search_spec.hpp>
#include <gyroarray/optim/search.hpp>

#include "run_kinds.hpp"

namespace gyroarray::batch {

using namespace gyroarray::io;

namespace {

std::string sites_label(const optim::SearchProblem& p, const optim::Configuration& c) {
  std::string s;
  for (int i : c.sites) s += (s.empty() ? "" : "; ") + p.sites[static_cast<std::size_t>(i)].label;
  return s;
}

RunOutput search_output(const optim::SearchPlan& plan, const optim::SearchSummary& sum) {
  RunOutput out;
  const optim::SearchProblem& problem = plan.problem();
  const std::string units = objective_units(sum.objective);
  Group& b = out.group.group("by_size");
  std::vector<double> size, configs, evaluated, singular, best, worst, ties, all_tie, mean, q1, med, q3,
      q1lo, q1hi, medlo, medhi, q3lo, q3hi, best_sigma, best_im;
  std::string best_sets, worst_sets;
  out.table = fmt::format("  {} ; objective {} ; {} configurations, symmetry order {}, {:.2f} s\n",
                          sum.description, optim::to_string(sum.objective), sum.configurations,
                          sum.symmetry_order, sum.seconds);
  out.table += fmt::format("  {:>3} {:>14} {:>12} {:>9} {:>12} {:>12} {:>8} {:>12} {:>12}  {}\n", "k",
                           "configs", "best", "ties", "mean 1-sig", "IM %", "all tie", "median",
                           "worst", "best set");
  for (const auto& r : sum.by_size) {
    size.push_back(r.size);
    configs.push_back(static_cast<double>(r.configurations));
    evaluated.push_back(static_cast<double>(r.evaluated));
    singular.push_back(static_cast<double>(r.singular));
    best.push_back(r.best.value);
    worst.push_back(r.worst.value);
    ties.push_back(static_cast<double>(r.ties));
    all_tie.push_back(r.all_tie ? 1.0 : 0.0);
    mean.push_back(r.mean);
    q1.push_back(r.q1.estimate);
    med.push_back(r.median.estimate);
    q3.push_back(r.q3.estimate);
    q1lo.push_back(r.q1.lower);
    q1hi.push_back(r.q1.upper);
    medlo.push_back(r.median.lower);
    medhi.push_back(r.median.upper);
    q3lo.push_back(r.q3.lower);
    q3hi.push_back(r.q3.upper);
    double sigma = std::nan(""), im = std::nan("");
    if (std::isfinite(r.best.value)) {
      const geometry::Analysis a = geometry::analyze(optim::configuration_array(problem, r.best));
      sigma = a.mean_sigma_dps;
      // IM against one sensor of the first site (thesis (5.3)).
      const optim::Site& s0 = problem.sites.front();
      const int n0 = s0.sensor_model.axis_count();
      const double ref = s0.sigma_xyz_dps.head(n0).mean();
      im = geometry::improvement_percent(ref, sigma);
    }
    best_sigma.push_back(sigma);
    best_im.push_back(im);
    best_sets += fmt::format("k={}: {}\n", r.size, sites_label(problem, r.best));
    worst_sets += fmt::format("k={}: {}\n", r.size, sites_label(problem, r.worst));
    out.table += fmt::format("  {:>3} {:>14} {:>12.6g} {:>9} {:>12.6g} {:>12.2f} {:>8} {:>12.6g} {:>12.6g}  {}\n",
                             r.size, r.configurations, r.best.value, r.ties, sigma, im,
                             r.all_tie ? "yes" : "no", r.median.estimate, r.worst.value,
                             sites_label(problem, r.best).substr(0, 60));
  }
  b.datasets["size"] = Dataset::vector(size, "1", "array size k");
  b.datasets["configurations"] = Dataset::vector(configs, "1");
  b.datasets["evaluated"] = Dataset::vector(evaluated, "1", "enumerated (fewer with symmetry)");
  b.datasets["singular"] = Dataset::vector(singular, "1");
  b.datasets["best_value"] = Dataset::vector(best, units, "objective of the optimum");
  b.datasets["worst_value"] = Dataset::vector(worst, units);
  b.datasets["ties"] = Dataset::vector(ties, "1", "configurations tying with the optimum");
  b.datasets["all_tie"] = Dataset::vector(all_tie, "1", "1 when every configuration ties");
  b.datasets["mean_value"] = Dataset::vector(mean, units, "over the non-singular configurations");
  b.datasets["q1"] = Dataset::vector(q1, units, "lower quartile (bin midpoint; see q1_lower/upper)");
  b.datasets["median"] = Dataset::vector(med, units);
  b.datasets["q3"] = Dataset::vector(q3, units);
  b.datasets["q1_lower"] = Dataset::vector(q1lo, units);
  b.datasets["q1_upper"] = Dataset::vector(q1hi, units);
  b.datasets["median_lower"] = Dataset::vector(medlo, units);
  b.datasets["median_upper"] = Dataset::vector(medhi, units);
  b.datasets["q3_lower"] = Dataset::vector(q3lo, units);
  b.datasets["q3_upper"] = Dataset::vector(q3hi, units);
  b.datasets["best_mean_sigma"] = Dataset::vector(best_sigma, "deg/s", "mean 1-sigma of the optimum");
  b.datasets["best_improvement"] = Dataset::vector(best_im, "%", "IM (5.3) of the optimum");
  b.texts["best_sets"] = best_sets;
  b.texts["worst_sets"] = worst_sets;
  out.group.attributes["description"] = sum.description;
  out.group.attributes["objective"] = optim::to_string(sum.objective);
  out.group.attributes["symmetry_order"] = std::to_string(sum.symmetry_order);
  out.group.datasets["configurations"] = Dataset::scalar(static_cast<double>(sum.configurations), "1");
  if (!sum.by_size.empty() && std::isfinite(sum.by_size.back().best.value)) {
    const geometry::SensorArray a = optim::configuration_array(problem, sum.by_size.back().best);
    std::vector<double> h;
    for (Eigen::Index r = 0; r < a.H().rows(); ++r)
      for (Eigen::Index c = 0; c < a.H().cols(); ++c) h.push_back(a.H()(r, c));
    out.group.datasets["best_H"] = Dataset::matrix(h, static_cast<std::uint64_t>(a.rows()), 3, "1",
                                                   "H of the optimum at the largest size");
  }
  std::string tie_note;
  if (sum.all_tie()) {
    tie_note =
        "every configuration of every size ties with the optimum (within the tie tolerance): no "
        "set is better than another. For identical isotropic triads H^T R^-1 H = (k/sigma^2) I "
        "for any orientations, so trace(P) = 3 sigma^2/k whichever faces are used "
        "(REFERENCE.md section 2); a 'best set' would be arbitrary.";
  } else {
    for (const auto& r : sum.by_size)
      if (r.ties > 1)
        tie_note += fmt::format("{}k={}: {} tie{}", tie_note.empty() ? "" : "; ", r.size, r.ties,
                                r.all_tie ? " (all of them)" : "");
  }
  out.group.attributes["tie_report"] = tie_note;
  if (!tie_note.empty()) out.table += "  ties with the optimum: " + tie_note + "\n";
  out.summary = {{"description", sum.description},
                 {"objective", optim::to_string(sum.objective)},
                 {"configurations", std::to_string(sum.configurations)},
                 {"all_tie", sum.all_tie() ? "yes" : "no"},
                 {"symmetry_order", std::to_string(sum.symmetry_order)}};
  if (!sum.by_size.empty()) {
    out.summary.emplace_back("max_k", std::to_string(sum.by_size.back().size));
    out.summary.emplace_back("best_value_at_max_k", num(sum.by_size.back().best.value));
    out.summary.emplace_back("best_mean_sigma_at_max_k_dps", num(best_sigma.back()));
  }
  return out;
}

}  // namespace

void register_search_kind() {
  register_run_kind("exhaustive_search", [](const YNode& run, const YNode&, PreparedRun& pr) {
    expect_search_keys(run, {"kind", "name", "sweep"});
    const SearchSpec spec = parse_search_spec(run);
    const optim::SearchProblem& problem = spec.problem;
    const optim::Objective& obj = spec.objective;
    const optim::SearchOptions& so = spec.options;
    auto plan = [&] {
      try {
        return std::make_shared<const optim::SearchPlan>(problem, obj, so);
      } catch (const InvalidInput& e) {
        run.fail(e.what());
      }
    }();
    pr.cost = static_cast<double>(plan->unit_count());
    // Split hooks (MPI): units are the search's own work units; any split merges to the
    // same partial, so combine() gives exactly execute()'s output.
    auto plan_for = [plan](const RunContext& ctx) {
      optim::SearchOptions o = plan->options();
      o.threads = ctx.threads;
      return std::make_shared<const optim::SearchPlan>(plan->problem(), plan->objective(), o);
    };
    pr.units = plan->unit_count();
    pr.execute_units = [plan_for](const RunContext& ctx, std::uint64_t b, std::uint64_t e) {
      return optim::serialize_partial(plan_for(ctx)->evaluate(b, e));
    };
    pr.combine = [plan_for](const RunContext& ctx, const std::vector<std::string>& parts) {
      const auto t0 = std::chrono::steady_clock::now();
      const auto run_plan = plan_for(ctx);
      optim::SearchPartial all;
      for (const std::string& part : parts) run_plan->merge(all, optim::deserialize_partial(part));
      if (all.unit_begin != 0 || all.unit_end != run_plan->unit_count())
        throw InvalidInput("exhaustive_search: the partial results do not cover every work unit");
      optim::SearchSummary sum = run_plan->finalize(all);
      sum.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      return search_output(*run_plan, sum);
    };
    pr.execute = [plan](const RunContext& ctx) {
      optim::SearchOptions o = plan->options();
      o.threads = ctx.threads;
      if (ctx.progress) {
        o.progress = [p = ctx.progress](const optim::SearchProgress& s) {
          p(s.configurations_total > 0 ? s.configurations_done / s.configurations_total : 0.0);
        };
      }
      const auto t0 = std::chrono::steady_clock::now();
      const optim::SearchPlan run_plan(plan->problem(), plan->objective(), o);
      const optim::SearchPartial all = run_plan.evaluate(0, run_plan.unit_count());
      optim::SearchSummary sum = run_plan.finalize(all);
      sum.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      return search_output(run_plan, sum);
    };
  });
}

}  // namespace gyroarray::batch
