// Exhaustive search: every reported answer against brute force on small platforms,
// ties for identical isotropic triads, tight frames among the icosahedron's normals,
// determinism across thread counts and work-unit splits.
#include <catch2/catch.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <utility>

#include <Eigen/Geometry>

#include <gyroarray/core/errors.hpp>
#include <gyroarray/geometry/array.hpp>
#include <gyroarray/geometry/platform.hpp>
#include <gyroarray/optim/search.hpp>

using namespace gyroarray;
using namespace gyroarray::optim;

namespace {

/// Every configuration's value by direct evaluation (array_objective on H and R).
std::vector<std::vector<double>> brute_force(const SearchProblem& p, const Objective& o,
                                             int kmin, int kmax) {
  std::vector<std::vector<double>> by_size(static_cast<std::size_t>(kmax + 1));
  const int groups = p.sites.back().group + 1;
  std::vector<int> chosen;
  std::function<void(int)> rec = [&](int g) {
    if (g == groups || static_cast<int>(chosen.size()) == kmax) {
      const int k = static_cast<int>(chosen.size());
      if (k >= kmin && k <= kmax) {
        Configuration c;
        c.sites = chosen;
        by_size[static_cast<std::size_t>(k)].push_back(
            array_objective(o, configuration_array(p, c)));
      }
      return;
    }
    rec(g + 1);
    for (std::size_t s = 0; s < p.sites.size(); ++s) {
      if (p.sites[s].group != g) continue;
      chosen.push_back(static_cast<int>(s));
      rec(g + 1);
      chosen.pop_back();
    }
  };
  rec(0);
  return by_size;
}

void check_against_brute_force(const SearchProblem& p, const Objective& o, int kmin, int kmax,
                               bool use_symmetry,
                               const std::vector<std::vector<double>>* precomputed = nullptr) {
  SearchOptions opt;
  opt.min_size = kmin;
  opt.max_size = kmax;
  opt.use_symmetry = use_symmetry;
  const SearchSummary s = exhaustive_search(p, o, opt);
  const auto brute = precomputed ? *precomputed : brute_force(p, o, kmin, kmax);
  const bool log_scale = o.kind == ObjectiveKind::kLogDet;
  REQUIRE(static_cast<int>(s.by_size.size()) == kmax - kmin + 1);
  for (const SizeResult& r : s.by_size) {
    std::vector<double> v = brute[static_cast<std::size_t>(r.size)];
    std::sort(v.begin(), v.end());
    INFO(p.description << ", objective " << to_string(o.kind) << ", k = " << r.size
                       << ", symmetry order " << s.symmetry_order);
    REQUIRE(r.configurations == v.size());
    const auto singular = static_cast<std::uint64_t>(
        std::count_if(v.begin(), v.end(), [](double x) { return std::isinf(x); }));
    CHECK(r.singular == singular);
    auto same = [](double a, double b) {
      if (std::isinf(a) || std::isinf(b)) return a == b;
      return std::abs(a - b) <= 1e-11 * (1.0 + std::abs(b));
    };
    CHECK(same(r.best.value, v.front()));
    CHECK(same(r.worst.value, v.back()));
    // The reported configurations really have the reported values.
    CHECK(same(array_objective(o, configuration_array(p, r.best)), r.best.value));
    CHECK(same(array_objective(o, configuration_array(p, r.worst)), r.worst.value));
    if (std::isfinite(v.front())) {
      const double thr = log_scale ? v.front() + std::log1p(opt.tie_tolerance_rel)
                                   : v.front() * (1.0 + opt.tie_tolerance_rel);
      const auto ties = static_cast<std::uint64_t>(
          std::count_if(v.begin(), v.end(), [&](double x) { return x <= thr; }));
      CHECK(r.ties == ties);
      CHECK(r.all_tie == (ties == v.size()));
      double sum = 0.0;
      std::uint64_t finite = 0;
      for (double x : v)
        if (std::isfinite(x)) sum += x, ++finite;
      CHECK(r.mean == Approx(sum / static_cast<double>(finite)).epsilon(1e-10));
    }
    const std::size_t N = v.size();
    const Quantile* qs[3] = {&r.q1, &r.median, &r.q3};
    for (int q = 1; q <= 3; ++q) {
      const std::size_t rank = std::max<std::size_t>(1, (N * static_cast<std::size_t>(q) + 3) / 4);
      const double x = v[rank - 1];
      INFO("quartile " << q << " value " << x << " bracket [" << qs[q - 1]->lower << ", "
                       << qs[q - 1]->upper << "]");
      if (std::isinf(x)) {
        CHECK(std::isinf(qs[q - 1]->lower));
      } else {
        const double slack = 1e-11 * (1.0 + std::abs(x));
        CHECK(qs[q - 1]->lower <= x + slack);
        CHECK(qs[q - 1]->upper >= x - slack);
        const double width = log_scale ? std::log1p(std::ldexp(1.0, -kHistogramBits))
                                       : std::ldexp(std::abs(x), -kHistogramBits + 1);
        CHECK(qs[q - 1]->upper - qs[q - 1]->lower <= width + slack);
      }
    }
  }
}

std::vector<Objective> objectives() {
  std::vector<Objective> out;
  for (ObjectiveKind k : {ObjectiveKind::kTrace, ObjectiveKind::kLogDet,
                          ObjectiveKind::kMaxEigenvalue, ObjectiveKind::kWeightedTrace,
                          ObjectiveKind::kFaultTolerant}) {
    Objective o;
    o.kind = k;
    o.weights = Eigen::Vector3d(1.0, 2.0, 4.0);
    out.push_back(o);
  }
  return out;
}

const Eigen::Vector3d kAniso(0.03, 0.04, 0.06);

}  // namespace

