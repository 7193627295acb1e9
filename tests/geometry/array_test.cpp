#include <catch2/catch.hpp>
#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <vector>

#include <gyroarray/core/combinatorics.hpp>
#include <gyroarray/core/errors.hpp>
#include <gyroarray/core/units.hpp>
#include <gyroarray/geometry/array.hpp>
#include <gyroarray/geometry/platform.hpp>

using namespace gyroarray;
using namespace gyroarray::geometry;

namespace {
double planar_pair_pi(double el1, double el2, double s1, double s2) {
  const SensorArray a({planar_axis(el1), planar_axis(el2)}, (Eigen::VectorXd(2) << s1, s2).finished(),
                      Dimension::kPlanar);
  return analyze(a).trace;
}

SensorArray single_axes(const std::vector<Eigen::Vector3d>& dirs, double sigma) {
  std::vector<Sensor> s;
  for (const auto& d : dirs) s.push_back(single_axis_along(d));
  return SensorArray(s, sigma);
}

}  // namespace

TEST_CASE("covariance: planar pair PI equals (s1^2 + s2^2)/sin^2(EL1 - EL2), thesis (2.14)",
          "[geometry][covariance]") {
  for (double s1 : {0.5, 1.0, 2.0}) {
    for (double s2 : {0.3, 2.0, 3.5}) {
      for (double el1 = -80; el1 <= 90; el1 += 10) {
        for (double el2 = -85; el2 <= 90; el2 += 15) {
          const double sep = std::sin(deg_to_rad(el1 - el2));
          if (std::abs(sep) < 0.05) continue;
          CHECK(planar_pair_pi(el1, el2, s1, s2) ==
                Approx((s1 * s1 + s2 * s2) / (sep * sep)).epsilon(1e-12));
        }
      }
    }
  }
}

TEST_CASE("covariance: two planar sensors 90 deg apart reach PI = s1^2 + s2^2 = 8",
          "[geometry][covariance]") {
  // Minimum over a 1-degree grid of separations lies at 90 deg (and 270).
  double best = 1e300, best_sep = -1;
  for (int sep = 1; sep < 180; ++sep) {
    const double pi = planar_pair_pi(10.0 + sep, 10.0, 2.0, 2.0);
    if (pi < best) { best = pi; best_sep = sep; }
  }
  CHECK(best_sep == 90);
  CHECK(best == Approx(8.0).epsilon(1e-14));
  CHECK(planar_pair_pi(30, 120, 2, 2) == Approx(8.0).epsilon(1e-14));
  const SensorArray a({planar_axis(30), planar_axis(120)}, 2.0, Dimension::kPlanar);
  const Analysis an = analyze(a);
  REQUIRE(an.bound);
  CHECK(*an.bound == Approx(8.0).epsilon(1e-14));
  CHECK(*an.efficiency == Approx(1.0).epsilon(1e-14));
}

TEST_CASE("covariance: the thesis's bad pair EL = (80, 45) is worse than either sensor",
          "[geometry][covariance]") {
  const double pi = planar_pair_pi(80, 45, 2, 2);
  // A single planar sensor cannot observe both axes; compare per-axis variance with a
  // single sensor's variance sigma^2 = 4: the pair's per-axis variance is larger.
  const SensorArray a({planar_axis(80), planar_axis(45)}, 2.0, Dimension::kPlanar);
  const Analysis an = analyze(a);
  CHECK(pi == Approx(8.0 / std::pow(std::sin(deg_to_rad(35.0)), 2)).epsilon(1e-12));
  CHECK(an.sigma_axis_dps(0) > 2.0);
  CHECK(an.sigma_axis_dps(1) > 2.0);
  CHECK(an.mean_sigma_dps > 2.0);
}

TEST_CASE("covariance: isotropic triads on any k icosahedron faces give trace 3 sigma^2/k",
          "[geometry][covariance]") {
  const Platform ico = icosahedron();
  const double sigma = 0.04;
  for (int k = 1; k <= 3; ++k) {
    core::for_each_k_subset(20, k, [&](const std::vector<int>& faces) {
      for (int pos = 0; pos < 3; ++pos) {
        std::vector<Sensor> s;
        for (int f : faces) s.push_back(triad_on_face(ico, f, pos));
        const Analysis an = analyze(SensorArray(s, sigma));
        CHECK(an.trace == Approx(3 * sigma * sigma / k).epsilon(1e-12));
        CHECK(an.mean_sigma_dps == Approx(sigma / std::sqrt(k)).epsilon(1e-12));
        CHECK(*an.efficiency == Approx(1.0).epsilon(1e-12));
        CHECK(*an.improvement_percent ==
              Approx((1 - 1 / std::sqrt(k)) * 100).margin(1e-10));
      }
    });
  }
}

