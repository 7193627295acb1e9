#include <gyroarray/io/report.hpp>

#include <fmt/format.h>

#include <cmath>

#include <gyroarray/geometry/sensor.hpp>

namespace gyroarray::io {

using nlohmann::json;

json to_json(const Eigen::MatrixXd& m) {
  json rows = json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    json row = json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(row);
  }
  return rows;
}

json to_json(const geometry::Analysis& a) {
  json j;
  j["dimension"] = a.dimension;
  j["trace_P_dps2"] = a.trace;
  j["sigma_axis_dps"] = std::vector<double>(a.sigma_axis_dps.data(),
                                            a.sigma_axis_dps.data() + a.sigma_axis_dps.size());
  j["mean_sigma_dps"] = a.mean_sigma_dps;
  j["rms_sigma_dps"] = a.rms_sigma_dps;
  j["log_det_P"] = a.log_det;
  j["max_eigenvalue_P_dps2"] = a.max_eigenvalue;
  j["condition_number"] = a.condition_number;
  j["near_singular"] = a.near_singular;
  j["bound_trace_dps2"] = a.bound ? json(*a.bound) : json(nullptr);
  j["efficiency"] = a.efficiency ? json(*a.efficiency) : json(nullptr);
  j["reference_sigma_dps"] = a.reference_sigma_dps > 0 ? json(a.reference_sigma_dps) : json(nullptr);
  j["improvement_percent"] = a.improvement_percent ? json(*a.improvement_percent) : json(nullptr);
  j["covariance_dps2"] = to_json(a.covariance);
  j["information_per_dps2"] = to_json(a.information);
  j["fusion"] = to_json(a.fusion);
  j["warnings"] = a.warnings;
  return j;
}

json to_json(const geometry::SensorArray& array) {
  json j;
  j["dimension"] = array.dimension();
  j["rows"] = array.rows();
  j["H"] = to_json(array.H());
  j["R_dps2"] = to_json(array.R());
  json sensors = json::array();
  for (int i = 0; i < array.sensor_count(); ++i) {
    const geometry::Sensor& s = array.sensors()[static_cast<std::size_t>(i)];
    json js;
    js["name"] = s.name;
    json axes = json::array();
    for (int a = 0; a < s.axis_count(); ++a) {
      const geometry::SensorAxis& ax = s.axes[static_cast<std::size_t>(a)];
      const Eigen::Vector2d ae = geometry::az_el_deg(ax.direction_body);
      axes.push_back({{"direction_body", {ax.direction_body.x(), ax.direction_body.y(),
                                          ax.direction_body.z()}},
                      {"azimuth_deg", ae(0)},
                      {"elevation_deg", ae(1)},
                      {"sigma_dps", array.axis_sigma_dps(i, a)}});  // sqrt(R_rr)
    }
    js["axes"] = axes;
    sensors.push_back(js);
  }
  j["sensors"] = sensors;
  return j;
}

json platform_to_json(const geometry::Platform& p, int rf, int rp) {
  json j;
  j["name"] = p.name();
  j["numbering"] = "1-based; faces sorted by outward normal: descending z, then ascending azimuth";
  j["reference_face"] = rf + 1;
  j["reference_position"] = rp + 1;
  json verts = json::array();
  for (const auto& v : p.vertices()) verts.push_back({v.x(), v.y(), v.z()});
  j["vertices"] = verts;
  json edges = json::array();
  for (const auto& e : p.edges()) edges.push_back({e.a + 1, e.b + 1});
  j["edges"] = edges;
  json faces = json::array();
  for (int f = 0; f < p.face_count(); ++f) {
    const auto& face = p.faces()[f];
    json jf;
    jf["face"] = f + 1;
    std::vector<int> vs;
    for (int v : face.vertices) vs.push_back(v + 1);
    jf["vertices"] = vs;
    jf["normal"] = {face.normal.x(), face.normal.y(), face.normal.z()};
    json frames = json::array();
    for (int pos = 0; pos < p.mounting_positions(f); ++pos) {
      frames.push_back({{"position", pos + 1},
                        {"R_ref_panel", to_json(p.frame_relative(f, pos, rf, rp))}});
    }
    jf["frames"] = frames;
    faces.push_back(jf);
  }
  j["faces"] = faces;
  return j;
}