TEST_CASE("search: rotation groups have the orders of the polyhedral groups",
          "[optim][search][symmetry]") {
  CHECK(rotation_group(geometry::tetrahedron()).size() == 12);
  CHECK(rotation_group(geometry::cube()).size() == 24);
  CHECK(rotation_group(geometry::octahedron()).size() == 24);
  CHECK(rotation_group(geometry::icosahedron()).size() == 60);
  CHECK(rotation_group(geometry::dodecahedron()).size() == 60);
}

TEST_CASE("search: every answer matches brute force on the tetrahedron, cube and octahedron",
          "[optim][search][brute]") {
  for (const geometry::Platform& pf :
       {geometry::tetrahedron(), geometry::cube(), geometry::octahedron()}) {
    const SearchProblem triads = identical_triads(pf, kAniso);
    const SearchProblem normals = single_axis_normals(pf, 0.05);
    const int groups = pf.face_count();
    for (const Objective& o : objectives()) {
      const int kt = std::min(groups, 6);
      const auto brute_triads = brute_force(triads, o, 1, kt);
      const auto brute_normals = brute_force(normals, o, 1, groups);
      for (bool sym : {true, false}) {
        check_against_brute_force(triads, o, 1, kt, sym, &brute_triads);
        check_against_brute_force(normals, o, 1, groups, sym, &brute_normals);
      }
    }
    // A range that does not start at 1, and fixed mounting positions.
    check_against_brute_force(identical_triads(pf, kAniso, {1}), objectives()[0], 2,
                              std::min(groups, 5), true);
  }
}

TEST_CASE("search: symmetry is used exactly when it is verified", "[optim][search][symmetry]") {
  SearchOptions opt;
  opt.max_size = 3;
  const geometry::Platform ico = geometry::icosahedron();
  CHECK(exhaustive_search(identical_triads(ico, kAniso), {}, opt).symmetry_order == 60);
  CHECK(exhaustive_search(single_axis_normals(ico, 0.04), {}, opt).symmetry_order == 60);
  // The cube's positions on opposite edges carry the same axes up to sign: the rotations
  // still act freely and transitively (sign-exact matches first), and so does -I.
  const SearchSummary cube = exhaustive_search(identical_triads(geometry::cube(), kAniso), {}, opt);
  CHECK(cube.symmetry_order == 24);
  CHECK(cube.inversion);
  // The tetrahedron is not centrally symmetric.
  CHECK_FALSE(exhaustive_search(identical_triads(geometry::tetrahedron(), kAniso), {}, opt).inversion);
  // One fixed position per face: rotations move position 1 to other positions.
  CHECK(exhaustive_search(identical_triads(ico, kAniso, {0}), {}, opt).symmetry_order == 1);
  Objective w;
  w.kind = ObjectiveKind::kWeightedTrace;
  w.weights = Eigen::Vector3d(1, 1, 2);
  CHECK(exhaustive_search(identical_triads(ico, kAniso), w, opt).symmetry_order == 1);
}