TEST_CASE("covariance: single-axis tight frames reach 9 sigma^2/N", "[geometry][bound]") {
  const double sigma = 0.7;
  std::vector<std::pair<std::string, std::vector<Eigen::Vector3d>>> frames;
  frames.push_back({"triad", {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(),
                              Eigen::Vector3d::UnitZ()}});
  {
    std::vector<Eigen::Vector3d> tet;
    const Platform tetra = tetrahedron();
    for (const auto& f : tetra.faces()) tet.push_back(f.normal);
    frames.push_back({"tetrahedron", tet});
  }
  for (int n = 3; n <= 8; ++n)
    frames.push_back({"cone " + std::to_string(n), cone_axes(n, rad_to_deg(std::acos(1 / std::sqrt(3.0))))});
  for (const char* name : {"dodecahedron", "icosahedron"}) {
    const Platform p = platform_by_name(name);
    std::vector<Eigen::Vector3d> half;
    for (int f = 0; f < p.face_count(); ++f) {
      const int g = p.antipodal_face(f);
      if (g > f) half.push_back(p.faces()[f].normal);
    }
    frames.push_back({std::string(name) + " half normals", half});
  }
  for (const auto& fr : frames) {
    DYNAMIC_SECTION(fr.first) {
      const int n = static_cast<int>(fr.second.size());
      const Analysis an = analyze(single_axes(fr.second, sigma));
      CHECK(an.trace == Approx(9 * sigma * sigma / n).epsilon(1e-12));
      CHECK(*an.efficiency == Approx(1.0).epsilon(1e-12));
      if (fr.first == "dodecahedron half normals") {
        CHECK(n == 6);
        CHECK(an.trace == Approx(1.5 * sigma * sigma).epsilon(1e-12));
      }
      if (fr.first == "icosahedron half normals") CHECK(n == 10);
    }
  }
}

TEST_CASE("covariance: arrays that are not tight frames stay above the bound",
          "[geometry][bound]") {
  const double sigma = 1.0;
  for (double alpha : {20.0, 40.0, 70.0, 85.0}) {
    const Analysis an = analyze(single_axes(cone_axes(5, alpha), sigma));
    CHECK(an.trace > 9 * sigma * sigma / 5 * (1 + 1e-6));
    CHECK(*an.efficiency < 1.0);
  }
  // Icosahedron normals on one hemisphere only: 5 axes around a vertex plus one.
  const Platform ico = icosahedron();
  std::vector<Eigen::Vector3d> some;
  for (int f = 0; f < 6; ++f) some.push_back(ico.faces()[f].normal);
  const Analysis an = analyze(single_axes(some, sigma));
  CHECK(an.trace > 9.0 / 6 * (1 + 1e-6));
}

TEST_CASE("covariance: unobservable arrays name the missing direction",
          "[geometry][errors]") {
  const SensorArray a({single_axis_az_el(0, 0), single_axis_az_el(90, 0)}, 1.0);
  try {
    analyze(a);
    FAIL("expected UnobservableError");
  } catch (const UnobservableError& e) {
    CHECK((e.direction() - Eigen::Vector3d::UnitZ()).norm() < 1e-12);
    CHECK_THAT(e.what(), Catch::Contains("[0, 0, 1]"));
  }
  // Two co-linear axes in the plane.
  const SensorArray p({planar_axis(30), planar_axis(210)}, 1.0, Dimension::kPlanar);
  CHECK_THROWS_AS(analyze(p), UnobservableError);
  CHECK_THROWS_AS(SensorArray({single_axis_az_el(0, 10)}, 1.0, Dimension::kPlanar), InvalidInput);
}

TEST_CASE("covariance: near-singular arrays carry their condition number",
          "[geometry][errors]") {
  const SensorArray a({single_axis_az_el(0, 0), single_axis_az_el(90, 0), single_axis_az_el(0, 0.01)}, 1.0);
  const Analysis an = analyze(a);
  CHECK(an.near_singular);
  CHECK(an.condition_number > 1e6);
  REQUIRE(an.warnings.size() == 1);
  CHECK_THAT(an.warnings[0], Catch::Contains("condition number"));
  const Analysis ok = analyze(single_axes({Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(),
                                           Eigen::Vector3d::UnitZ()}, 1));
  CHECK_FALSE(ok.near_singular);
  CHECK(ok.condition_number == Approx(1.0));
}

