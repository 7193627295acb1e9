#include <catch2/catch.hpp>

#include <gyroarray/geometry/array.hpp>
#include <gyroarray/io/array_yaml.hpp>
#include <gyroarray/io/search_spec.hpp>

using namespace gyroarray;
using namespace gyroarray::io;

TEST_CASE("array yaml: every sensor type parses into the expected axes",
          "[studies][array_yaml]") {
  const YNode n = YNode::load_string(R"(
platform: icosahedron
sensors:
  - {type: az_el, azimuth_deg: 90, elevation_deg: 0, sigma_dps: 0.1}
  - {type: axis, direction: [0, 0, 2], sigma_dps: 0.2}
  - {type: triad, rotation_vector_deg: [0, 0, 90], sigma_dps: [0.1, 0.2, 0.3]}
  - {type: triad, quaternion_wxyz: [1, 0, 0, 0], sigma_dps: 0.05}
  - {type: triad, matrix: [[1, 0, 0], [0, 1, 0], [0, 0, 1]], sigma_dps: 0.05}
  - {type: face, face: 1, sigma_dps: 0.04}
correlations:
  - {rows: [1, 2], rho: 0.5}
)",
                                     "a.yaml");
  const geometry::SensorArray a = parse_array(n);
  REQUIRE(a.rows() == 2 + 4 * 3);
  CHECK((a.H().row(0) - Eigen::RowVector3d(0, 1, 0)).norm() < 1e-15);
  CHECK((a.H().row(1) - Eigen::RowVector3d(0, 0, 1)).norm() < 1e-15);
  CHECK((a.H().row(2) - Eigen::RowVector3d(0, 1, 0)).norm() < 1e-15);  // x rotated 90 about z
  CHECK(a.R()(4, 4) == Approx(0.09));
  CHECK(a.R()(0, 1) == Approx(0.5 * 0.1 * 0.2));
  CHECK((a.H().bottomRows(3) - Eigen::Matrix3d::Identity()).norm() < 1e-15);  // face 1 = ref
}

TEST_CASE("array yaml: array_to_yaml reads back to the same H and R", "[studies][array_yaml]") {
  std::vector<geometry::SensorSpec> s;
  s.push_back({geometry::single_axis_az_el(12.3, 45.6), Eigen::Vector3d::Constant(0.07)});
  s.push_back({geometry::triad_from_rotation_vector(Eigen::Vector3d(0.1, -0.2, 0.3)), Eigen::Vector3d(0.01, 0.02, 0.03)});
  geometry::SensorArray a(s);
  a.set_correlation(0, 2, -0.25);
  const geometry::SensorArray b = parse_array(YNode::load_string(array_to_yaml(a), "rt"));
  CHECK((a.H() - b.H()).cwiseAbs().maxCoeff() == 0.0);
  CHECK((a.R() - b.R()).cwiseAbs().maxCoeff() == 0.0);
}

TEST_CASE("array yaml: bad entries point at the offending key", "[studies][array_yaml]") {
  CHECK_THROWS_WITH(parse_array(YNode::load_string("sensors:\n  - {type: axis, direction: [1, 0], sigma_dps: 1}\n", "b.yaml")),
                    Catch::Contains("b.yaml:2:") && Catch::Contains("sensors[0].direction: expected a list of 3 numbers"));
  CHECK_THROWS_WITH(parse_array(YNode::load_string("sensors:\n  - {type: triad, sigma_dps: 1}\n", "c.yaml")),
                    Catch::Contains("exactly one of"));
  CHECK_THROWS_WITH(parse_array(YNode::load_string("sensors:\n  - {type: face, face: 21, platform: icosahedron, sigma_dps: 1}\n", "d.yaml")),
                    Catch::Contains("d.yaml:2:") && Catch::Contains("sensors[0].face: expected an integer in 1..20, got 21"));
  // Checked before the number becomes an int (a cast took face 4294967297 as face 1 and
  // position 4294967298 as position 2).
  CHECK_THROWS_WITH(parse_array(YNode::load_string("sensors:\n  - {type: face, face: 4294967297, platform: icosahedron, sigma_dps: 1}\n", "d.yaml")),
                    Catch::Contains("sensors[0].face: expected an integer in 1..20, got 4294967297"));
  CHECK_THROWS_WITH(parse_array(YNode::load_string("sensors:\n  - {type: face, face: 2, position: 4294967298, platform: icosahedron, sigma_dps: 1}\n", "d.yaml")),
                    Catch::Contains("sensors[0].position: expected an integer in 1..3, got 4294967298"));
  CHECK_THROWS_WITH(parse_array(YNode::load_string("sensors:\n  - {type: face, face: 2, reference_face: 0, platform: icosahedron, sigma_dps: 1}\n", "d.yaml")),
                    Catch::Contains("sensors[0].reference_face: expected an integer in 1..20, got 0"));
  CHECK_THROWS_WITH(parse_array(YNode::load_string("sensorz: []\n", "e.yaml")),
                    Catch::Contains("did you mean 'sensors'?"));
  CHECK_THROWS_WITH(parse_array(YNode::load_string("sensors:\n  - {type: axis, direction: [1, 0, 0], sigma_dps: 0}\n", "f.yaml")),
                    Catch::Contains("sigma_dps > 0"));
}

TEST_CASE("optimize spec: YAML of an optimize run or `optimize --config`", "[studies][optimize]") {
  using namespace gyroarray;
  const io::YNode node = io::YNode::load_string(
      "n: 4\nsensor: triad\nsigma_dps: [0.03, 0.04, 0.06]\nobjective: logdet\nstarts: 3\n"
      "max_evaluations: 500\nmin_elevation_deg: -10\nmin_axis_angle_deg: 20\n",
      "opt.yaml");
  const io::OptimizeSpec s = io::parse_optimize_spec(node);
  CHECK(s.n == 4);
  CHECK(s.sensor == "triad");
  REQUIRE(s.problem.free.size() == 4u);
  CHECK(s.problem.free[0].kind == optim::FreeKind::kTriad);
  CHECK(s.problem.free[3].sigma_xyz_dps == Eigen::Vector3d(0.03, 0.04, 0.06));
  CHECK(s.problem.objective.kind == optim::ObjectiveKind::kLogDet);
  CHECK(s.problem.min_elevation_deg == -10.0);
  CHECK(s.problem.max_elevation_deg == 90.0);
  CHECK(s.problem.min_axis_angle_deg == 20.0);
  CHECK(s.options.starts == 3);
  CHECK(s.options.max_evaluations == 500);

  // Errors name the file, line and key.
  CHECK_THROWS_WITH(io::parse_optimize_spec(io::YNode::load_string("n: 0\n", "a.yaml")),
                    Catch::Contains("a.yaml:1") && Catch::Contains("1..200"));
  CHECK_THROWS_WITH(io::parse_optimize_spec(io::YNode::load_string("sensor: triad\n", "b.yaml")),
                    Catch::Contains("b.yaml") && Catch::Contains("n"));
  CHECK_THROWS_WITH(
      io::parse_optimize_spec(io::YNode::load_string("n: 3\nsigmas_dps: [1, 2]\n", "c.yaml")),
      Catch::Contains("c.yaml:2") && Catch::Contains("expected 3 values"));
  CHECK_THROWS_WITH(
      io::parse_optimize_spec(io::YNode::load_string("n: 3\nalgorithm: simplex\n", "d.yaml")),
      Catch::Contains("d.yaml:2") && Catch::Contains("simplex"));
}