TEST_CASE("search: identical isotropic triads on the icosahedron all tie, 1-sigma = 0.04/sqrt(k)",
          "[optim][search][table3]") {
  // Table 3 for k = 1..12 with one mounting position per face (the full set of
  // positions is the [slow] case below): H^T H = k I whichever faces are used.
  const double sigma = 0.04;
  SearchOptions opt;
  opt.max_size = 12;
  const SearchSummary s = exhaustive_search(
      identical_triads(geometry::icosahedron(), Eigen::Vector3d::Constant(sigma), {0}), {}, opt);
  CHECK(s.all_tie());
  for (const SizeResult& r : s.by_size) {
    INFO("k = " << r.size);
    CHECK(r.all_tie);
    CHECK(r.ties == r.configurations);
    CHECK(std::sqrt(r.best.value / 3.0) == Approx(sigma / std::sqrt(r.size)).epsilon(1e-12));
    CHECK(r.worst.value == Approx(r.best.value).epsilon(1e-12));
  }
}

TEST_CASE("search: isotropic triads in every mounting position tie at every size [slow]",
          "[optim][search][table3][slow]") {
  const double sigma = 0.04;
  SearchOptions opt;
  opt.max_size = 12;
  const SearchSummary s = exhaustive_search(
      identical_triads(geometry::icosahedron(), Eigen::Vector3d::Constant(sigma)), {}, opt);
  CHECK(s.symmetry_order == 60);
  CHECK(s.all_tie());
  for (const SizeResult& r : s.by_size)
    CHECK(std::sqrt(r.best.value / 3.0) == Approx(sigma / std::sqrt(r.size)).epsilon(1e-12));
}

TEST_CASE("search: single-axis icosahedron normals reach 9 sigma^2/N where a subset is a tight frame",
          "[optim][search][tight]") {
  const double sigma = 0.04;
  SearchOptions opt;
  opt.max_size = 20;
  const SearchSummary s =
      exhaustive_search(single_axis_normals(geometry::icosahedron(), sigma), {}, opt);
  for (const SizeResult& r : s.by_size) {
    const double bound = 9.0 * sigma * sigma / r.size;
    INFO("N = " << r.size << " best " << r.best.value << " bound " << bound);
    if (r.size < 3) {
      CHECK(r.singular == r.configurations);
      continue;
    }
    CHECK(r.best.value >= bound * (1.0 - 1e-12));
    // Tight frames: a regular tetrahedron (4), a cube's vertices (8), one normal per
    // antipodal pair (10) and all 20 normals; their unions with antipodes too.
    if (r.size == 4 || r.size == 8 || r.size == 10 || r.size == 20) {
      CHECK(r.best.value == Approx(bound).epsilon(1e-12));
      const geometry::Analysis an = geometry::analyze(configuration_array(
          single_axis_normals(geometry::icosahedron(), sigma), r.best));
      CHECK((an.information - an.information(0, 0) * Eigen::Matrix3d::Identity()).norm() <
            1e-9 * an.information(0, 0));
    }
  }
}

