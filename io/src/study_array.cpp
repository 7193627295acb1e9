#include <gyroarray/io/study_array.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include <gyroarray/core/index_list.hpp>
#include <gyroarray/geometry/platform.hpp>
#include <gyroarray/io/array_yaml.hpp>

namespace gyroarray::io {

std::vector<int> yaml_index_list(const YNode& n, int count, const std::string& what) {
  std::string text;
  if (n.is_sequence()) {
    for (std::size_t i = 0; i < n.size(); ++i) text += (i ? "," : "") + n.at(i).as_string();
    if (text.empty()) n.fail("expected at least one entry");
  } else {
    text = n.as_string();
  }
  try {
    return core::parse_one_based_list(text, count, what, what == "positions");
  } catch (const InvalidInput& e) {
    const std::string m = e.what();
    n.fail(m.substr(m.find(": ") + 2));
  }
}

YNode array_node(const YNode& run, const YNode& study_root) {
  if (run.has("array")) return run["array"];
  const YNode a = study_root["array"];
  if (!a.defined()) run.fail("no 'array' here or at study level");
  return a;
}

/// The optional per-axis list `key` of a measured-noise sensor entry, scaled by
/// `to_si` (NaN entries: not identified); empty when the file has no such list.
std::vector<double> measured_list(const YNode& entry, const char* key, std::size_t axes, double to_si) {
  if (!entry.has(key)) return {};
  const YNode n = entry[key];
  std::vector<double> out;
  for (std::size_t a = 0; a < n.size(); ++a) {
    const YNode v = n.at(a);
    const std::string text = v.is_scalar() ? v.as_string() : "";
    if (text == ".nan" || text == ".NaN" || text == "nan") {
      out.push_back(std::numeric_limits<double>::quiet_NaN());
      continue;
    }
    const double x = v.as_double();
    if (!(x >= 0.0)) v.fail(std::string("expected ") + key + " >= 0 (or .nan: not identified)");
    out.push_back(x * to_si);
  }
  if (out.size() != axes) n.fail("expected " + std::to_string(axes) + " values (one per axis)");
  return out;
}

void apply_measured_noise(const YNode& file_node, const std::vector<geometry::Sensor>& sensors,
                          Eigen::VectorXd& sigma_rows, std::vector<MeasuredAxisTerms>& terms) {
  const std::string path = file_node.as_path();
  const YNode doc = [&] {
    try {
      return YNode::load_file(path);
    } catch (const YamlError& e) {
      file_node.fail(std::string("measured noise file: ") + e.what());
    }
  }();
  const YNode list = doc.required("measured_noise").required("sensors");
  if (list.size() < sensors.size())
    file_node.fail("the file has " + std::to_string(list.size()) + " sensors, the array " +
                   std::to_string(sensors.size()));
  Eigen::Index row = 0;
  for (std::size_t i = 0; i < sensors.size(); ++i) {
    const std::vector<double> sig = list.at(i).required("sigma_dps").as_doubles();
    if (static_cast<int>(sig.size()) != sensors[i].axis_count())
      list.at(i)["sigma_dps"].fail("expected " + std::to_string(sensors[i].axis_count()) +
                                   " values (one per axis of sensor " + std::to_string(i + 1) + ")");
    for (std::size_t a = 0; a < sig.size(); ++a) {
      if (!(sig[a] > 0)) list.at(i)["sigma_dps"].fail("expected sigma_dps > 0 deg/s");
      sigma_rows(row++) = sig[a];
    }
    // K [deg/h/sqrt(h)] -> deg/s/sqrt(s): / (3600 x 60); B [deg/h] -> deg/s: / 3600.
    const std::vector<double> K = measured_list(list.at(i), "rate_random_walk_deg_h_rt_h", sig.size(), 1.0 / 216000.0);
    const std::vector<double> B = measured_list(list.at(i), "bias_instability_deg_h", sig.size(), 1.0 / 3600.0);
    const std::vector<double> tau = measured_list(list.at(i), "tau_at_adev_min_s", sig.size(), 1.0);
    for (std::size_t a = 0; a < sig.size(); ++a) {
      MeasuredAxisTerms t;
      if (!K.empty()) t.rate_random_walk_dps_rt_s = K[a];
      if (!B.empty() && std::isfinite(B[a])) {
        if (tau.empty() || !(tau[a] > 0.0))
          list.at(i)["bias_instability_deg_h"].fail(
              "a bias instability needs the tau of its floor (tau_at_adev_min_s) to become a "
              "Gauss-Markov bias");
        t.bias_instability_dps = B[a];
        t.tau_at_adev_min_s = tau[a];
      }
      terms.push_back(t);
    }
  }
  // Kept only when some axis carries a term.
  const bool any = std::any_of(terms.begin(), terms.end(), [](const MeasuredAxisTerms& t) {
    return std::isfinite(t.rate_random_walk_dps_rt_s) || std::isfinite(t.bias_instability_dps);
  });
  if (!any) terms.clear();
}

StudyArray parse_study_array(const YNode& node) {
  StudyArray out;
  if (node.present() && !node.is_map() && !(node.raw().IsNull()))
    node.fail("expected a map: sensors (docs/array_yaml.md), file, or platform faces");
  if (node.has("sensors")) {
    out.array = parse_array(node);
    out.label = std::to_string(out.array.sensor_count()) + " sensors from " + node.file();
    return out;
  }
  if (node.has("file")) {
    node.expect_keys({"file"});
    const std::string path = node["file"].as_path();
    const YNode doc = [&] {
      try {
        return YNode::load_file(path);
      } catch (const YamlError& e) {
        node["file"].fail(std::string("array file: ") + e.what());
      }
    }();
    out.array = parse_array(doc);
    out.label = std::to_string(out.array.sensor_count()) + " sensors from " + path;
    return out;
  }
  node.expect_keys({"platform", "faces", "count", "positions", "sensor", "sigma_dps",
                    "reference_face", "reference_position", "measured_noise"});
  const std::string pname = node.get_string("platform", "icosahedron");
  const geometry::Platform platform = [&] {
    try {
      return geometry::platform_by_name(pname);
    } catch (const InvalidInput& e) {
      node["platform"].fail(e.what());
    }
  }();
  const int nf = platform.face_count();
  std::vector<int> faces;
  const YNode fn = node["faces"];
  bool testbed = false;
  if (fn.is_scalar() && fn.as_string() == "table2") {
    if (platform.name() != "icosahedron") fn.fail("'table2' maps the test bed's gyros to icosahedron faces");
    for (int f : geometry::testbed_table2_faces()) faces.push_back(f - 1);
    testbed = true;
  } else if (fn.present()) {
    faces = yaml_index_list(fn, nf, "faces");
  } else {
    for (int f = 0; f < nf; ++f) faces.push_back(f);
  }
  if (node.has("count")) {
    const long long k = node.get_int_in("count", 0, 1, static_cast<long long>(faces.size()));
    faces.resize(static_cast<std::size_t>(k));
  }
  const std::string kind_name = node.get_choice("sensor", {"triad", "single-axis", "single_axis"}, "triad");
  if (kind_name == "single_axis") node["sensor"].fail("'single_axis' is now spelled 'single-axis'");
  const geometry::SensorKind kind = geometry::parse_sensor_kind(kind_name);
  Eigen::Vector3d sig = Eigen::Vector3d::Constant(0.04);
  const YNode sn = node["sigma_dps"];
  if (sn.present()) sig = sn.is_sequence() ? sn.as_vector3() : Eigen::Vector3d::Constant(sn.as_double());
  if (!(sig.minCoeff() > 0)) sn.fail("expected sigma_dps > 0 deg/s");
  if (kind == geometry::SensorKind::kSingleAxis && sn.is_sequence())
    sn.fail("a single-axis sensor has one sigma_dps, not [x, y, z]");
  const int max_positions = platform.mounting_positions(0);
  std::vector<int> positions = {0};
  const YNode pn = node["positions"];
  if (pn.present()) positions = yaml_index_list(pn, max_positions, "positions");
  if (positions.size() != 1 && positions.size() < faces.size())
    pn.fail("expected one position for all faces or one per face (" + std::to_string(faces.size()) + ")");
  positions.resize(positions.size() == 1 ? 1 : faces.size());
  if (kind == geometry::SensorKind::kSingleAxis && pn.present())
    node.mark_inert("positions", "a single-axis sensor lies along the face normal");
  const int rf = static_cast<int>(node.get_int_in("reference_face", 1, 1, nf)) - 1;
  const int rp = static_cast<int>(node.get_int_in("reference_position", 1, 1, platform.mounting_positions(rf))) - 1;
  try {
    std::vector<geometry::Sensor> sensors = geometry::sensors_on_faces(platform, faces, positions, kind, rf, rp);
    Eigen::VectorXd sigma_rows = geometry::axis_sigmas(sensors, sig);
    if (node.has("measured_noise"))
      apply_measured_noise(node["measured_noise"], sensors, sigma_rows, out.measured_terms);
    out.array = geometry::SensorArray(std::move(sensors), sigma_rows);
  } catch (const YamlError&) {
    throw;
  } catch (const InvalidInput& e) {
    node.fail(e.what());
  }
  out.label = std::to_string(faces.size()) + " " +
              (kind == geometry::SensorKind::kTriad ? "triads" : "single-axis sensors") + " on " +
              platform.name() + (testbed ? " (test bed, Table 2)" : "");
  return out;
}

}  // namespace gyroarray::io