TEST_CASE("covariance: unequal and correlated R give the weighted answer",
          "[geometry][covariance]") {
  std::vector<Sensor> s;
  s.push_back(single_axis_az_el(0, 0));
  s.push_back(single_axis_az_el(100, 10));
  s.push_back(single_axis_az_el(200, 40));
  s.push_back(single_axis_az_el(300, -50));
  s.push_back(triad_from_rotation_vector(Eigen::Vector3d(0.2, 0.4, -0.1)));
  SensorArray a(s, (Eigen::VectorXd(7) << 0.5, 2.0, 1.0, 3.0, 0.3, 0.6, 0.9).finished());
  a.set_correlation(0, 1, 0.4);
  a.set_correlation(4, 5, -0.3);
  a.set_correlation(2, 6, 0.6);
  REQUIRE_FALSE(a.diagonal_noise());
  const Eigen::MatrixXd H = a.H(), R = a.R();
  const Eigen::MatrixXd Rinv = R.inverse();
  const Eigen::MatrixXd P = (H.transpose() * Rinv * H).inverse();
  const Eigen::MatrixXd F = P * H.transpose() * Rinv;
  const Analysis an = analyze(a);
  CHECK((an.covariance - P).norm() < 1e-12 * P.norm());
  CHECK((an.fusion - F).norm() < 1e-12 * F.norm());
  CHECK((an.fusion * H - Eigen::Matrix3d::Identity()).norm() < 1e-12);  // unbiased
  CHECK(an.log_det == Approx(std::log(P.determinant())).epsilon(1e-12));
  CHECK(an.max_eigenvalue ==
        Approx(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(P).eigenvalues().maxCoeff())
            .epsilon(1e-12));
  CHECK_FALSE(an.bound.has_value());
  // The plain pseudo-inverse is a different (worse) estimator here.
  const Eigen::MatrixXd pinv = H.completeOrthogonalDecomposition().pseudoInverse();
  const Eigen::MatrixXd P_pinv = pinv * R * pinv.transpose();
  CHECK(P_pinv.trace() > an.trace * (1 + 1e-3));
  // With equal independent noise the fusion matrix is pinv(H).
  const Analysis ae = analyze(SensorArray(s, 0.8));
  CHECK((ae.fusion - pinv).norm() < 1e-12);
}

TEST_CASE("covariance: full R is validated", "[geometry][errors]") {
  SensorArray a({single_axis_az_el(0, 0), single_axis_az_el(90, 0), single_axis_az_el(0, 90)}, 1.0);
  CHECK_THROWS_WITH(a.set_noise_covariance(Eigen::MatrixXd::Identity(2, 2)),
                    Catch::Contains("expected 3 x 3"));
  Eigen::MatrixXd bad = Eigen::MatrixXd::Identity(3, 3);
  bad(0, 1) = bad(1, 0) = 2.0;
  CHECK_THROWS_WITH(a.set_noise_covariance(bad), Catch::Contains("positive definite"));
  CHECK_THROWS_AS(a.set_correlation(0, 1, 1.0), InvalidInput);
}

TEST_CASE("improvement: thesis (5.3) reproduces Table 3's IM from its 1-sigma",
          "[geometry][covariance]") {
  CHECK(improvement_percent(0.04, 0.0283) == Approx(29.25));
  CHECK(improvement_percent(0.04, 0.0115) == Approx(71.25));
  CHECK_THROWS_AS(improvement_percent(0.0, 1.0), InvalidInput);
}

namespace {
/// Single-axis sensors along e1, (cos eps, sin eps, 0) and e3, all turned by one generic
/// rotation (so that no entry of J is exactly zero): trace P = 2 / sin^2(eps) + 1 for
/// sigma 1, and lambda_min / lambda_max of J = (1 - cos eps)/(1 + cos eps) = tan^2(eps/2).
SensorArray near_parallel_pair(double eps) {
  const Eigen::Matrix3d Q =
      Eigen::AngleAxisd(0.9, Eigen::Vector3d(0.3, -0.7, 0.5).normalized()).toRotationMatrix();
  return single_axes({Q * Eigen::Vector3d::UnitX(),
                      Q * Eigen::Vector3d(std::cos(eps), std::sin(eps), 0.0),
                      Q * Eigen::Vector3d::UnitZ()},
                     1.0);
}
}  // namespace

TEST_CASE("covariance: an ill-conditioned array keeps its precision (SVD of the whitened H, not the normal equations)",
          "[geometry][covariance][stable]") {
  // cond(J) = 1.6e10: eigenvalues of J itself would carry ~eps cond(J) = 2e-6 relative
  // error into trace P; the SVD of W = L^-1 H carries ~eps sqrt(cond J) (input rounding
  // of the rotated axes adds ~1e-11).
  const double eps = 1e-5;
  const Analysis an = analyze(near_parallel_pair(eps));
  const double exact = 2.0 / (std::sin(eps) * std::sin(eps)) + 1.0;
  CHECK(std::abs(an.trace / exact - 1.0) < 1e-9);
  CHECK(std::abs(an.covariance.trace() / exact - 1.0) < 1e-9);
  // The fusion matrix still inverts H: F H = I.
  const SensorArray a = near_parallel_pair(eps);
  CHECK((an.fusion * a.H() - Eigen::Matrix3d::Identity()).norm() < 1e-9);
}

