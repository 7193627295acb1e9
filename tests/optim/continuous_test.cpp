// Continuous NLopt optimisation of free geometries: gradients through the
// parametrisation, the analytic bounds (tight frames), constraints, fault tolerance
// against cone arrangements, and failure handling.
#include <catch2/catch.hpp>

#include <cmath>
#include <thread>
#include <vector>

#include <nlopt.hpp>

#include <gyroarray/core/errors.hpp>
#include <gyroarray/core/units.hpp>
#include <gyroarray/geometry/array.hpp>
#include <gyroarray/geometry/platform.hpp>
#include <gyroarray/optim/continuous.hpp>
#include <gyroarray/optim/search.hpp>

using namespace gyroarray;
using namespace gyroarray::optim;

namespace {
GeometryProblem mixed_problem(ObjectiveKind kind, geometry::Dimension dim) {
  GeometryProblem p;
  p.dimension = dim;
  p.objective.kind = kind;
  p.objective.weights = Eigen::Vector3d(1.0, 3.0, 0.5);
  for (int i = 0; i < 4; ++i) {
    FreeSensor s;
    s.sigma_xyz_dps = Eigen::Vector3d::Constant(0.5 + 0.3 * i);
    p.free.push_back(s);
  }
  if (dim == geometry::Dimension::kSpatial) {
    FreeSensor t;
    t.kind = FreeKind::kTriad;
    t.sigma_xyz_dps = Eigen::Vector3d(0.03, 0.04, 0.06) * 20;
    p.free.push_back(t);
    p.fixed.push_back({geometry::single_axis_az_el(10, 20), Eigen::Vector3d::Constant(0.9)});
  } else {
    p.fixed.push_back({geometry::planar_axis(20), Eigen::Vector3d::Constant(0.9)});
  }
  return p;
}

std::vector<double> test_point(const GeometryProblem& p) {
  std::vector<double> x;
  double v = 0.3;
  for (const FreeSensor& s : p.free) {
    const int n = s.kind == FreeKind::kTriad ? 3 : (p.dimension == geometry::Dimension::kPlanar ? 1 : 2);
    for (int i = 0; i < n; ++i) {
      x.push_back(v);
      v = std::fmod(v * 3.7 + 0.9, 2.5) - 0.6;
    }
  }
  return x;
}
}  // namespace

TEST_CASE("continuous: d R / d r of the rotation vector matches central differences",
          "[optim][continuous][gradient]") {
  for (const Eigen::Vector3d& r : {Eigen::Vector3d(0.3, -0.2, 0.7), Eigen::Vector3d(2.5, 1.0, -0.4),
                                   Eigen::Vector3d(1e-12, 0, 0), Eigen::Vector3d(0, 0, 3.1)}) {
    const auto dR = rotation_derivatives(r);
    const double h = 1e-6;
    for (int i = 0; i < 3; ++i) {
      const Eigen::Vector3d e = h * Eigen::Vector3d::Unit(i);
      const Eigen::Matrix3d fd =
          (geometry::rotation_from_vector(r + e) - geometry::rotation_from_vector(r - e)) / (2 * h);
      CHECK((fd - dR[static_cast<std::size_t>(i)]).norm() < 1e-8);
    }
  }
}

TEST_CASE("continuous: gradients through az/el, planar angles and triad rotation vectors match central differences",
          "[optim][continuous][gradient]") {
  for (auto dim : {geometry::Dimension::kSpatial, geometry::Dimension::kPlanar}) {
    for (ObjectiveKind k : {ObjectiveKind::kTrace, ObjectiveKind::kLogDet, ObjectiveKind::kMaxEigenvalue,
                            ObjectiveKind::kWeightedTrace, ObjectiveKind::kFaultTolerant}) {
      const GeometryProblem p = mixed_problem(k, dim);
      const std::vector<double> x = test_point(p);
      std::vector<double> g;
      const double v = geometry_objective(p, x, &g);
      REQUIRE(std::isfinite(v));
      const double h = 1e-6;
      for (std::size_t i = 0; i < x.size(); ++i) {
        auto xp = x, xm = x;
        xp[i] += h;
        xm[i] -= h;
        const double fd = (geometry_objective(p, xp, nullptr) - geometry_objective(p, xm, nullptr)) / (2 * h);
        INFO("objective " << to_string(k) << " dim " << static_cast<int>(dim) << " variable " << i);
        CHECK(g[i] == Approx(fd).epsilon(1e-6).margin(1e-8 * std::abs(v)));
      }
    }
  }
}