TEST_CASE("search: anisotropic triads, the mounting position changes the icosahedron answer",
          "[optim][search][aniso]") {
  SearchOptions opt;
  opt.max_size = 4;
  const geometry::Platform ico = geometry::icosahedron();
  const SearchSummary all = exhaustive_search(identical_triads(ico, kAniso), {}, opt);
  const SearchSummary fixed = exhaustive_search(identical_triads(ico, kAniso, {0}), {}, opt);
  for (int k = 2; k <= 4; ++k) {
    const auto& a = all.by_size[static_cast<std::size_t>(k - 1)];
    const auto& f = fixed.by_size[static_cast<std::size_t>(k - 1)];
    INFO("k = " << k << " best " << a.best.value << " / " << f.best.value << " worst "
                << a.worst.value << " / " << f.worst.value);
    // Fixed positions are a subset of the choices: never better, and here the freedom
    // to turn the panels changes the distribution and the worst case.
    CHECK(a.best.value <= f.best.value * (1.0 + 1e-12));
    if (k >= 3) CHECK(a.worst.value > f.worst.value * (1.0 + 1e-6));
    CHECK_FALSE(a.all_tie);
    CHECK_FALSE(f.all_tie);
  }
  // The same faces in different positions give different precision.
  const SearchProblem p = identical_triads(ico, kAniso);
  // Faces 1, 2, 3 in positions 1, 1, 1 and 1, 1, 2 (site = 3 * face + position).
  Configuration same_pos{{0, 3, 6}, 0.0}, turned{{0, 3, 7}, 0.0};
  CHECK(array_objective({}, configuration_array(p, same_pos)) !=
        Approx(array_objective({}, configuration_array(p, turned))).epsilon(1e-6));
}

TEST_CASE("search: 1, 2 and 3 threads and any split of the work units give identical results",
          "[optim][search][determinism]") {
  const SearchProblem p = identical_triads(geometry::icosahedron(), kAniso);
  SearchOptions opt;
  opt.max_size = 5;
  std::vector<SearchSummary> runs;
  for (int t : {1, 2, 3}) {
    opt.threads = t;
    runs.push_back(exhaustive_search(p, {}, opt));
  }
  // Split into two ranges, evaluated separately and merged.
  opt.threads = 2;
  const SearchPlan plan(p, {}, opt);
  const std::uint64_t mid = plan.unit_count() / 3;
  SearchPartial part = plan.evaluate(0, mid);
  plan.merge(part, plan.evaluate(mid, plan.unit_count()));
  runs.push_back(plan.finalize(part));
  for (std::size_t i = 1; i < runs.size(); ++i) {
    for (std::size_t k = 0; k < runs[0].by_size.size(); ++k) {
      const SizeResult& a = runs[0].by_size[k];
      const SizeResult& b = runs[i].by_size[k];
      CHECK(a.best.sites == b.best.sites);
      CHECK(a.best.value == b.best.value);
      CHECK(a.worst.sites == b.worst.sites);
      CHECK(a.worst.value == b.worst.value);
      CHECK(a.ties == b.ties);
      CHECK(a.mean == b.mean);
      CHECK(a.q1.lower == b.q1.lower);
      CHECK(a.median.lower == b.median.lower);
      CHECK(a.q3.upper == b.q3.upper);
    }
  }
}

TEST_CASE("search: Table 2 test bed, which k of the 12 mounted gyros to combine",
          "[optim][search][testbed]") {
  std::vector<int> faces;
  for (int f : geometry::testbed_table2_faces()) faces.push_back(f - 1);
  const geometry::Platform ico = geometry::icosahedron();
  SearchOptions opt;
  opt.max_size = 12;
  // Isotropic gyros: everything ties. Gyro-to-gyro differences make a winner.
  const SearchSummary iso =
      exhaustive_search(mapped_triads(ico, faces, {0}, {Eigen::Vector3d::Constant(0.04)}), {}, opt);
  CHECK(iso.all_tie());
  CHECK(iso.by_size[11].configurations == 1);
  std::vector<Eigen::Vector3d> sig;
  for (int g = 0; g < 12; ++g) sig.emplace_back(0.03 + 0.002 * g, 0.04, 0.05 - 0.001 * g);
  const SearchProblem p = mapped_triads(ico, faces, {0}, sig);
  check_against_brute_force(p, objectives()[0], 1, 12, true);
  check_against_brute_force(p, objectives()[4], 1, 12, true);
}

TEST_CASE("search: bad options name the field", "[optim][search]") {
  SearchOptions opt;
  opt.max_size = 21;
  CHECK_THROWS_WITH(exhaustive_search(identical_triads(geometry::icosahedron(), kAniso), {}, opt),
                    Catch::Contains("max_size"));
  opt.max_size = 3;
  opt.min_size = 0;
  CHECK_THROWS_WITH(opt.validate(), Catch::Contains("min_size"));
}