std::string analysis_table(const geometry::Analysis& a) {
  std::string out;
  const char* axes = "xyz";
  out += fmt::format("  {:<34} {:.6g} (deg/s)^2\n", "trace(P) (PI)", a.trace);
  for (int i = 0; i < a.dimension; ++i)
    out += fmt::format("  {:<34} {:.6g} deg/s\n", fmt::format("1-sigma {}", axes[i]),
                       a.sigma_axis_dps(i));
  out += fmt::format("  {:<34} {:.6g} deg/s\n", "mean 1-sigma over axes", a.mean_sigma_dps);
  if (a.improvement_percent)
    out += fmt::format("  {:<34} {:.2f} % (vs one sensor of {:.4g} deg/s)\n",
                       "improvement IM (5.3)", *a.improvement_percent, a.reference_sigma_dps);
  out += fmt::format("  {:<34} {:.6g}\n", "log det P", a.log_det);
  out += fmt::format("  {:<34} {:.6g} (deg/s)^2\n", "largest eigenvalue of P", a.max_eigenvalue);
  out += fmt::format("  {:<34} {:.6g}\n", "condition number", a.condition_number);
  if (a.bound) {
    out += fmt::format("  {:<34} {:.6g} (deg/s)^2\n", "bound d^2/sum(1/sigma_i^2)", *a.bound);
    out += fmt::format("  {:<34} {:.6f}\n", "efficiency (bound / trace)", *a.efficiency);
  }
  for (const auto& w : a.warnings) out += "  warning: " + w + "\n";
  return out;
}

std::string platform_table(const geometry::Platform& p, int rf, int rp) {
  std::string out = fmt::format(
      "{}: {} vertices, {} edges, {} faces (numbered from 1; frames relative to face {} "
      "position {})\n",
      p.name(), p.vertices().size(), p.edges().size(), p.face_count(), rf + 1, rp + 1);
  out += fmt::format("  {:>4}  {:<16} {:>26}  {:>8} {:>8}   {}\n", "face", "vertices",
                     "outward normal", "az_deg", "el_deg", "panel x,y,z axes in reference frame (pos 1)");
  for (int f = 0; f < p.face_count(); ++f) {
    const auto& face = p.faces()[f];
    std::string vs;
    for (int v : face.vertices) vs += fmt::format("{}{}", vs.empty() ? "" : ",", v + 1);
    const Eigen::Vector2d ae = geometry::az_el_deg(face.normal);
    const Eigen::Matrix3d R = p.frame_relative(f, 0, rf, rp);
    out += fmt::format(
        "  {:>4}  {:<16} [{:7.4f} {:7.4f} {:7.4f}]  {:8.3f} {:8.3f}   "
        "x[{:6.3f} {:6.3f} {:6.3f}] y[{:6.3f} {:6.3f} {:6.3f}] z[{:6.3f} {:6.3f} {:6.3f}]\n",
        f + 1, vs, face.normal.x(), face.normal.y(), face.normal.z(), ae(0), ae(1), R(0, 0),
        R(1, 0), R(2, 0), R(0, 1), R(1, 1), R(2, 1), R(0, 2), R(1, 2), R(2, 2));
  }
  return out;
}

std::string array_table(const geometry::SensorArray& array) {
  std::string out = fmt::format("array: {} sensors, {} rows of H (sensor order, then x, y, z)\n",
                                array.sensor_count(), array.rows());
  out += fmt::format("  {:>4} {:<28} {:>4}  {:>28}  {:>8} {:>8} {:>10}\n", "row", "sensor", "axis",
                     "direction (body frame)", "az_deg", "el_deg", "sigma_dps");
  int r = 0;
  for (const auto& s : array.sensors()) {
    for (int a = 0; a < s.axis_count(); ++a, ++r) {
      const auto& d = s.axes[a].direction_body;
      const Eigen::Vector2d ae = geometry::az_el_deg(d);
      out += fmt::format("  {:>4} {:<28} {:>4}  [{:8.5f} {:8.5f} {:8.5f}]  {:8.3f} {:8.3f} {:10.4g}\n",
                         r + 1, s.name.substr(0, 28), "xyz"[a], d.x(), d.y(), d.z(), ae(0), ae(1),
                         std::sqrt(array.R()(r, r)));
    }
  }
  if (!array.diagonal_noise()) out += "  (R has correlations between rows)\n";
  return out;
}