TEST_CASE("continuous: N equal single-axis sensors reach 9 sigma^2/N to 1e-9 for N = 3..24",
          "[optim][continuous][bound]") {
  const double sigma = 0.04;
  for (Algorithm a : {Algorithm::kSlsqp, Algorithm::kLbfgs})
  for (int n = 3; n <= 24; ++n) {
    OptimizeOptions o;
    o.algorithm = a;
    o.starts = 3;
    const OptimizeResult r = optimize_geometry(free_single_axis(n, sigma), o);
    INFO(to_string(a) << " N = " << n << " value " << r.value << " status " << r.status);
    REQUIRE(r.success);
    REQUIRE(r.bound);
    CHECK(*r.bound == Approx(9 * sigma * sigma / n).epsilon(1e-14));
    CHECK(*r.gap_rel < 1e-9);
    CHECK(*r.gap_rel > -1e-12);
    // The result reads back as an array with the same precision.
    CHECK(geometry::analyze(r.array()).trace == Approx(r.value).epsilon(1e-12));
  }
}

TEST_CASE("continuous: N = 6 reproduces the dodecahedron's trace 1.5 sigma^2 (SLSQP and MLSL)",
          "[optim][continuous][bound]") {
  const double sigma = 1.0;
  // The dodecahedron's face normals (one per antipodal pair) as the reference.
  const geometry::Platform d = geometry::dodecahedron();
  std::vector<geometry::Sensor> normals;
  for (int f = 0; f < d.face_count(); ++f)
    if (d.faces()[static_cast<std::size_t>(f)].normal.z() > 1e-9 ||
        (std::abs(d.faces()[static_cast<std::size_t>(f)].normal.z()) < 1e-9 &&
         d.faces()[static_cast<std::size_t>(f)].normal.y() > 0))
      normals.push_back(geometry::single_axis_along(d.faces()[static_cast<std::size_t>(f)].normal));
  REQUIRE(normals.size() == 6);
  CHECK(geometry::analyze(geometry::SensorArray(normals, sigma)).trace == Approx(1.5).epsilon(1e-12));
  for (Algorithm a : {Algorithm::kSlsqp, Algorithm::kMlsl}) {
    OptimizeOptions o;
    o.algorithm = a;
    o.starts = a == Algorithm::kMlsl ? 2 : 4;
    o.max_evaluations = 3000;
    const OptimizeResult r = optimize_geometry(free_single_axis(6, sigma), o);
    INFO(to_string(a) << ": " << r.status);
    CHECK(r.value == Approx(1.5).epsilon(1e-9));
  }
}

TEST_CASE("continuous: the planar pair's optimum is 90 deg apart with PI = 8 for sigma 2, 2",
          "[optim][continuous][planar]") {
  const OptimizeResult r =
      optimize_geometry(free_single_axis(2, 2.0, geometry::Dimension::kPlanar), {});
  CHECK(r.value == Approx(8.0).epsilon(1e-10));
  REQUIRE(r.az_el_deg.size() == 2);
  const double diff = std::abs(std::remainder(r.az_el_deg[0](1) - r.az_el_deg[1](1), 180.0));
  CHECK(diff == Approx(90.0).epsilon(1e-6));
}

TEST_CASE("continuous: anisotropic free triads are at least as good as the best icosahedron configuration",
          "[optim][continuous][aniso]") {
  const Eigen::Vector3d sig(0.03, 0.04, 0.06);
  SearchOptions so;
  so.max_size = 4;
  const SearchSummary s = exhaustive_search(identical_triads(geometry::icosahedron(), sig), {}, so);
  OptimizeOptions o;
  o.starts = 6;
  for (int k = 1; k <= 4; ++k) {
    const OptimizeResult r = optimize_geometry(free_triads(k, sig), o);
    const double ico = s.by_size[static_cast<std::size_t>(k - 1)].best.value;
    INFO("k = " << k << " free " << r.value << " icosahedron " << ico << " bound " << *r.bound);
    CHECK(r.value <= ico * (1.0 + 1e-9));
    CHECK(r.value >= *r.bound * (1.0 - 1e-12));
    CHECK(r.rotation_vectors_rad.size() == static_cast<std::size_t>(k));
  }
}