TEST_CASE("search: icosahedron anisotropic triads match brute force for k <= 3",
          "[optim][search][brute]") {
  check_against_brute_force(identical_triads(geometry::icosahedron(), kAniso), objectives()[0],
                            1, 3, true);
}

TEST_CASE("search: canonical orbits (with and without the inversion), the site-0 trick and plain enumeration agree on the icosahedron",
          "[optim][search][symmetry]") {
  const SearchProblem p = identical_triads(geometry::icosahedron(), kAniso);
  for (const Objective& o : {objectives()[0], objectives()[1], objectives()[4]}) {
    std::vector<SearchSummary> runs;
    // Plain, site-0 trick, canonical orbits of the rotations, of rotations and inversion.
    for (int mode = 0; mode < 4; ++mode) {
      SearchOptions opt;
      opt.max_size = 4;
      opt.use_symmetry = mode > 0;
      opt.canonical_orbits = mode >= 2;
      opt.use_inversion = mode == 3;
      runs.push_back(exhaustive_search(p, o, opt));
    }
    CHECK(runs[0].symmetry_order == 1);
    CHECK_FALSE(runs[2].inversion);
    CHECK(runs[3].inversion);
    CHECK(runs[3].evaluated < runs[2].evaluated);
    CHECK(runs[2].evaluated < runs[1].evaluated);
    CHECK(runs[1].evaluated < runs[0].evaluated);
    // With and without the inversion the canonical walks offer the same orbit members
    // for the extremes: bit-identical answers.
    for (std::size_t k = 0; k < 4; ++k) {
      const SizeResult& a = runs[2].by_size[k];
      const SizeResult& b = runs[3].by_size[k];
      CHECK(a.best.sites == b.best.sites);
      CHECK(a.best.value == b.best.value);
      CHECK(a.worst.sites == b.worst.sites);
      CHECK(a.worst.value == b.worst.value);
      CHECK(a.ties == b.ties);
      CHECK(a.q1.lower == b.q1.lower);
      CHECK(a.median.upper == b.median.upper);
      CHECK(a.q3.lower == b.q3.lower);
    }
    for (int mode = 1; mode < 4; ++mode) {
      for (std::size_t k = 0; k < 4; ++k) {
        const SizeResult& a = runs[0].by_size[k];
        const SizeResult& b = runs[static_cast<std::size_t>(mode)].by_size[k];
        INFO("objective " << to_string(o.kind) << " mode " << mode << " k " << k + 1);
        CHECK(a.configurations == b.configurations);
        CHECK(b.best.value == Approx(a.best.value).epsilon(1e-12));
        CHECK(b.worst.value == Approx(a.worst.value).epsilon(1e-12));
        CHECK(a.ties == b.ties);
        CHECK(a.singular == b.singular);
        CHECK(b.mean == Approx(a.mean).epsilon(1e-10));
        CHECK(b.q1.lower == Approx(a.q1.lower).epsilon(1e-9));
        CHECK(b.median.upper == Approx(a.median.upper).epsilon(1e-9));
        CHECK(b.q3.lower == Approx(a.q3.lower).epsilon(1e-9));
      }
    }
  }
}