namespace {

struct TermInfo {
  const char* name;        // "N angle random walk"
  const char* key;         // "N"
  const char* unit;        // of NoiseTerms
  const char* sheet_unit;  // data-sheet unit
  double to_sheet;         // factor
};
const TermInfo kTerms[5] = {
    {"Q quantization", "Q", "deg", "arcsec", 3600.0},
    {"N angle random walk", "N", "deg/sqrt(s)", "deg/sqrt(h)", 60.0},
    {"B bias instability", "B", "deg/s", "deg/h", 3600.0},
    {"K rate random walk", "K", "deg/s/sqrt(s)", "deg/h/sqrt(h)", 216000.0},
    {"R rate ramp", "R", "deg/s^2", "deg/h^2", 12960000.0},
};

}  // namespace

json noise_fit_json(const sim::NoiseFit& fit) {
  json terms = json::object();
  for (int j = 0; j < 5; ++j) {
    const sim::TermEstimate& e = fit.estimate[static_cast<std::size_t>(j)];
    const TermInfo& ti = kTerms[j];
    if (!e.identified) {
      terms[ti.key] = {{"identified", false}, {"evidence_delta_deviance", e.delta_deviance}};
      continue;
    }
    terms[ti.key] = {{"identified", true},
                     {"value", e.value},
                     {"unit", ti.unit},
                     {"ci95", {e.low, e.high}},
                     {"value_sheet", e.value * ti.to_sheet},
                     {"ci95_sheet", {e.low * ti.to_sheet, e.high * ti.to_sheet}},
                     {"sheet_unit", ti.sheet_unit},
                     {"tau_range_s", {e.tau_min_s, e.tau_max_s}},
                     {"evidence_delta_deviance", std::isfinite(e.delta_deviance) ? json(e.delta_deviance) : json()}};
  }
  return {{"convention", "IEEE Std 952: AVAR = 3Q^2/tau^2 + N^2/tau + (2 ln2/pi) B^2 + K^2 tau/3 + R^2 tau^2/2; "
                         "minimum ADEV = 0.6643 B"},
          {"method", fit.method},
          {"terms", terms},
          {"quality", {{"deviance", fit.deviance}, {"dof", fit.dof}, {"p_value", fit.p_value},
                       {"adequate", fit.adequate}, {"text", fit.quality}}},
          {"points", fit.points}};
}

std::string noise_fit_table(const sim::NoiseFit& fit) {
  std::string t =
      "IEEE-952 fit (AVAR = 3Q^2/tau^2 + N^2/tau + (2 ln2/pi) B^2 + K^2 tau/3 + R^2 tau^2/2): a term\n"
      "is kept only when dropping it raises the deviance by more than " +
      fmt::format("{:.4g}", fit.threshold) + " (chi-square(1), 0.1 %); 95 % intervals:\n";
  for (int j = 0; j < 5; ++j) {
    const sim::TermEstimate& e = fit.estimate[static_cast<std::size_t>(j)];
    const TermInfo& ti = kTerms[j];
    if (!e.identified) {
      t += fmt::format("  {:<22} not identified\n", ti.name);
      continue;
    }
    t += fmt::format("  {:<22} {:11.5g} {:<14} [{:.4g}, {:.4g}] = {:.5g} {} ; from tau {:.3g} .. {:.3g} s\n", ti.name,
                     e.value, ti.unit, e.low, e.high, e.value * ti.to_sheet, ti.sheet_unit, e.tau_min_s, e.tau_max_s);
  }
  t += "  fit quality: " + fit.quality + "\n";
  return t;
}

void put_noise_fit(Group& g, const sim::NoiseFit& fit) {
  for (int j = 0; j < 5; ++j) {
    const sim::TermEstimate& e = fit.estimate[static_cast<std::size_t>(j)];
    const TermInfo& ti = kTerms[j];
    if (!e.identified) {
      g.attributes[std::string(ti.key) + "_status"] = "not identified";
      continue;
    }
    g.attributes[std::string(ti.key) + "_status"] = "identified";
    g.datasets[ti.key] = Dataset::scalar(e.value, ti.unit, ti.name);
    g.datasets[std::string(ti.key) + "_ci95"] = Dataset::vector({e.low, e.high}, ti.unit, "95 % interval");
    g.datasets[std::string(ti.key) + "_tau_range"] = Dataset::vector({e.tau_min_s, e.tau_max_s}, "s",
                                                                    "taus where the term is at least half the AVAR");
  }
  g.attributes["fit_method"] = fit.method;
  g.attributes["fit_quality"] = fit.quality;
  g.datasets["fit_deviance"] = Dataset::scalar(fit.deviance, "1");
  g.datasets["fit_p_value"] = Dataset::scalar(fit.p_value, "1");
}

}  // namespace gyroarray::io