TEST_CASE("observability: one test, lambda_min > 1e-12 lambda_max, decided on the SVD",
          "[geometry][errors][stable]") {
  CHECK(kUnobservableRel == 1e-12);
  CHECK(observable(1.01e-12, 1.0));
  CHECK_FALSE(observable(1e-12, 1.0));
  CHECK_FALSE(observable(1.0, std::numeric_limits<double>::infinity()));
  // lambda_min / lambda_max = tan^2(eps / 2) for the near-parallel pair.
  auto eps_of_ratio = [](double r) { return 2.0 * std::atan(std::sqrt(r)); };
  CHECK_NOTHROW(analyze(near_parallel_pair(eps_of_ratio(1.2e-12))));
  CHECK_THROWS_AS(analyze(near_parallel_pair(eps_of_ratio(0.8e-12))), UnobservableError);
  const InformationSpectrum s =
      information_spectrum(whitened_configuration(near_parallel_pair(eps_of_ratio(1.2e-12))));
  // s_min ~ 1.1e-6 to ~eps s_max absolute plus the axes' rounding (~1e-16 / 1e-6).
  CHECK(s.eigenvalues(0) / s.eigenvalues(2) == Approx(1.2e-12).epsilon(1e-6));
  CHECK(s.rank == 3);
}

TEST_CASE("covariance: six co-axial gyros (axial array) reach sigma^2 / sum 1/sigma_i^2 about x",
          "[geometry][covariance]") {
  std::vector<Sensor> s;
  std::vector<double> sig;
  double info = 0.0;
  for (int i = 0; i < 6; ++i) {
    const double sigma = 0.5 + 0.1 * i;
    s.push_back(single_axis_along(Eigen::Vector3d(i % 2 ? -1.0 : 1.0, 0, 0)));
    sig.push_back(sigma);
    info += 1.0 / (sigma * sigma);
  }
  const SensorArray a(s, Eigen::Map<const Eigen::VectorXd>(sig.data(), 6), Dimension::kAxial);
  REQUIRE(a.dimension() == 1);
  REQUIRE(a.H().cols() == 1);
  CHECK(a.H()(1, 0) == -1.0);
  const Analysis an = analyze(a);
  CHECK(an.trace == Approx(1.0 / info).epsilon(1e-12));
  CHECK(an.efficiency.value() == Approx(1.0).epsilon(1e-12));
  // A gyro off the x axis is refused, with the axis named.
  s.push_back(single_axis_az_el(0, 10));
  try {
    SensorArray bad(s, 1.0, Dimension::kAxial);
    FAIL("expected InvalidInput");
  } catch (const InvalidInput& e) {
    CHECK_THAT(e.what(), Catch::Contains("sensor 7 axis 1 is not along the body x axis"));
  }
}

TEST_CASE("noise model: the array owns it; a bad sigma is refused naming the sensor and axis",
          "[geometry][noise]") {
  const std::vector<Sensor> s = {single_axis_az_el(0, 0, "a"), triad_from_rotation_vector({0.1, 0.2, 0.3}, "b")};
  for (double bad : {0.0, -1.0, std::nan("")}) {
    Eigen::VectorXd sigma = Eigen::VectorXd::Constant(4, 0.04);
    sigma(2) = bad;
    CHECK_THROWS_WITH(SensorArray(s, sigma), Catch::Contains("sensor 'b' axis 2: white-noise sigma"));
  }
  CHECK_THROWS_WITH(SensorArray(s, Eigen::VectorXd::Constant(3, 0.04)),
                    Catch::Contains("one white-noise sigma per row (4), got 3"));
  SensorArray a(s, (Eigen::VectorXd(4) << 0.01, 0.02, 0.03, 0.04).finished());
  CHECK(a.axis_sigma_dps(1, 2) == Approx(0.04).epsilon(1e-15));
  CHECK(a.first_row(1) == 1);
  CHECK_THROWS_AS(a.axis_sigma_dps(0, 1), InvalidInput);
  // The specs round trip (independent axes), and are refused once R has correlations.
  const std::vector<SensorSpec> specs = sensor_specs(a);
  REQUIRE(specs.size() == 2);
  CHECK(specs[1].sigma_xyz_dps(0) == Approx(0.02).epsilon(1e-15));
  CHECK((SensorArray(specs).R() - a.R()).cwiseAbs().maxCoeff() < 1e-18);
  a.set_correlation(0, 3, 0.5);
  CHECK(a.axis_sigma_dps(1, 2) == Approx(0.04).epsilon(1e-15));  // variances kept
  CHECK_THROWS_WITH(sensor_specs(a), Catch::Contains("correlations"));
}