TEST_CASE("search: a partial result travels in the wire format and merges to the same summary",
          "[optim][search][wire]") {
  SearchOptions opt;
  opt.max_size = 4;
  opt.threads = 2;
  const SearchPlan plan(identical_triads(geometry::icosahedron(), kAniso), {}, opt);
  const std::uint64_t mid = plan.unit_count() / 2;
  const SearchPartial first = plan.evaluate(0, mid);
  const std::string bytes = serialize_partial(first);
  // Little-endian on every host: the header is the magic "GYOPSPT2" read as a u64.
  REQUIRE(bytes.size() > 8);
  CHECK(bytes.substr(0, 8) == std::string("2TPSPOYG"));
  const SearchPartial back = deserialize_partial(bytes);
  CHECK(serialize_partial(back) == bytes);
  SearchPartial merged = back;
  plan.merge(merged, deserialize_partial(serialize_partial(plan.evaluate(mid, plan.unit_count()))));
  const SearchSummary a = plan.finalize(merged);
  const SearchSummary b = plan.finalize(plan.evaluate(0, plan.unit_count()));
  for (std::size_t k = 0; k < a.by_size.size(); ++k) {
    CHECK(a.by_size[k].best.sites == b.by_size[k].best.sites);
    CHECK(a.by_size[k].best.value == b.by_size[k].best.value);
    CHECK(a.by_size[k].ties == b.by_size[k].ties);
    CHECK(a.by_size[k].mean == b.by_size[k].mean);
    CHECK(a.by_size[k].median.lower == b.by_size[k].median.lower);
  }
  // Truncated, extended or foreign bytes are rejected.
  CHECK_THROWS_AS(deserialize_partial(bytes.substr(0, bytes.size() - 3)), InvalidInput);
  CHECK_THROWS_AS(deserialize_partial(bytes + "x"), InvalidInput);
  CHECK_THROWS_WITH(deserialize_partial("not a partial at all"), Catch::Contains("search partial"));
}

namespace {
/// A search over single-axis sensors along e1, {(cos eps, sin eps, 0) or its mirror
/// (cos eps, -sin eps, 0)} and e3 (three groups), all turned by one generic rotation: its
/// two configurations of size 3 are mirror images with the same trace 2 / sin^2(eps) + 1
/// in exact arithmetic, and lambda_min / lambda_max of J = tan^2(eps / 2).
SearchProblem mirrored_pairs(double eps) {
  const Eigen::Matrix3d Q =
      Eigen::AngleAxisd(0.9, Eigen::Vector3d(0.3, -0.7, 0.5).normalized()).toRotationMatrix();
  const std::vector<std::pair<int, Eigen::Vector3d>> axes = {
      {0, Eigen::Vector3d::UnitX()},
      {1, Eigen::Vector3d(std::cos(eps), std::sin(eps), 0.0)},
      {1, Eigen::Vector3d(std::cos(eps), -std::sin(eps), 0.0)},
      {2, Eigen::Vector3d::UnitZ()}};
  SearchProblem p;
  p.description = "near-parallel mirrored pairs";
  for (const auto& [group, axis] : axes) {
    Site s;
    s.group = group;
    s.face = group;
    s.label = "site " + std::to_string(p.sites.size() + 1);
    s.sensor_model = geometry::single_axis_along(Q * axis, s.label);
    s.sigma_xyz_dps = Eigen::Vector3d::Constant(1.0);
    p.sites.push_back(s);
  }
  return p;
}
}  // namespace

TEST_CASE("search: singularity is the one observability test of analyze and the objectives",
          "[optim][search][stable]") {
  // Just above and just below lambda_min / lambda_max = 1e-12: the search, array_objective
  // and analyze agree (the closed-form minors alone were up to 3x stricter).
  for (double ratio : {1.2e-12, 0.8e-12}) {
    const SearchProblem p = mirrored_pairs(2.0 * std::atan(std::sqrt(ratio)));
    SearchOptions opt;
    opt.min_size = opt.max_size = 3;
    const SearchSummary s = exhaustive_search(p, {}, opt);
    const SizeResult& r = s.by_size[0];
    const geometry::SensorArray a = configuration_array(p, r.best);
    INFO("lambda_min / lambda_max = " << ratio);
    if (geometry::observable(ratio, 1.0)) {
      CHECK(r.singular == 0);
      CHECK(std::isfinite(r.best.value));
      CHECK(r.best.value == Approx(geometry::analyze(a).trace).epsilon(1e-9));
      CHECK(array_objective({}, a) == Approx(r.best.value).epsilon(1e-9));
    } else {
      CHECK(r.singular == 2);
      CHECK_THROWS_AS(geometry::analyze(a), UnobservableError);
      CHECK(std::isinf(array_objective({}, a)));
    }
  }
}