TEST_CASE("continuous: optimised fault tolerance beats the best cone after any single loss, N = 4..8",
          "[optim][continuous][fault]") {
  Objective fault;
  fault.kind = ObjectiveKind::kFaultTolerant;
  for (int n = 4; n <= 8; ++n) {
    // Best cone: scan the half-angle (0.05 deg steps), all N axes equally spaced.
    double cone_best = HUGE_VAL, cone_alpha = 0;
    for (double alpha = 1.0; alpha < 90.0; alpha += 0.05) {
      std::vector<WeightedAxis> axes;
      const auto dirs = geometry::cone_axes(n, alpha);
      for (int i = 0; i < n; ++i) axes.push_back({dirs[static_cast<std::size_t>(i)], 1.0, i});
      const double v = axes_objective(fault, axes, 3);
      if (v < cone_best) cone_best = v, cone_alpha = alpha;
    }
    GeometryProblem p = free_single_axis(n, 1.0);
    p.objective = fault;
    OptimizeOptions o;
    o.starts = 6;
    const OptimizeResult r = optimize_geometry(p, o);
    INFO("N = " << n << " optimised " << r.value << " best cone " << cone_best << " at "
                << cone_alpha << " deg; " << r.status);
    CHECK(r.value <= cone_best * (1.0 + 1e-9));
    CHECK(array_objective(fault, r.array()) == Approx(r.value).epsilon(1e-10));
  }
}

TEST_CASE("continuous: elevation band, minimum angle and fixed sensors are respected",
          "[optim][continuous][constraints]") {
  GeometryProblem p = free_single_axis(5, 0.04);
  p.min_elevation_deg = 10.0;
  p.max_elevation_deg = 60.0;
  p.min_axis_angle_deg = 40.0;
  p.fixed.push_back({geometry::single_axis_az_el(0, 90, "fixed up"), Eigen::Vector3d::Constant(0.04)});
  for (Algorithm a : {Algorithm::kSlsqp, Algorithm::kMma, Algorithm::kIsres}) {
    OptimizeOptions o;
    o.algorithm = a;
    o.starts = 3;
    const OptimizeResult r = optimize_geometry(p, o);
    INFO(to_string(a) << ": " << r.status);
    REQUIRE(r.success);
    for (const auto& ae : r.az_el_deg) {
      CHECK(ae(1) >= 10.0 - 1e-6);
      CHECK(ae(1) <= 60.0 + 1e-6);
    }
    // Accepted points meet (a_r . a_q)^2 <= cos^2(40 deg) + 1e-9; d cos^2(t)/dt = -sin(2t),
    // so the angle falls short by at most 1e-9 / sin(80 deg) rad.
    REQUIRE(r.smallest_axis_angle_deg);
    CHECK(r.min_angle_violation_deg <= rad_to_deg(1e-9 / std::sin(deg_to_rad(80.0))));
    CHECK(*r.smallest_axis_angle_deg >= 40.0 - rad_to_deg(1e-9 / std::sin(deg_to_rad(80.0))));
    const geometry::SensorArray arr = r.array();
    CHECK(arr.sensors().back().name == "fixed up");
    for (int i = 0; i < arr.rows(); ++i)
      for (int j = i + 1; j < arr.rows(); ++j)
        CHECK(std::abs(arr.H().row(i).dot(arr.H().row(j))) <= std::cos(deg_to_rad(40.0)) + 1e-6);
    CHECK(r.value >= *r.bound * (1.0 - 1e-12));
  }
}

TEST_CASE("continuous: the same seed gives the same geometry; NLopt trouble becomes a status",
          "[optim][continuous][robust]") {
  OptimizeOptions o;
  o.seed = 42;
  o.starts = 2;
  const OptimizeResult a = optimize_geometry(free_single_axis(7, 0.04), o);
  const OptimizeResult b = optimize_geometry(free_single_axis(7, 0.04), o);
  CHECK(a.parameters == b.parameters);
  CHECK(a.value == b.value);
  // A time limit that stops at once: a status, no exception.
  o.max_seconds = 1e-9;
  o.max_evaluations = 10;
  const OptimizeResult c = optimize_geometry(free_single_axis(7, 0.04), o);
  CHECK_FALSE(c.starts.empty());
  CHECK_FALSE(c.starts[0].status.empty());
  GeometryProblem p = free_single_axis(4, 0.04);
  p.min_axis_angle_deg = 30;
  OptimizeOptions lb;
  lb.algorithm = Algorithm::kLbfgs;
  CHECK_THROWS_AS(optimize_geometry(p, lb), InvalidInput);
  p.min_axis_angle_deg = 95;
  CHECK_THROWS_WITH(p.validate(), Catch::Contains("min_axis_angle_deg"));
}

