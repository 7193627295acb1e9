#include <catch2/catch.hpp>
#include <cmath>

#include <gyroarray/core/errors.hpp>
#include <gyroarray/core/units.hpp>
#include <gyroarray/geometry/platform.hpp>
#include <gyroarray/geometry/sensor.hpp>

using namespace gyroarray;
using namespace gyroarray::geometry;

TEST_CASE("sensor: azimuth/elevation axis follows thesis (2.1)", "[geometry][sensor]") {
  for (double az = -180; az <= 180; az += 30) {
    for (double el = -90; el <= 90; el += 15) {
      const Sensor s = single_axis_az_el(az, el);
      const Eigen::Vector3d d = s.axes[0].direction_body;
      const double a = deg_to_rad(az), e = deg_to_rad(el);
      CHECK(d.x() == Approx(std::cos(e) * std::cos(a)).margin(1e-15));
      CHECK(d.y() == Approx(std::cos(e) * std::sin(a)).margin(1e-15));
      CHECK(d.z() == Approx(std::sin(e)).margin(1e-15));
      if (std::abs(el) < 89.9) {
        const Eigen::Vector2d back = az_el_deg(d);
        CHECK(back(1) == Approx(el).margin(1e-12));
        CHECK(std::remainder(back(0) - az, 360.0) == Approx(0.0).margin(1e-9));
      }
    }
  }
}

TEST_CASE("sensor: planar axis follows thesis (2.2)", "[geometry][sensor]") {
  const Sensor s = planar_axis(30.0);
  CHECK(s.axes[0].direction_body.x() == Approx(std::sqrt(3.0) / 2));
  CHECK(s.axes[0].direction_body.y() == Approx(0.5));
  CHECK(s.axes[0].direction_body.z() == 0.0);
}

TEST_CASE("sensor: rotation matrix, quaternion and rotation vector builders agree",
          "[geometry][sensor]") {
  const Eigen::Vector3d rv(0.3, -0.7, 1.1);
  const Eigen::Matrix3d R = rotation_from_vector(rv);
  const Sensor a = triad_from_rotation(R);
  const Sensor b = triad_from_quaternion(Eigen::Quaterniond(R));
  const Sensor c = triad_from_rotation_vector(rv);
  for (int i = 0; i < 3; ++i) {
    CHECK((a.axes[i].direction_body - R.col(i)).norm() < 1e-15);
    CHECK((b.axes[i].direction_body - R.col(i)).norm() < 1e-14);
    CHECK((c.axes[i].direction_body - R.col(i)).norm() < 1e-15);
  }
  CHECK((rotation_vector_from(R) - rv).norm() < 1e-14);
}

TEST_CASE("sensor: invalid sensors are rejected with a reason", "[geometry][sensor]") {
  CHECK_THROWS_AS(single_axis_along(Eigen::Vector3d::Zero()), InvalidInput);
  Eigen::Matrix3d reflect = Eigen::Matrix3d::Identity();
  reflect(2, 2) = -1;
  CHECK_THROWS_WITH(triad_from_rotation(reflect, "bad"),
                    Catch::Contains("not a proper rotation"));
  Sensor empty;
  CHECK_THROWS_WITH(empty.validate(), Catch::Contains("1 to 3"));
}

TEST_CASE("sensor: triad on the reference face is the identity", "[geometry][sensor]") {
  const Platform ico = icosahedron();
  const Sensor s = triad_on_face(ico, 0, 0);
  for (int i = 0; i < 3; ++i) {
    CHECK((s.axes[i].direction_body - Eigen::Vector3d::Unit(i)).norm() < 1e-15);
  }
}

TEST_CASE("sensor: axis_sigmas gives each row its axis's sigma (single-axis x, triads x y z)",
          "[geometry][sensor][noise]") {
  const std::vector<Sensor> s = {single_axis_az_el(0, 0), triad_from_rotation_vector({0.1, 0.2, 0.3}),
                                 planar_axis(40)};
  const Eigen::VectorXd r = axis_sigmas(s, Eigen::Vector3d(0.03, 0.04, 0.06));
  REQUIRE(r.size() == 5);
  CHECK(r(0) == 0.03);
  CHECK(r(1) == 0.03);
  CHECK(r(2) == 0.04);
  CHECK(r(3) == 0.06);
  CHECK(r(4) == 0.03);
  const Eigen::VectorXd q =
      axis_sigmas(s, std::vector<Eigen::Vector3d>{{1, 9, 9}, {2, 3, 4}, {5, 9, 9}});
  CHECK(q(0) == 1);
  CHECK(q(2) == 3);
  CHECK(q(3) == 4);
  CHECK(q(4) == 5);
  CHECK_THROWS_WITH(axis_sigmas(s, std::vector<Eigen::Vector3d>(2, Eigen::Vector3d::Ones())),
                    Catch::Contains("one [x, y, z] sigma per sensor (3), got 2"));
}