TEST_CASE("search: ties of ill-conditioned configurations stay exact at 1e-9 (stable path)",
          "[optim][search][stable]") {
  // cond(J) = 4.4e9: the cofactor formula separates the mirror images by ~3e-7 relative;
  // the SVD of their whitened axes by ~1e-11, inside the 1e-9 tie tolerance.
  const double eps = 3e-5;
  SearchOptions opt;
  opt.min_size = opt.max_size = 3;
  const SearchSummary s = exhaustive_search(mirrored_pairs(eps), {}, opt);
  const SizeResult& r = s.by_size[0];
  CHECK(r.configurations == 2);
  CHECK(r.ties == 2);
  CHECK(r.all_tie);
  CHECK(r.best.value == Approx(2.0 / (std::sin(eps) * std::sin(eps)) + 1.0).epsilon(1e-9));
}

TEST_CASE("search: the estimate counts every configuration before any work and the limit refuses huge searches",
          "[optim][search][limits]") {
  SearchOptions opt;
  opt.max_size = 12;
  opt.threads = 2;
  const SearchEstimate ico = estimate_search(identical_triads(geometry::icosahedron(), kAniso), {}, opt);
  CHECK(ico.configurations == Approx(111943320531.0).epsilon(1e-12));  // sum of C(20,k) 3^k
  CHECK(ico.symmetry_order == 60);
  CHECK(ico.canonical_orbits);
  CHECK(ico.enumerated < ico.configurations / 10);
  CHECK(ico.threads == 2);
  CHECK(ico.seconds < opt.max_time_s);
  // The truncated icosahedron's 180 sites, k <= 12: ~2.5e17 configurations, refused with
  // the estimate and the setting that overrides it, before any work.
  const SearchProblem ti = identical_triads(geometry::platform_by_name("truncated_icosahedron"), kAniso);
  const SearchEstimate big = estimate_search(ti, {}, opt);
  CHECK(big.configurations > 1e17);
  CHECK(big.seconds > 1e8);
  try {
    validate_search(ti, {}, opt);
    FAIL("expected the time limit to refuse the search");
  } catch (const FieldError& e) {
    CHECK(e.field() == "max_time_s");
    CHECK_THAT(e.reason(), Catch::Contains("years") && Catch::Contains("configurations"));
  }
  CHECK_THROWS_AS(SearchPlan(ti, {}, opt), FieldError);
  opt.max_time_s = -1.0;
  CHECK_THROWS_WITH(opt.validate(), Catch::StartsWith("max_time_s: "));
}

TEST_CASE("search: progress reports what is done up to the total, from the worker threads",
          "[optim][search][limits]") {
  SearchOptions opt;
  opt.max_size = 7;
  opt.use_symmetry = false;  // ~2e8 configurations: long enough for several reports
  opt.threads = 2;
  std::vector<SearchProgress> seen;
  opt.progress = [&](const SearchProgress& p) { seen.push_back(p); };  // never concurrent
  const SearchSummary s = exhaustive_search(identical_triads(geometry::icosahedron(), kAniso), {}, opt);
  INFO(seen.size() << " reports in " << s.seconds << " s");
  if (s.seconds > 1.5) REQUIRE(seen.size() >= 1);
  for (std::size_t i = 0; i < seen.size(); ++i) {
    CHECK(seen[i].configurations_total == Approx(static_cast<double>(s.configurations)).epsilon(1e-12));
    CHECK(seen[i].configurations_done <= seen[i].configurations_total * (1 + 1e-12));
    CHECK(seen[i].units_done <= seen[i].units_total);
    if (i > 0) {
      CHECK(seen[i].seconds >= seen[i - 1].seconds + 0.45);
      CHECK(seen[i].configurations_done >= seen[i - 1].configurations_done);
    }
  }
}

TEST_CASE("search: a stop request ends a long search within a second with SearchInterrupted",
          "[optim][search][limits]") {
  SearchOptions opt;
  opt.max_size = 12;
  opt.use_symmetry = false;  // 1.1e11 configurations: minutes of work
  opt.max_time_s = 0.0;
  opt.threads = 2;
  const auto t0 = std::chrono::steady_clock::now();
  auto since = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  opt.stop_requested = [&] { return since() > 0.3; };
  CHECK_THROWS_AS(exhaustive_search(identical_triads(geometry::icosahedron(), kAniso), {}, opt),
                  SearchInterrupted);
  CHECK(since() < 0.3 + 1.0);
}