TEST_CASE("continuous: DIRECT and ISRES with polishing reach the N = 4 bound", "[optim][continuous][global]") {
  for (Algorithm a : {Algorithm::kDirect, Algorithm::kIsres}) {
    OptimizeOptions o;
    o.algorithm = a;
    o.max_evaluations = 2000;
    const OptimizeResult r = optimize_geometry(free_single_axis(4, 1.0), o);
    INFO(to_string(a) << ": " << r.status);
    CHECK(r.value == Approx(9.0 / 4.0).epsilon(1e-9));
  }
}

namespace {
/// A short ISRES run of NLopt itself in the calling thread: it draws from this thread's
/// NLopt random stream, so its result fingerprints the state of that stream.
std::vector<double> raw_isres_fingerprint() {
  nlopt::opt opt(nlopt::GN_ISRES, 2);
  opt.set_lower_bounds({-1.0, -1.0});
  opt.set_upper_bounds({1.0, 1.0});
  opt.set_min_objective(
      [](unsigned, const double* x, double*, void*) { return (x[0] - 0.3) * (x[0] - 0.3) + x[1] * x[1]; },
      nullptr);
  opt.set_maxeval(60);
  std::vector<double> x = {0.5, 0.5};
  double f = 0.0;
  opt.optimize(x, f);
  return x;
}
}  // namespace

TEST_CASE("continuous: optimisations leave the caller's NLopt random stream alone and run reproducibly in parallel",
          "[optim][continuous][robust]") {
  OptimizeOptions isres;
  isres.algorithm = Algorithm::kIsres;
  isres.seed = 5;
  isres.starts = 1;
  isres.max_evaluations = 300;
  const GeometryProblem p = free_single_axis(4, 0.04);
  // The caller's stream: seeded, then an optimisation, then a draw. Before: the library's
  // nlopt::srand(seed) re-seeded this thread's stream.
  nlopt::srand(77);
  const std::vector<double> reference = raw_isres_fingerprint();
  nlopt::srand(77);
  const OptimizeResult sequential = optimize_geometry(p, isres);
  CHECK(raw_isres_fingerprint() == reference);
  // Two concurrent optimisations with the same seed give the sequential bits.
  OptimizeResult a, b;
  std::thread ta([&] { a = optimize_geometry(p, isres); });
  std::thread tb([&] { b = optimize_geometry(p, isres); });
  ta.join();
  tb.join();
  CHECK(a.parameters == sequential.parameters);
  CHECK(b.parameters == sequential.parameters);
  CHECK(a.value == sequential.value);
}

TEST_CASE("continuous: a problem that can never be observed is bad input naming n, not a failed run",
          "[optim][continuous][errors]") {
  // Two single-axis sensors cannot observe three body axes (was: every start ended at a
  // singular J and the command printed "no feasible geometry" with exit code 0).
  try {
    optimize_geometry(free_single_axis(2, 0.04), {});
    FAIL("expected a FieldError");
  } catch (const FieldError& e) {
    CHECK(e.field() == "n");
    CHECK_THAT(e.reason(), Catch::Contains("cannot observe the 3 body axes"));
  }
  CHECK_NOTHROW(validate_optimization(free_single_axis(2, 0.04, geometry::Dimension::kPlanar), {}));
  // Errors name settings by their YAML keys (docs/conventions.md), never C++ fields.
  GeometryProblem p = free_single_axis(4, 0.04);
  p.min_elevation_deg = -95;
  CHECK_THROWS_WITH(p.validate(), Catch::StartsWith("min_elevation_deg: "));
  OptimizeOptions o;
  o.max_evaluations = 5;
  CHECK_THROWS_WITH(o.validate(), Catch::StartsWith("max_evaluations: "));
  o = {};
  o.starts = 0;
  CHECK_THROWS_WITH(o.validate(), Catch::StartsWith("starts: "));
  Objective f;
  f.kind = ObjectiveKind::kFaultTolerant;
  f.faults = 0;
  CHECK_THROWS_WITH(f.validate(), Catch::StartsWith("faults: "));
}
