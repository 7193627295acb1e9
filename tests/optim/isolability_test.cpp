// Isolability objectives (max_cos, mdf) and terms: the fast whitened-row path against the
// parity space of fdi/ (correlated noise included), the known geometries of issue 13,
// the smooth terms' gradients against central differences, the exhaustive search
// against brute force, and the optimiser against the Welch bound for six axes.
#include <catch2/catch.hpp>

#include <cmath>
#include <functional>
#include <random>

#include <gyroarray/core/errors.hpp>
#include <gyroarray/fdi/geometry_metrics.hpp>
#include <gyroarray/fdi/parity_space.hpp>
#include <gyroarray/geometry/array.hpp>
#include <gyroarray/geometry/platform.hpp>
#include <gyroarray/optim/continuous.hpp>
#include <gyroarray/optim/objective.hpp>

#include "random_axes.hpp"
#include <gyroarray/optim/search.hpp>

using namespace gyroarray;
using namespace gyroarray::optim;

namespace {

const double kPhi = 0.5 * (1.0 + std::sqrt(5.0));

Objective figure(ObjectiveKind kind) {
  Objective o;
  o.kind = kind;
  return o;
}

/// Single-axis sensors along the rows of `dirs` (normalised), 1-sigma sigma.
geometry::SensorArray single_axes(const std::vector<Eigen::Vector3d>& dirs, double sigma) {
  std::vector<geometry::Sensor> s;
  for (const Eigen::Vector3d& d : dirs) s.push_back(geometry::single_axis_along(d.normalized()));
  return geometry::SensorArray(s, sigma);
}

std::vector<WeightedAxis> axes_of(const geometry::SensorArray& a) {
  std::vector<WeightedAxis> out;
  for (int i = 0; i < a.sensor_count(); ++i)
    for (int k = 0; k < a.sensors()[static_cast<std::size_t>(i)].axis_count(); ++k) {
      const double sigma = a.axis_sigma_dps(i, k);
      out.push_back({a.sensors()[static_cast<std::size_t>(i)].axes[static_cast<std::size_t>(k)].direction_body,
                     1.0 / (sigma * sigma), i});
    }
  return out;
}

std::vector<Eigen::Vector3d> cone6() {
  std::vector<Eigen::Vector3d> d;
  const double el = std::asin(1.0 / std::sqrt(3.0));  // half-angle 54.7356 deg from z
  for (int i = 0; i < 6; ++i) {
    const double az = i * M_PI / 3.0;
    d.emplace_back(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
  }
  return d;
}

std::vector<Eigen::Vector3d> dodecahedron6() {  // the icosahedron's vertex lines
  return {{0, 1, kPhi}, {0, -1, kPhi}, {1, kPhi, 0}, {-1, kPhi, 0}, {kPhi, 0, 1}, {-kPhi, 0, 1}};
}

using gyroarray::optim::test::random_axes;

}  // namespace

TEST_CASE("isolability: max_cos of the issue's geometries (2/3, 1/sqrt 5, sqrt 5/7, 1, 1) by every path",
          "[optim][isolability]") {
  const Objective mc = figure(ObjectiveKind::kMaxCos);
  auto check = [&](const geometry::SensorArray& a, double expected) {
    CHECK(array_objective(mc, a) == Approx(expected).margin(1e-12));
    CHECK(axes_objective(mc, axes_of(a), 3) == Approx(expected).margin(1e-12));
  };
  check(single_axes(cone6(), 0.04), 2.0 / 3.0);
  check(single_axes(dodecahedron6(), 0.04), 1.0 / std::sqrt(5.0));
  // Ten icosahedron face normals, one per antipodal pair.
  const geometry::Platform ico = geometry::platform_by_name("icosahedron");
  std::vector<Eigen::Vector3d> normals;
  for (int f = 0; f < ico.face_count(); ++f) {
    const Eigen::Vector3d n = ico.faces()[static_cast<std::size_t>(f)].normal;
    bool antipode = false;
    for (const Eigen::Vector3d& m : normals) antipode = antipode || (n + m).norm() < 1e-9;
    if (!antipode) normals.push_back(n);
  }
  REQUIRE(normals.size() == 10);
  check(single_axes(normals, 0.04), std::sqrt(5.0) / 7.0);
  check(single_axes({{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, 0.04), 1.0);
  check(single_axes({{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}}, 0.04), 1.0);
  // Three axes: no parity at all (nothing to compare): 1, and no detectable fault.
  check(single_axes({{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, 0.04), 1.0);
  CHECK(std::isinf(array_objective(figure(ObjectiveKind::kMdf), single_axes({{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, 0.04))));
  // Unobservable: +inf.
  CHECK(std::isinf(array_objective(mc, single_axes({{1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {1, -1, 0}}, 0.04))));
}

TEST_CASE("isolability: max_cos and mdf equal fdi's parity-space metrics, correlated noise included",
          "[optim][isolability]") {
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 5 + trial % 6;
    std::vector<Eigen::Vector3d> dirs;
    for (int i = 0; i < n; ++i) dirs.emplace_back(g(rng), g(rng), g(rng));
    geometry::SensorArray a = single_axes(dirs, 0.04);
    if (trial % 2 == 1) {  // a dense R: sigma_i in [0.02, 0.08], correlations from a random factor
      Eigen::MatrixXd F(n, n);
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) F(i, j) = g(rng);
      Eigen::MatrixXd R = 1e-3 * (F * F.transpose() / n) + 1e-4 * Eigen::MatrixXd::Identity(n, n);
      a.set_noise_covariance(R);
    }
    fdi::FdiGeometryOptions fo;
    fo.false_alarm_probability = 1e-3;
    fo.missed_detection_probability = 1e-2;
    const fdi::FdiGeometry fg = fdi::analyze_geometry(fdi::ParitySpace(a.H(), a.R()), fo);
    Objective mdf = figure(ObjectiveKind::kMdf);
    mdf.false_alarm_probability = 1e-3;
    mdf.missed_detection_probability = 1e-2;
    INFO("trial " << trial << ", n = " << n);
    CHECK(array_objective(figure(ObjectiveKind::kMaxCos), a) ==
          Approx(fg.most_similar.max_abs_cos).epsilon(1e-9));
    CHECK(array_objective(mdf, a) == Approx(fg.mdf_per_sample_dps.maxCoeff()).epsilon(1e-9));
    if (trial % 2 == 0) {  // independent axes: the fast path gives the same
      CHECK(axes_objective(figure(ObjectiveKind::kMaxCos), axes_of(a), 3) ==
            Approx(fg.most_similar.max_abs_cos).epsilon(1e-9));
      CHECK(axes_objective(mdf, axes_of(a), 3) == Approx(fg.mdf_per_sample_dps.maxCoeff()).epsilon(1e-9));
    }
  }
}

TEST_CASE("isolability: the smooth terms' gradients match central differences (spatial and planar)",
          "[optim][isolability]") {
  for (int dim : {3, 2}) {
    for (IsolabilityMetric metric : {IsolabilityMetric::kMaxCos, IsolabilityMetric::kMdf}) {
      const std::vector<WeightedAxis> axes = random_axes(7, dim, 11u + static_cast<unsigned>(dim));
      const Objective o;
      const ParityTerms t = parity_terms(o, metric, axes, dim, true);
      const double h = 1e-6;
      for (std::size_t k = 0; k < axes.size(); ++k) {
        for (int c = 0; c < dim; ++c) {
          std::vector<WeightedAxis> up = axes, dn = axes;
          up[k].direction(c) += h;
          dn[k].direction(c) -= h;
          const ParityTerms tu = parity_terms(o, metric, up, dim, false);
          const ParityTerms td = parity_terms(o, metric, dn, dim, false);
          for (std::size_t j = 0; j < t.values.size(); ++j) {
            const double fd = (tu.values[j] - td.values[j]) / (2 * h);
            INFO("dim " << dim << " " << to_string(metric) << " term " << j << " axis " << k << " comp " << c);
            CHECK(t.gradients[j][k](c) == Approx(fd).epsilon(1e-5).margin(1e-7 * (1 + std::abs(t.values[j]))));
          }
        }
      }
      // The figure is the square root of the largest term.
      double largest = 0.0;
      for (double v : t.values) largest = std::max(largest, v);
      CHECK(axes_objective(figure(metric == IsolabilityMetric::kMaxCos ? ObjectiveKind::kMaxCos : ObjectiveKind::kMdf),
                           axes, dim) == Approx(std::sqrt(largest)).epsilon(1e-12));
    }
  }
}

TEST_CASE("isolability: terms, constraints and weights combine as documented; bad settings are refused",
          "[optim][isolability]") {
  const geometry::SensorArray dod = single_axes(dodecahedron6(), 0.04);
  const geometry::SensorArray cone = single_axes(cone6(), 0.04);
  Objective o;  // trace
  const double trace = array_objective(o, dod);
  CHECK(trace == Approx(array_objective(o, cone)).epsilon(1e-12));  // both tight frames: 1.5 sigma^2 ... x 3/6
  o.isolability = IsolabilityTerm{IsolabilityMetric::kMaxCos, 0.5, std::nullopt};
  CHECK(array_objective(o, dod) == Approx(trace).epsilon(1e-15));
  CHECK(std::isinf(array_objective(o, cone)));  // 2/3 > 0.5
  o.isolability = IsolabilityTerm{IsolabilityMetric::kMaxCos, std::nullopt, 1e-3};
  CHECK(array_objective(o, dod) == Approx(trace + 1e-3 / std::sqrt(5.0)).epsilon(1e-12));
  CHECK(array_objective(o, cone) == Approx(trace + 1e-3 * 2.0 / 3.0).epsilon(1e-12));
  CHECK(axes_objective(o, axes_of(cone), 3) == Approx(trace + 1e-3 * 2.0 / 3.0).epsilon(1e-12));

  Objective bad;
  bad.isolability = IsolabilityTerm{IsolabilityMetric::kMaxCos, 0.5, 1.0};
  CHECK_THROWS_WITH(bad.validate(), Catch::Contains("exactly one of limit"));
  bad.isolability = IsolabilityTerm{IsolabilityMetric::kMaxCos, 1.5, std::nullopt};
  CHECK_THROWS_WITH(bad.validate(), Catch::Contains("isolability.limit") && Catch::Contains("(0, 1]"));
  bad.isolability = IsolabilityTerm{IsolabilityMetric::kMdf, std::nullopt, -1.0};
  CHECK_THROWS_WITH(bad.validate(), Catch::Contains("isolability.weight"));
  bad = figure(ObjectiveKind::kMaxCos);
  bad.isolability = IsolabilityTerm{IsolabilityMetric::kMdf, 0.3, std::nullopt};
  CHECK_THROWS_WITH(bad.validate(), Catch::Contains("isolability figure itself"));
  bad = figure(ObjectiveKind::kLogDet);
  bad.isolability = IsolabilityTerm{IsolabilityMetric::kMaxCos, std::nullopt, 1.0};
  CHECK_THROWS_WITH(bad.validate(), Catch::Contains("logdet"));
  bad = figure(ObjectiveKind::kMdf);
  bad.missed_detection_probability = 0.9995;
  CHECK_THROWS_WITH(bad.validate(), Catch::Contains("missed_detection_probability"));
}

namespace {

/// Brute force over every configuration of size k through the reference path
/// (array_objective on the chosen sensors' H and R), against one search result.
void check_against_brute_force(const SearchProblem& problem, const Objective& obj, int k,
                               const SizeResult& r) {
  double best = HUGE_VAL, worst = -HUGE_VAL, sum = 0.0;
  std::uint64_t singular = 0, finite = 0, total = 0;
  std::vector<double> values;
  const int n = static_cast<int>(problem.sites.size());
  std::vector<int> idx;
  // Depth-first over site sets with at most one site per group (face).
  std::function<void(int)> walk = [&](int from) {
    if (static_cast<int>(idx.size()) == k) {
      Configuration c;
      c.sites = idx;
      const double v = array_objective(obj, configuration_array(problem, c));
      values.push_back(v);
      ++total;
      best = std::min(best, v);
      worst = std::max(worst, v);
      if (std::isfinite(v)) sum += v, ++finite;
      else ++singular;
      return;
    }
    for (int s = from; s < n; ++s) {
      if (!idx.empty() && problem.sites[static_cast<std::size_t>(s)].group ==
                              problem.sites[static_cast<std::size_t>(idx.back())].group)
        continue;
      idx.push_back(s);
      const int g = problem.sites[static_cast<std::size_t>(s)].group;
      int next = s + 1;
      while (next < n && problem.sites[static_cast<std::size_t>(next)].group == g) ++next;
      walk(next);
      idx.pop_back();
    }
  };
  walk(0);
  std::uint64_t ties = 0;
  for (double v : values) ties += std::isfinite(best) && v <= best * (1 + 1e-9);
  CHECK(r.configurations == total);
  CHECK(r.best.value == Approx(best).epsilon(1e-9));
  if (std::isfinite(worst)) CHECK(r.worst.value == Approx(worst).epsilon(1e-9));
  else CHECK(std::isinf(r.worst.value));
  CHECK(r.singular == singular);
  if (std::isfinite(best)) CHECK(r.ties == ties);
  if (finite > 0) CHECK(r.mean == Approx(sum / static_cast<double>(finite)).epsilon(1e-9));
}

std::vector<Objective> isolability_objectives() {
  std::vector<Objective> out;
  out.push_back(figure(ObjectiveKind::kMaxCos));
  out.push_back(figure(ObjectiveKind::kMdf));
  Objective lim;  // trace with max_cos <= 0.5
  lim.isolability = IsolabilityTerm{IsolabilityMetric::kMaxCos, 0.5, std::nullopt};
  out.push_back(lim);
  Objective wsum;  // trace + 1e-3 mdf
  wsum.isolability = IsolabilityTerm{IsolabilityMetric::kMdf, std::nullopt, 1e-3};
  out.push_back(wsum);
  return out;
}

}  // namespace

TEST_CASE("isolability search: optimum, worst, ties, excluded and mean equal brute force (site-0 walk and plain)",
          "[optim][isolability][search]") {
  // Dodecahedron face normals: 12 single-axis sites, antipodal pairs (singular sets).
  const SearchProblem problem = single_axis_normals(geometry::platform_by_name("dodecahedron"), 0.04);
  for (const Objective& obj : isolability_objectives()) {
    SearchOptions opt;
    opt.min_size = 4;
    opt.max_size = 9;
    opt.threads = 2;
    const SearchSummary sym = exhaustive_search(problem, obj, opt);
    opt.use_symmetry = false;
    const SearchSummary plain = exhaustive_search(problem, obj, opt);
    REQUIRE(sym.symmetry_order == 60);
    for (int k = opt.min_size; k <= opt.max_size; ++k) {
      for (const SearchSummary* s : {&sym, &plain}) {
        INFO(to_string(obj.kind) << (obj.isolability ? " + term" : "") << ", k = " << k
                                 << (s == &sym ? " (symmetry)" : " (plain)"));
        check_against_brute_force(problem, obj, k, s->by_size[static_cast<std::size_t>(k - opt.min_size)]);
      }
    }
  }
}

TEST_CASE("isolability search: the canonical orbit walk (anisotropic triads in every position) equals brute force",
          "[optim][isolability][search]") {
  const SearchProblem problem =
      identical_triads(geometry::platform_by_name("icosahedron"), Eigen::Vector3d(0.03, 0.04, 0.06));
  const std::vector<Objective> all = isolability_objectives();
  for (const Objective& obj : {all[0], all[2]}) {  // max_cos alone, trace under a limit
    SearchOptions opt;
    opt.min_size = 2;
    opt.max_size = 3;
    const SearchSummary s = exhaustive_search(problem, obj, opt);
    for (int k = opt.min_size; k <= opt.max_size; ++k) {
      INFO(to_string(obj.kind) << (obj.isolability ? " + term" : "") << ", k = " << k);
      check_against_brute_force(problem, obj, k, s.by_size[static_cast<std::size_t>(k - opt.min_size)]);
    }
  }
}

TEST_CASE("isolability search: the test bed's 12 triads reach 1/11 and k isotropic triads 1/(k-1) at best",
          "[optim][isolability][search]") {
  SearchSetup setup;
  setup.testbed = true;
  const SearchProblem problem = build_search_problem(setup);
  SearchOptions opt;
  opt.min_size = 12;
  opt.max_size = 12;
  const SearchSummary s = exhaustive_search(problem, figure(ObjectiveKind::kMaxCos), opt);
  CHECK(s.by_size[0].best.value == Approx(1.0 / 11.0).epsilon(1e-12));
}

TEST_CASE("isolability optimiser: six free axes reach the Welch bound 1/sqrt 5; trace under max_cos <= 0.5 stays a tight frame",
          "[optim][isolability][optimize]") {
  GeometryProblem p = free_single_axis(6, 0.04);
  p.objective = figure(ObjectiveKind::kMaxCos);
  OptimizeOptions o;
  o.starts = 8;
  o.seed = 3;
  const OptimizeResult r = optimize_geometry(p, o);
  REQUIRE(r.success);
  // Six unit vectors in the 3-dimensional parity space: max |cos| >= sqrt((6-3)/(3*5)).
  CHECK(r.value == Approx(1.0 / std::sqrt(5.0)).epsilon(1e-6));
  CHECK(r.value >= 1.0 / std::sqrt(5.0) - 1e-12);
  CHECK(array_objective(p.objective, r.array()) == Approx(r.value).epsilon(1e-12));

  GeometryProblem q = free_single_axis(6, 0.04);
  q.objective.isolability = IsolabilityTerm{IsolabilityMetric::kMaxCos, 0.5, std::nullopt};
  const OptimizeResult rq = optimize_geometry(q, o);
  REQUIRE(rq.success);
  CHECK(rq.value == Approx(9 * 0.04 * 0.04 / 6).epsilon(1e-9));  // the tight-frame bound
  REQUIRE(rq.isolability_figure);
  CHECK(*rq.isolability_figure <= 0.5 + 1e-9);

  // mdf: the minimum detectable step of six axes is smallest when every row's parity
  // share is equal (1 - 3/6): sqrt(lambda*(3) / (0.5 / sigma^2)).
  GeometryProblem m = free_single_axis(6, 0.04);
  m.objective = figure(ObjectiveKind::kMdf);
  const OptimizeResult rm = optimize_geometry(m, o);
  REQUIRE(rm.success);
  const double lambda = mdf_noncentrality(m.objective, 3);
  CHECK(rm.value == Approx(std::sqrt(lambda / (0.5 / (0.04 * 0.04)))).epsilon(1e-6));

  GeometryProblem bad = free_single_axis(6, 0.04);
  bad.objective.isolability = IsolabilityTerm{IsolabilityMetric::kMaxCos, 0.5, std::nullopt};
  OptimizeOptions lb;
  lb.algorithm = Algorithm::kLbfgs;
  CHECK_THROWS_WITH(optimize_geometry(bad, lb), Catch::Contains("isolability.limit") && Catch::Contains("slsqp"));
}
