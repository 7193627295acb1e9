#include <gyroarray/io/array_yaml.hpp>

#include <fmt/format.h>

#include <Eigen/Geometry>

#include <gyroarray/core/units.hpp>
#include <gyroarray/geometry/platform.hpp>

namespace gyroarray::io {

using geometry::Sensor;
using geometry::SensorArray;

namespace {
Eigen::Vector3d triad_sigmas(const YNode& node) {
  const YNode s = node.required("sigma_dps");
  Eigen::Vector3d out;
  if (s.is_sequence()) {
    out = s.as_vector3();
  } else {
    out.setConstant(s.as_double());
  }
  for (int i = 0; i < 3; ++i) {
    if (!(out(i) > 0.0)) s.fail("expected sigma_dps > 0 deg/s");
  }
  return out;
}

double single_sigma(const YNode& node) {
  const YNode s = node.required("sigma_dps");
  const double v = s.as_double();
  if (!(v > 0.0)) s.fail("expected sigma_dps > 0 deg/s, got " + s.as_string());
  return v;
}
}  // namespace

geometry::SensorSpec parse_sensor(const YNode& node, const std::string& default_platform) {
  if (!node.is_map()) node.fail("expected a sensor map with a 'type' key");
  const std::string type =
      node.get_choice("type", {"az_el", "axis", "planar", "triad", "face"}, "");
  if (type.empty()) node.fail("missing required key 'type' (az_el, axis, planar, triad, face)");
  const std::string name = node.get_string("name", "");
  try {
    if (type == "az_el") {
      node.expect_keys({"type", "name", "azimuth_deg", "elevation_deg", "sigma_dps"});
      return {geometry::single_axis_az_el(node.required("azimuth_deg").as_double(),
                                          node.required("elevation_deg").as_double(), name),
              Eigen::Vector3d::Constant(single_sigma(node))};
    }
    if (type == "axis") {
      node.expect_keys({"type", "name", "direction", "sigma_dps"});
      return {geometry::single_axis_along(node.required("direction").as_vector3(), name),
              Eigen::Vector3d::Constant(single_sigma(node))};
    }
    if (type == "planar") {
      node.expect_keys({"type", "name", "elevation_deg", "sigma_dps"});
      return {geometry::planar_axis(node.required("elevation_deg").as_double(), name),
              Eigen::Vector3d::Constant(single_sigma(node))};
    }
    if (type == "triad") {
      node.expect_keys({"type", "name", "rotation_vector_deg", "rotation_vector_rad",
                        "quaternion_wxyz", "matrix", "sigma_dps"});
      const Eigen::Vector3d sig = triad_sigmas(node);
      int given = node.has("rotation_vector_deg") + node.has("rotation_vector_rad") +
                  node.has("quaternion_wxyz") + node.has("matrix");
      if (given != 1) {
        node.fail("a triad needs exactly one of rotation_vector_deg, rotation_vector_rad, "
                  "quaternion_wxyz, matrix (R_body_sensor, rows)");
      }
      if (node.has("rotation_vector_deg")) {
        const Eigen::Vector3d rv = node["rotation_vector_deg"].as_vector3() * (kPi / 180.0);
        return {geometry::triad_from_rotation_vector(rv, name), sig};
      }
      if (node.has("rotation_vector_rad")) {
        return {geometry::triad_from_rotation_vector(node["rotation_vector_rad"].as_vector3(), name),
                sig};
      }
      if (node.has("quaternion_wxyz")) {
        const std::vector<double> q = node["quaternion_wxyz"].as_doubles();
        if (q.size() != 4) node["quaternion_wxyz"].fail("expected 4 numbers [w, x, y, z]");
        return {geometry::triad_from_quaternion(Eigen::Quaterniond(q[0], q[1], q[2], q[3]), name),
                sig};
      }
      const YNode m = node["matrix"];
      if (!m.is_sequence() || m.size() != 3) m.fail("expected 3 rows of 3 numbers");
      Eigen::Matrix3d R;
      for (int r = 0; r < 3; ++r) R.row(r) = m.at(r).as_vector3().transpose();
      return {geometry::triad_from_rotation(R, name), sig};
    }
    // face
    node.expect_keys({"type", "name", "platform", "face", "position", "reference_face",
                      "reference_position", "sigma_dps"});
    const std::string pname = node.get_string("platform", default_platform);
    if (pname.empty()) node.fail("a face sensor needs 'platform' (here or at array level)");
    geometry::Platform platform = [&] {
      try {
        return geometry::platform_by_name(pname);
      } catch (const InvalidInput& e) {
        (node.has("platform") ? node["platform"] : node).fail(e.what());
      }
    }();
    // Ranges checked before the numbers become int: a cast took face 4294967297 as face 1.
    // (Each position is checked against its own face by triad_on_face.)
    const long long faces = platform.face_count(), positions = platform.most_mounting_positions();
    node.required("face");
    const int face = static_cast<int>(node.get_int_in("face", 1, 1, faces)) - 1;
    const int pos = static_cast<int>(node.get_int_in("position", 1, 1, positions)) - 1;
    const int rf = static_cast<int>(node.get_int_in("reference_face", 1, 1, faces)) - 1;
    const int rp = static_cast<int>(node.get_int_in("reference_position", 1, 1, positions)) - 1;
    return {geometry::triad_on_face(platform, face, pos, rf, rp, name), triad_sigmas(node)};
  } catch (const YamlError&) {
    throw;
  } catch (const InvalidInput& e) {
    node.fail(e.what());
  }
}

SensorArray parse_array(const YNode& node) {
  node.expect_keys({"dimension", "platform", "sensors", "correlations", "covariance"});
  const std::string dim = node.get_choice("dimension", {"spatial", "planar", "axial"}, "spatial");
  const std::string platform = node.get_string("platform", "");
  const YNode list = node.required("sensors");
  if (!list.is_sequence() || list.size() == 0) list.fail("expected a non-empty list of sensors");
  std::vector<geometry::SensorSpec> sensors;
  for (std::size_t i = 0; i < list.size(); ++i) sensors.push_back(parse_sensor(list.at(i), platform));
  SensorArray array = [&] {
    try {
      return SensorArray(sensors, dim == "planar"  ? geometry::Dimension::kPlanar
                                  : dim == "axial" ? geometry::Dimension::kAxial
                                                   : geometry::Dimension::kSpatial);
    } catch (const InvalidInput& e) {
      list.fail(e.what());
    }
  }();
  if (node.has("covariance")) {
    const YNode c = node["covariance"];
    const int n = array.rows();
    if (!c.is_sequence() || static_cast<int>(c.size()) != n)
      c.fail("expected " + std::to_string(n) + " rows (one per sensor axis)");
    Eigen::MatrixXd R(n, n);
    for (int r = 0; r < n; ++r) {
      const std::vector<double> row = c.at(r).as_doubles();
      if (static_cast<int>(row.size()) != n) c.at(r).fail("expected " + std::to_string(n) + " numbers");
      for (int k = 0; k < n; ++k) R(r, k) = row[k];
    }
    try {
      array.set_noise_covariance(R);
    } catch (const InvalidInput& e) {
      c.fail(e.what());
    }
  }
  if (node.has("correlations")) {
    const YNode cs = node["correlations"];
    if (!cs.is_sequence()) cs.fail("expected a list of {rows: [a, b], rho: r}");
    for (std::size_t i = 0; i < cs.size(); ++i) {
      const YNode c = cs.at(i);
      c.expect_keys({"rows", "rho"});
      const std::vector<long long> rows = c.required("rows").as_ints();
      if (rows.size() != 2) c["rows"].fail("expected two 1-based row numbers");
      try {
        array.set_correlation(static_cast<int>(rows[0] - 1), static_cast<int>(rows[1] - 1),
                              c.required("rho").as_double());
      } catch (const InvalidInput& e) {
        c.fail(e.what());
      }
    }
  }
  return array;
}

std::string array_to_yaml(const SensorArray& array) {
  std::string out;
  out += fmt::format("dimension: {}\nsensors:\n",
                     array.dimension() == 2   ? "planar"
                     : array.dimension() == 1 ? "axial"
                                              : "spatial");
  for (int i = 0; i < array.sensor_count(); ++i) {
    const Sensor& s = array.sensors()[static_cast<std::size_t>(i)];
    const auto sigma = [&](int axis) { return array.axis_sigma_dps(i, axis); };
    const std::string name = s.name.empty() ? "" : fmt::format("name: \"{}\", ", s.name);
    if (s.axis_count() == 1) {
      const Eigen::Vector3d& d = s.axes[0].direction_body;
      out += fmt::format("  - {{type: axis, {}direction: [{:.17g}, {:.17g}, {:.17g}], "
                         "sigma_dps: {:.17g}}}\n",
                         name, d.x(), d.y(), d.z(), sigma(0));
    } else if (s.axis_count() == 3) {
      out += fmt::format("  - {{type: triad, {}matrix: [", name);
      for (int r = 0; r < 3; ++r) {
        out += fmt::format("{}[{:.17g}, {:.17g}, {:.17g}]", r ? ", " : "",
                           s.axes[0].direction_body(r), s.axes[1].direction_body(r),
                           s.axes[2].direction_body(r));
      }
      out += fmt::format("], sigma_dps: [{:.17g}, {:.17g}, {:.17g}]}}\n", sigma(0), sigma(1),
                         sigma(2));
    } else {
      throw InvalidInput("array_to_yaml: two-axis sensors have no YAML form yet");
    }
  }
  if (!array.diagonal_noise()) {
    out += "covariance:\n";
    for (int r = 0; r < array.rows(); ++r) {
      out += "  - [";
      for (int c = 0; c < array.rows(); ++c)
        out += fmt::format("{}{:.17g}", c ? ", " : "", array.R()(r, c));
      out += "]\n";
    }
  }
  return out;
}

}  // namespace gyroarray::io
