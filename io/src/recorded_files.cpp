#include <gyroarray/io/recorded_files.hpp>

#include <gyroarray/io/report.hpp>

#include <fmt/format.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <map>
#include <optional>
#include <utility>

#include <gyroarray/core/errors.hpp>
#include <gyroarray/io/results.hpp>
#include <gyroarray/io/yaml.hpp>

#include <nlohmann/json.hpp>

namespace gyroarray::io {

using namespace gyroarray::recorded;

namespace {


std::string yaml_list(const std::vector<SensorCharacterization>::value_type& s,
                      double (*get)(const AxisCharacterization&)) {
  std::string out = "[";
  for (std::size_t i = 0; i < s.axes.size(); ++i)
    out += fmt::format("{}{:.9g}", i ? ", " : "", get(s.axes[i]));
  return out + "]";
}

std::string yaml_quote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

/// The fitted value of `term` [NoiseTerms unit] times `scale`, NaN when the axis has no
/// fit or the fit does not identify the term (never 0 for "not identified").
double term(const AxisCharacterization& a, NoiseTerm t, double scale = 1.0) {
  return a.fit ? scale * sim::term_or_nan(*a.fit, t) : std::nan("");
}

}  // namespace

namespace {

struct FittedAxis {
  std::string channel;
  const std::optional<sim::NoiseFit>* fit;
  std::string note;
};

KalibrNoise kalibr_from(const std::vector<FittedAxis>& axes, double rate_hz, const std::string& sensor,
                        const std::string& source) {
  KalibrNoise k;
  k.update_rate_hz = rate_hz;
  for (const FittedAxis& a : axes) {
    if (!*a.fit)
      throw InvalidInput(fmt::format("Kalibr noise: axis {} of {} has no IEEE-952 fit ({}); use the "
                                     "overlapping or non-overlapping estimator",
                                     a.channel, sensor, a.note.empty() ? "none" : a.note));
    AxisNoise n;
    n.axis = a.channel;
    for (auto [term, value] : {std::pair{NoiseTerm::kN, &n.N_deg_rt_s}, std::pair{NoiseTerm::kK, &n.K_dps_rt_s}}) {
      const std::optional<double> v = identified_term(**a.fit, term);
      if (!v)
        throw InvalidInput(fmt::format(
            "Kalibr noise: the IEEE-952 fit does not identify {} on axis {} of {} ({}), so the Kalibr {} "
            "cannot be written; a longer record shows more of the Allan curve",
            term_description(term), a.channel, sensor, source,
            term == NoiseTerm::kN ? "gyroscope_noise_density" : "gyroscope_random_walk"));
      *value = *v;
    }
    k.axes.push_back(n);
  }
  if (k.axes.empty()) throw InvalidInput("Kalibr noise: " + source + " has no axes");
  return k;
}

}  // namespace

KalibrNoise kalibr_noise(const SensorCharacterization& sensor) {
  std::vector<FittedAxis> axes;
  for (const AxisCharacterization& a : sensor.axes) axes.push_back({a.channel, &a.fit, a.note});
  return kalibr_from(axes, sensor.rate_hz, sensor.sensor, sensor.source);
}

KalibrNoise kalibr_noise(const recorded::AllanAnalysis& analysis) {
  std::vector<FittedAxis> axes;
  for (const recorded::ChannelAllan& c : analysis.channels) axes.push_back({c.channel, &c.fit, c.note});
  return kalibr_from(axes, analysis.rate_hz, analysis.sensor, analysis.source);
}

std::string kalibr_imu_yaml(const KalibrNoise& k, const std::string& source, const std::string& rostopic) {
  double density = 0.0, walk = 0.0;
  std::string axes, dens, walks;
  for (std::size_t i = 0; i < k.axes.size(); ++i) {
    density = std::max(density, k.axes[i].N_deg_rt_s * kKalibrRadPerDeg);
    walk = std::max(walk, k.axes[i].K_dps_rt_s * kKalibrRadPerDeg);
    axes += fmt::format("{}{}", i ? ", " : "", yaml_quote(k.axes[i].axis));
    dens += fmt::format("{}{:.9g}", i ? ", " : "", k.axes[i].N_deg_rt_s * kKalibrRadPerDeg);
    walks += fmt::format("{}{:.9g}", i ? ", " : "", k.axes[i].K_dps_rt_s * kKalibrRadPerDeg);
  }
  std::string y = "# Kalibr IMU noise (gyroscope), written by gyroarray from the IEEE-952 fit of\n";
  y += "# " + source + " (docs/recorded.md). Continuous time: noise density = N x pi/180,\n";
  y += "# random walk = K x pi/180; one value for the IMU: the largest axis. Add the\n";
  y += "# accelerometer_noise_density and accelerometer_random_walk of your IMU for Kalibr.\n";
  y += fmt::format("gyroscope_noise_density: {:.9g}   # [rad/s/sqrt(Hz)]\n", density);
  y += fmt::format("gyroscope_random_walk: {:.9g}     # [rad/s^2/sqrt(Hz)]\n", walk);
  y += "rostopic: " + yaml_quote(rostopic) + "\n";
  y += fmt::format("update_rate: {:.9g}               # [Hz]\n", k.update_rate_hz);
  y += "# per axis (gyroarray; Kalibr ignores these keys)\n";
  y += "gyroarray_axes: [" + axes + "]\n";
  y += "gyroarray_gyroscope_noise_density: [" + dens + "]   # [rad/s/sqrt(Hz)]\n";
  y += "gyroarray_gyroscope_random_walk: [" + walks + "]   # [rad/s^2/sqrt(Hz)]\n";
  return y;
}

KalibrNoise read_kalibr_imu_yaml(const std::string& path) {
  const io::YNode doc = io::YNode::load_file(path);
  if (!doc.is_map()) doc.fail("expected a Kalibr imu.yaml (a mapping with gyroscope_noise_density, ...)");
  auto positive = [](const io::YNode& n, const char* unit) {
    const double v = n.as_double();
    if (!(v > 0.0) || !std::isfinite(v)) n.fail(fmt::format("expected a value > 0 {}", unit));
    return v;
  };
  KalibrNoise k;
  const double density = positive(doc.required("gyroscope_noise_density"), "rad/s/sqrt(Hz)");
  const double walk = positive(doc.required("gyroscope_random_walk"), "rad/s^2/sqrt(Hz)");
  k.update_rate_hz = positive(doc.required("update_rate"), "Hz");
  if (doc.has("gyroarray_gyroscope_noise_density")) {
    const io::YNode names = doc.required("gyroarray_axes");
    const io::YNode dn = doc.required("gyroarray_gyroscope_noise_density");
    const io::YNode wn = doc.required("gyroarray_gyroscope_random_walk");
    if (!names.is_sequence() || !dn.is_sequence() || !wn.is_sequence() || names.size() != dn.size() ||
        names.size() != wn.size() || names.size() == 0)
      dn.fail("expected lists of one value per axis of gyroarray_axes");
    for (std::size_t i = 0; i < names.size(); ++i)
      k.axes.push_back(AxisNoise{names.at(i).as_string(),
                                 positive(dn.at(i), "rad/s/sqrt(Hz)") / kKalibrRadPerDeg,
                                 positive(wn.at(i), "rad/s^2/sqrt(Hz)") / kKalibrRadPerDeg});
  } else {
    for (const char* a : {"x", "y", "z"})
      k.axes.push_back(AxisNoise{a, density / kKalibrRadPerDeg, walk / kKalibrRadPerDeg});
  }
  return k;
}

namespace {

nlohmann::json plot_curve(const std::string& label, const sim::AllanResult& r,
                          const std::optional<sim::NoiseFit>& fit) {
  nlohmann::json c;
  c["label"] = label;
  c["estimator"] = sim::to_string(r.estimator);
  std::vector<double> tau, dev, lo, hi;
  for (const auto& p : r.points) {
    tau.push_back(p.tau_s);
    dev.push_back(p.deviation);
    lo.push_back(p.deviation_low);
    hi.push_back(p.deviation_high);
  }
  c["tau_s"] = tau;
  c["adev_dps"] = dev;
  c["low_dps"] = lo;
  c["high_dps"] = hi;
  nlohmann::json terms = nlohmann::json::object();
  if (fit) {
    const std::pair<NoiseTerm, const char*> keys[] = {{NoiseTerm::kQ, "Q_deg"},
                                                      {NoiseTerm::kN, "N_deg_rt_s"},
                                                      {NoiseTerm::kB, "B_dps"},
                                                      {NoiseTerm::kK, "K_dps_rt_s"},
                                                      {NoiseTerm::kR, "R_dps_per_s"}};
    for (const auto& [term, key] : keys)
      if (const std::optional<double> v = identified_term(*fit, term)) terms[key] = *v;
  }
  c["terms"] = terms;
  return c;
}

}  // namespace

std::string allan_plot_data(const recorded::AllanAnalysis& analysis, const std::string& title) {
  nlohmann::json d;
  d["title"] = title;
  d["confidence"] = analysis.channels.empty() ? 0.683 : analysis.channels[0].allan.confidence;
  d["curves"] = nlohmann::json::array();
  for (const recorded::ChannelAllan& c : analysis.channels)
    d["curves"].push_back(plot_curve(c.channel, c.allan, c.fit));
  return d.dump(1) + "\n";
}

Group allan_group(const recorded::AllanAnalysis& analysis) {
  Group g;
  g.attributes["sensor"] = analysis.sensor;
  g.numbers["rate_hz"] = analysis.rate_hz;
  for (std::size_t i = 0; i < analysis.channels.size(); ++i) {
    const recorded::ChannelAllan& c = analysis.channels[i];
    Group& cg = g.group(std::to_string(i + 1));
    cg.attributes["channel"] = c.channel;
    std::vector<double> tau, dev, lo, hi;
    for (const sim::AllanPoint& p : c.allan.points) {
      tau.push_back(p.tau_s);
      dev.push_back(p.deviation);
      lo.push_back(p.deviation_low);
      hi.push_back(p.deviation_high);
    }
    cg.datasets["tau"] = Dataset::vector(tau, "s");
    cg.datasets["adev"] = Dataset::vector(dev, "deg/s");
    cg.datasets["adev_low"] = Dataset::vector(lo, "deg/s");
    cg.datasets["adev_high"] = Dataset::vector(hi, "deg/s");
    if (c.fit) {
      put_noise_fit(cg.group("fit"), *c.fit);
    } else {
      cg.attributes["fit_note"] = c.note;
    }
  }
  return g;
}

std::string allan_fit_tables(const recorded::AllanAnalysis& analysis) {
  std::string t;
  for (const recorded::ChannelAllan& c : analysis.channels) {
    t += fmt::format("  {} ({} taus from {:.4g} s):\n", c.channel, c.allan.points.size(),
                     c.allan.points.empty() ? 0.0 : c.allan.points.front().tau_s);
    t += c.fit ? noise_fit_table(*c.fit) : "  no fit: " + c.note + "\n";
  }
  return t;
}

std::string allan_plot_data(const std::vector<SensorCharacterization>& sensors, const std::string& title) {
  nlohmann::json d;
  d["title"] = title;
  d["confidence"] = 0.683;
  d["curves"] = nlohmann::json::array();
  for (const SensorCharacterization& s : sensors)
    for (const AxisCharacterization& a : s.axes) {
      d["confidence"] = a.allan.confidence;
      d["curves"].push_back(plot_curve(sensors.size() > 1 ? s.sensor + " " + a.channel : a.channel, a.allan, a.fit));
    }
  return d.dump(1) + "\n";
}

KnownBiasMatch parse_known_bias_match(const std::string& text) {
  if (text == "name") return KnownBiasMatch::kByName;
  if (text == "order") return KnownBiasMatch::kByOrder;
  throw InvalidInput("known-bias match '" + text + "': expected name or order");
}

std::vector<std::vector<double>> known_biases_from_noise_yaml(const std::string& path,
                                                              const std::vector<Recording>& recordings,
                                                              KnownBiasMatch match) {
  const io::YNode doc = io::YNode::load_file(path);
  const io::YNode list = doc.required("measured_noise").required("sensors");
  if (!list.is_sequence()) list.fail("expected a list of sensors (as gyroarray characterize --yaml writes)");
  std::vector<std::string> names;
  for (std::size_t i = 0; i < list.size(); ++i) names.push_back(list.at(i).required("name").as_string());
  auto joined = [](const std::vector<std::string>& v) {
    std::string s;
    for (const auto& x : v) s += (s.empty() ? "'" : ", '") + x + "'";
    return s.empty() ? std::string("none") : s;
  };
  if (match == KnownBiasMatch::kByOrder && list.size() != recordings.size())
    list.fail(fmt::format("{} sensors for {} recordings (matched in order: one per file)", list.size(),
                          recordings.size()));
  std::vector<std::vector<double>> out;
  for (std::size_t r = 0; r < recordings.size(); ++r) {
    const Recording& rec = recordings[r];
    std::size_t i = r;
    if (match == KnownBiasMatch::kByName) {
      const auto it = std::find(names.begin(), names.end(), rec.sensor);
      if (it == names.end())
        list.fail(fmt::format("no sensor named '{}' (recording {}, {}); the file has {}; if the names "
                              "differ, pair the sensors by order (--known-bias-match order)",
                              rec.sensor, r + 1, rec.source, joined(names)));
      if (std::count(names.begin(), names.end(), rec.sensor) > 1)
        list.fail(fmt::format("sensor name '{}' appears more than once", rec.sensor));
      i = static_cast<std::size_t>(it - names.begin());
    }
    const io::YNode s = list.at(i);
    const io::YNode axes_node = s.required("axes");
    std::vector<std::string> axes;
    for (std::size_t a = 0; a < axes_node.size(); ++a) axes.push_back(axes_node.at(a).as_string());
    const io::YNode bias_node = s.required("bias_dps");
    const std::vector<double> bias = bias_node.as_doubles();
    if (bias.size() != axes.size())
      bias_node.fail(fmt::format("{} values for {} axes ({})", bias.size(), axes.size(), joined(axes)));
    std::vector<double> b;
    for (const Channel& ch : rec.channels) {
      const auto it = std::find(axes.begin(), axes.end(), ch.name);
      if (it == axes.end())
        axes_node.fail(fmt::format("sensor '{}' has no axis '{}' (channel of {}); its axes are {}",
                                   names[i], ch.name, rec.source, joined(axes)));
      const std::size_t a = static_cast<std::size_t>(it - axes.begin());
      if (!std::isfinite(bias[a])) bias_node.at(a).fail("expected a finite bias [deg/s]");
      b.push_back(bias[a]);
    }
    out.push_back(std::move(b));
  }
  return out;
}

Recording read_rate_reference(const std::string& path, const ImportOptions& options) {
  ImportOptions io = options;
  if (io.format == FileFormat::kAuto) io.format = FileFormat::kText;
  const Imported im = [&] {
    try {
      return import_file(path, io);
    } catch (const InvalidInput& e) {
      const std::string what = e.what();
      throw InvalidInput(what.find(path) == std::string::npos ? "reference " + path + ": " + what
                                                              : "reference: " + what);
    }
  }();
  for (const Finding& f : im.findings)
    if (f.severity == Severity::kError)
      throw InvalidInput(fmt::format("reference {}:{}: {} (the reference log must be clean)", path,
                                     f.first_line, f.message));
  const Recording& r = im.recording;
  if (!r.time_s)
    throw InvalidInput("reference " + path + ": no time column (give the reference's time column)");
  if (r.channels.size() != 3)
    throw InvalidInput(fmt::format("reference {}: {} rate columns, expected 3 (body x, y, z)", path,
                                   r.channels.size()));
  if (r.size() < 2) throw InvalidInput("reference " + path + ": fewer than 2 samples");
  const std::vector<double>& t = *r.time_s;
  for (std::size_t k = 1; k < t.size(); ++k)
    if (!(t[k] > t[k - 1]))
      throw InvalidInput(fmt::format("reference {}:{}: time {:.9g} s is not after {:.9g} s on line {} "
                                     "(the reference times must increase)",
                                     path, r.line[k], t[k], t[k - 1], r.line[k - 1]));
  return r;
}

std::string noise_yaml(const std::vector<SensorCharacterization>& sensors) {
  std::string y =
      "# Measured sensor noise, written by gyroarray characterize (docs/recorded.md).\n"
      "# Per sensor, per-axis lists in channel order. sigma_dps: white-noise 1-sigma per sample\n"
      "# (Sheppard-corrected when the data are quantized and the correction is reliable).\n"
      "# IEEE Std 952 terms from the overlapping Allan variance fit (REFERENCE.md section 7):\n"
      "# N = ARW, B = bias instability (min ADEV = 0.6643 B), K = rate random walk.\n"
      "measured_noise:\n  sensors:\n";
  for (const SensorCharacterization& s : sensors) {
    y += fmt::format("    - name: {}\n      source: {}\n", yaml_quote(s.sensor), yaml_quote(s.source));
    y += fmt::format("      rate_hz: {:.9g}\n      time_base: {}\n", s.rate_hz, to_string(s.time_base));
    y += fmt::format("      samples: {}\n", s.axes.empty() ? 0 : s.axes[0].samples);
    std::string axes = "[";
    for (std::size_t i = 0; i < s.axes.size(); ++i) axes += (i ? ", " : "") + yaml_quote(s.axes[i].channel);
    y += "      axes: " + axes + "]\n";
    y += "      sigma_dps: " + yaml_list(s, [](const AxisCharacterization& a) { return a.sigma_dps; }) + "\n";
    y += "      std_dps: " + yaml_list(s, [](const AxisCharacterization& a) { return a.moments.std; }) + "\n";
    y += "      bias_dps: " + yaml_list(s, [](const AxisCharacterization& a) { return a.moments.mean; }) + "\n";
    y += "      quant_step_dps: " + yaml_list(s, [](const AxisCharacterization& a) { return a.quant_step_dps; }) + "\n";
    y += "      skewness: " + yaml_list(s, [](const AxisCharacterization& a) { return a.moments.skewness; }) + "\n";
    y += "      kurtosis: " + yaml_list(s, [](const AxisCharacterization& a) { return a.moments.kurtosis; }) + "\n";
    y += "      arw_deg_rt_h: " + yaml_list(s, [](const AxisCharacterization& a) {
           return term(a, NoiseTerm::kN, 60.0);
         }) + "\n";
    y += "      bias_instability_deg_h: " + yaml_list(s, [](const AxisCharacterization& a) {
           return term(a, NoiseTerm::kB, 3600.0);
         }) + "\n";
    y += "      bias_instability_readoff_deg_h: " + yaml_list(s, [](const AxisCharacterization& a) {
           return a.bias_instability_readoff_dps * 3600.0;
         }) + "\n";
    y += "      rate_random_walk_deg_h_rt_h: " + yaml_list(s, [](const AxisCharacterization& a) {
           return term(a, NoiseTerm::kK, 216000.0);
         }) + "\n";
    y += "      quantization_noise_deg: " + yaml_list(s, [](const AxisCharacterization& a) {
           return term(a, NoiseTerm::kQ);
         }) + "\n";
    y += "      rate_ramp_deg_h2: " + yaml_list(s, [](const AxisCharacterization& a) {
           return term(a, NoiseTerm::kR, 12960000.0);
         }) + "\n";
    y += "      adev_min_dps: " + yaml_list(s, [](const AxisCharacterization& a) { return a.adev_min_dps; }) + "\n";
    y += "      tau_at_adev_min_s: " + yaml_list(s, [](const AxisCharacterization& a) { return a.tau_at_min_s; }) + "\n";
  }
  // fmt prints NaN as "nan"; YAML spells it .nan.
  std::string out;
  for (std::size_t i = 0; i < y.size(); ++i) {
    if (y.compare(i, 3, "nan") == 0 && i > 0 && (y[i - 1] == ' ' || y[i - 1] == '[') &&
        (i + 3 == y.size() || y[i + 3] == ',' || y[i + 3] == ']')) {
      out += ".nan";
      i += 2;
    } else {
      out += y[i];
    }
  }
  return out;
}

std::string characterization_csv(const std::vector<SensorCharacterization>& sensors) {
  std::string c =
      "sensor,channel,samples,rate_hz,time_base,quant_step_dps,mean_dps,std_dps,std_low_dps,"
      "std_high_dps,std_sheppard_dps,sheppard_reliable,skewness,kurtosis,sigma_dps,"
      "N_deg_rt_s,arw_deg_rt_h,B_dps,bias_instability_deg_h,K_dps_rt_s,"
      "rate_random_walk_deg_h_rt_h,Q_deg,R_dps_per_s,adev_min_dps,tau_at_adev_min_s,"
      "bias_instability_readoff_deg_h\n";
  for (const auto& s : sensors) {
    for (const auto& a : s.axes) {
      const double nan = std::nan("");
      c += fmt::format(
          "{},{},{},{:.9g},{},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{},{:.9g},{:.9g},{:.9g},"
          "{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g}\n",
          s.sensor, a.channel, a.samples, a.rate_hz, to_string(s.time_base), a.quant_step_dps,
          a.moments.mean, a.moments.std, a.std_interval.low, a.std_interval.high,
          a.sheppard ? a.sheppard->corrected.std : nan,
          a.sheppard ? (a.sheppard->unreliable ? "no" : "yes") : "", a.moments.skewness,
          a.moments.kurtosis, a.sigma_dps, term(a, NoiseTerm::kN),
          term(a, NoiseTerm::kN, 60.0), term(a, NoiseTerm::kB), term(a, NoiseTerm::kB, 3600.0),
          term(a, NoiseTerm::kK), term(a, NoiseTerm::kK, 216000.0), term(a, NoiseTerm::kQ),
          term(a, NoiseTerm::kR), a.adev_min_dps, a.tau_at_min_s,
          a.bias_instability_readoff_dps * 3600.0);
    }
  }
  return c;
}

std::string allan_csv(const std::vector<SensorCharacterization>& sensors) {
  std::string c = "sensor,channel,estimator,tau_s,m,adev_dps,adev_low_dps,adev_high_dps,terms,edf\n";
  for (const auto& s : sensors)
    for (const auto& a : s.axes)
      for (const auto& p : a.allan.points)
        c += fmt::format("{},{},{},{:.9g},{},{:.9g},{:.9g},{:.9g},{},{:.6g}\n", s.sensor, a.channel,
                         sim::to_string(a.allan.estimator), p.tau_s, p.m, p.deviation,
                         p.deviation_low, p.deviation_high, p.terms, p.edf);
  return c;
}

Group characterization_group(const std::vector<SensorCharacterization>& sensors) {
  Group root;
  std::map<std::string, std::string> sensor_of_group;  // group name -> source, for the error
  for (const auto& s : sensors) {
    std::string gname = s.sensor.empty() ? "sensor" : s.sensor;
    std::replace(gname.begin(), gname.end(), '/', '_');
    if (!sensor_of_group.emplace(gname, s.source).second)
      throw InvalidInput(fmt::format("HDF5 characterisation: sensors of {} and {} would both be "
                                     "group '/{}' (sensor labels must differ: rename a file)",
                                     sensor_of_group[gname], s.source, gname));
    Group& g = root.group(gname);
    g.attributes["source"] = s.source;
    g.attributes["time_base"] = s.time_base_note;
    g.numbers["rate_hz"] = s.rate_hz;
    for (const auto& a : s.axes) {
      std::string cname = a.channel;
      std::replace(cname.begin(), cname.end(), '/', '_');
      if (g.groups.count(cname))
        throw InvalidInput(fmt::format("HDF5 characterisation: {} has two channels named '{}' "
                                       "(give distinct names with --names)",
                                       s.source, cname));
      Group& c = g.group(cname);
      c.numbers["samples"] = static_cast<double>(a.samples);
      c.numbers["mean_dps"] = a.moments.mean;
      c.numbers["std_dps"] = a.moments.std;
      c.numbers["std_sheppard_dps"] = a.sheppard ? a.sheppard->corrected.std : std::nan("");
      c.numbers["sigma_dps"] = a.sigma_dps;
      c.numbers["skewness"] = a.moments.skewness;
      c.numbers["kurtosis"] = a.moments.kurtosis;
      c.numbers["quant_step_dps"] = a.quant_step_dps;
      c.numbers["adev_min_dps"] = a.adev_min_dps;
      c.numbers["tau_at_adev_min_s"] = a.tau_at_min_s;
      c.numbers["bias_instability_readoff_dps"] = a.bias_instability_readoff_dps;
      if (a.fit) {
        c.numbers["N_deg_rt_s"] = term(a, NoiseTerm::kN);
        c.numbers["B_dps"] = term(a, NoiseTerm::kB);
        c.numbers["K_dps_rt_s"] = term(a, NoiseTerm::kK);
        c.numbers["Q_deg"] = term(a, NoiseTerm::kQ);
        c.numbers["R_dps_per_s"] = term(a, NoiseTerm::kR);
      }
      c.attributes["allan_estimator"] = sim::to_string(a.allan.estimator);
      std::vector<double> tau, dev, lo, hi;
      for (const auto& p : a.allan.points) {
        tau.push_back(p.tau_s);
        dev.push_back(p.deviation);
        lo.push_back(p.deviation_low);
        hi.push_back(p.deviation_high);
      }
      c.datasets["tau_s"] = Dataset::vector(std::move(tau), "s", "averaging time");
      c.datasets["adev_dps"] = Dataset::vector(std::move(dev), "deg/s", "Allan deviation");
      c.datasets["adev_low_dps"] = Dataset::vector(std::move(lo), "deg/s", "lower confidence bound");
      c.datasets["adev_high_dps"] = Dataset::vector(std::move(hi), "deg/s", "upper confidence bound");
    }
  }
  return root;
}

void write_characterization_hdf5(const std::string& path,
                                 const std::vector<SensorCharacterization>& sensors) {
  write_hdf5_atomic(path, characterization_group(sensors));
}

std::string fusion_csv(const FuseResult& result) {
  std::string c =
      "k,recordings,labels,ties,objective,predicted_trace_dps2,predicted_sigma_x_dps,"
      "predicted_sigma_y_dps,predicted_sigma_z_dps,measured_sigma_x_dps,measured_sigma_y_dps,"
      "measured_sigma_z_dps,measured_low_x_dps,measured_low_y_dps,measured_low_z_dps,"
      "measured_high_x_dps,measured_high_y_dps,measured_high_z_dps,predicted_mean_sigma_dps,"
      "measured_mean_sigma_dps,predicted_improvement_percent,measured_improvement_percent,"
      "measured_mean_low_dps,measured_mean_high_dps";
  if (!result.filter_rate_dps.empty())
    c += ",filter_predicted_mean_sigma_dps,filter_measured_mean_sigma_dps,filter_predicted_sigma_x_dps,"
         "filter_measured_sigma_x_dps,filter_arw_x_deg_rt_h,filter_f_3db_x_hz";
  c += "\n";
  for (const FusedSize& f : result.by_size) {
    std::string recs, labels;
    for (std::size_t i = 0; i < f.recordings.size(); ++i) {
      recs += fmt::format("{}{}", i ? " " : "", f.recordings[i] + 1);
      labels += (i ? "; " : "") + f.labels[i];
    }
    c += fmt::format("{},{},\"{}\",{},{:.9g},{:.9g}", f.k, recs, labels, f.ties, f.objective_value,
                     f.predicted_trace);
    for (const Eigen::Vector3d* v : {&f.predicted_sigma_dps, &f.measured_sigma_dps,
                                     &f.measured_low_dps, &f.measured_high_dps})
      c += fmt::format(",{:.9g},{:.9g},{:.9g}", (*v)(0), (*v)(1), (*v)(2));
    c += fmt::format(",{:.9g},{:.9g},{:.6g},{:.6g},{:.9g},{:.9g}", f.predicted_mean_sigma_dps,
                     f.measured_mean_sigma_dps, f.predicted_improvement_percent,
                     f.measured_improvement_percent, f.measured_mean_low_dps, f.measured_mean_high_dps);
    if (f.filter)
      c += fmt::format(",{:.9g},{:.9g},{:.9g},{:.9g},{:.6g},{:.6g}", f.filter->predicted_mean_sigma_dps,
                       f.filter->measured_mean_sigma_dps, f.filter->predicted_sigma_dps(0),
                       f.filter->measured_sigma_dps(0), f.filter->arw_deg_rt_h(0), f.filter->f_3db_hz(0));
    c += "\n";
  }
  return c;
}

std::string fusion_svg(const FuseResult& result, const std::string& title) {
  const double W = 640, H = 420, left = 80, right = 20, top = 40, bottom = 60;
  std::string svg = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0}\" height=\"{1}\" "
      "viewBox=\"0 0 {0} {1}\" font-family=\"sans-serif\" font-size=\"12\">\n"
      "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n",
      W, H);
  std::string esc;
  for (char c : title) esc += c == '<' ? std::string("&lt;") : c == '&' ? std::string("&amp;") : std::string(1, c);
  svg += fmt::format("<text x=\"{}\" y=\"22\" text-anchor=\"middle\" font-size=\"14\">{}</text>\n",
                     W / 2, esc);
  if (result.by_size.empty()) return svg + "</svg>\n";
  // Mean over the body axes of the measured interval bounds.
  auto lo = [](const FusedSize& f) { return f.measured_mean_low_dps; };
  auto hi = [](const FusedSize& f) { return f.measured_mean_high_dps; };
  double ymin = 1e300, ymax = 0.0;
  for (const FusedSize& f : result.by_size) {
    ymin = std::min({ymin, f.predicted_mean_sigma_dps, lo(f)});
    ymax = std::max({ymax, f.predicted_mean_sigma_dps, hi(f)});
  }
  const double l0 = std::floor(std::log10(ymin) * 10.0) / 10.0 - 0.05;
  const double l1 = std::ceil(std::log10(ymax) * 10.0) / 10.0 + 0.05;
  const int k0 = result.by_size.front().k, k1 = result.by_size.back().k;
  auto X = [&](double k) {
    return k1 == k0 ? left + (W - left - right) / 2
                    : left + (k - k0) / (k1 - k0) * (W - left - right);
  };
  auto Y = [&](double v) { return top + (l1 - std::log10(v)) / (l1 - l0) * (H - top - bottom); };
  svg += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"black\"/>\n",
                     left, top, W - left - right, H - top - bottom);
  for (int k = k0; k <= k1; ++k)
    svg += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\">{}</text>\n", X(k),
                       H - bottom + 18, k);
  for (double e = std::ceil(l0 * 10) / 10; e <= l1; e += 0.1) {
    const double v = std::pow(10.0, e);
    svg += fmt::format("<line x1=\"{0}\" x2=\"{1}\" y1=\"{2:.1f}\" y2=\"{2:.1f}\" stroke=\"#ddd\"/>"
                       "<text x=\"{3}\" y=\"{4:.1f}\" text-anchor=\"end\">{5:.3g}</text>\n",
                       left, W - right, Y(v), left - 6, Y(v) + 4, v);
  }
  svg += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">sensors fused, k</text>\n",
                     (W + left - right) / 2, H - 20);
  svg += fmt::format("<text x=\"18\" y=\"{0}\" text-anchor=\"middle\" transform=\"rotate(-90 18 {0})\">"
                     "mean 1-sigma of the fused rate [deg/s]</text>\n",
                     (H + top - bottom) / 2);
  std::string path;
  for (const FusedSize& f : result.by_size)
    path += fmt::format("{}{:.1f},{:.1f} ", path.empty() ? "M" : "L", X(f.k), Y(f.predicted_mean_sigma_dps));
  svg += "<path d=\"" + path + "\" fill=\"none\" stroke=\"#1f77b4\" stroke-width=\"2\"/>\n";
  for (const FusedSize& f : result.by_size) {
    svg += fmt::format("<line x1=\"{0:.1f}\" x2=\"{0:.1f}\" y1=\"{1:.1f}\" y2=\"{2:.1f}\" stroke=\"#d62728\"/>"
                       "<circle cx=\"{0:.1f}\" cy=\"{3:.1f}\" r=\"4\" fill=\"#d62728\"/>\n",
                       X(f.k), Y(lo(f)), Y(hi(f)), Y(f.measured_mean_sigma_dps));
  }
  svg += fmt::format("<text x=\"{0}\" y=\"{1}\" fill=\"#1f77b4\">predicted (2.8)</text>"
                     "<text x=\"{0}\" y=\"{2}\" fill=\"#d62728\">measured, with interval</text>\n",
                     W - right - 170, top + 18, top + 34);
  return svg + "</svg>\n";
}

namespace {

// The Kalman path's columns of /by_size (fuse --method kalman).
void put_filter_columns(Group& bys, Group& root, const FuseResult& result) {
  root.attributes["filter"] = result.filter_description;
  root.attributes["filter_observability"] = result.filter_observability;
  const char* ax[3] = {"x", "y", "z"};
  std::vector<double> pm, mm;
  std::vector<double> ps[3], ss[3], ms[3], lo[3], hi[3], arw[3], f3[3], bne[3], kcm[3];
  for (const FusedSize& f : result.by_size) {
    const FusedSize::Filter k = f.filter.value_or(FusedSize::Filter{});
    pm.push_back(k.predicted_mean_sigma_dps);
    mm.push_back(k.measured_mean_sigma_dps);
    for (int a = 0; a < 3; ++a) {
      ps[a].push_back(k.predicted_sigma_dps(a));
      ss[a].push_back(k.steady_sigma_dps(a));
      ms[a].push_back(k.measured_sigma_dps(a));
      lo[a].push_back(k.measured_low_dps(a));
      hi[a].push_back(k.measured_high_dps(a));
      arw[a].push_back(k.arw_deg_rt_h(a));
      f3[a].push_back(k.f_3db_hz(a));
      bne[a].push_back(k.noise_bandwidth_hz(a));
      kcm[a].push_back(k.common_mode_k_dps_rt_s(a));
    }
  }
  bys.datasets["filter_predicted_mean_sigma_dps"] = Dataset::vector(pm, "deg/s");
  bys.datasets["filter_measured_mean_sigma_dps"] = Dataset::vector(mm, "deg/s");
  for (int a = 0; a < 3; ++a) {
    const std::string x = ax[a];
    bys.datasets["filter_predicted_sigma_" + x + "_dps"] = Dataset::vector(ps[a], "deg/s");
    bys.datasets["filter_steady_sigma_" + x + "_dps"] = Dataset::vector(ss[a], "deg/s");
    bys.datasets["filter_measured_sigma_" + x + "_dps"] = Dataset::vector(ms[a], "deg/s");
    bys.datasets["filter_measured_low_" + x + "_dps"] = Dataset::vector(lo[a], "deg/s");
    bys.datasets["filter_measured_high_" + x + "_dps"] = Dataset::vector(hi[a], "deg/s");
    bys.datasets["filter_arw_" + x + "_deg_rt_h"] = Dataset::vector(arw[a], "deg/sqrt(h)");
    bys.datasets["filter_f_3db_" + x + "_hz"] = Dataset::vector(f3[a], "Hz");
    bys.datasets["filter_noise_bandwidth_" + x + "_hz"] = Dataset::vector(bne[a], "Hz");
    bys.datasets["filter_common_mode_k_" + x + "_dps_rt_s"] = Dataset::vector(kcm[a], "deg/s/sqrt(s)");
  }
}

}  // namespace

Group fusion_group(const FuseResult& result) {
  auto matrix3 = [](const std::vector<std::vector<double>>& m) {
    const std::size_t n = m.empty() ? 0 : m[0].size();
    std::vector<double> buf(3 * n, 0.0);
    for (std::size_t a = 0; a < 3 && a < m.size(); ++a)
      for (std::size_t j = 0; j < n; ++j) buf[a * n + j] = m[a][j];
    return Dataset::matrix(std::move(buf), 3, n, "deg/s");
  };
  Group root;
  root.attributes["bias_method"] = result.bias_method;
  root.attributes["bias_note"] = result.bias_note;
  root.numbers["window_points"] = result.window;
  root.numbers["calibration_epochs"] = static_cast<double>(result.calibration_epochs);
  root.numbers["variance_factor"] = result.variance_factor;
  root.numbers["samples"] = static_cast<double>(result.samples);
  root.numbers["record_samples"] = static_cast<double>(result.record_samples);
  root.numbers["first_epoch"] = static_cast<double>(result.first_epoch);
  root.numbers["first_time_s"] = result.first_time_s;
  root.attributes["reference"] = result.reference;
  std::string notes;
  for (const std::string& n : result.notes) notes += (notes.empty() ? "" : "\n") + n;
  root.attributes["notes"] = notes;
  root.attributes["description"] = result.description;
  if (!result.time_s.empty()) root.datasets["time_s"] = Dataset::vector(result.time_s, "s");
  if (!result.reference_dps.empty()) root.datasets["reference_rate_dps"] = matrix3(result.reference_dps);

  const std::size_t K = result.by_size.size();
  Group& bys = root.group("by_size");
  std::vector<double> k(K), dim(K), pm(K), mm(K), ml(K), mh(K), pi(K), mi(K), tr(K);
  std::vector<double> ps[3], ms[3], lo[3], hi[3], mean[3];
  for (std::size_t i = 0; i < K; ++i) {
    const FusedSize& f = result.by_size[i];
    k[i] = f.k;
    dim[i] = f.dimension;
    pm[i] = f.predicted_mean_sigma_dps;
    mm[i] = f.measured_mean_sigma_dps;
    ml[i] = f.measured_mean_low_dps;
    mh[i] = f.measured_mean_high_dps;
    pi[i] = f.predicted_improvement_percent;
    mi[i] = f.measured_improvement_percent;
    tr[i] = f.predicted_trace;
    for (int a = 0; a < 3; ++a) {
      ps[a].push_back(f.predicted_sigma_dps(a));
      ms[a].push_back(f.measured_sigma_dps(a));
      lo[a].push_back(f.measured_low_dps(a));
      hi[a].push_back(f.measured_high_dps(a));
      mean[a].push_back(f.fused_mean_dps(a));
    }
  }
  bys.datasets["k"] = Dataset::vector(k, "1");
  bys.datasets["dimension"] = Dataset::vector(dim, "1");
  bys.datasets["predicted_trace_dps2"] = Dataset::vector(tr, "(deg/s)^2");
  bys.datasets["predicted_mean_sigma_dps"] = Dataset::vector(pm, "deg/s");
  bys.datasets["measured_mean_sigma_dps"] = Dataset::vector(mm, "deg/s");
  bys.datasets["measured_mean_low_dps"] = Dataset::vector(ml, "deg/s");
  bys.datasets["measured_mean_high_dps"] = Dataset::vector(mh, "deg/s");
  bys.datasets["predicted_improvement_percent"] = Dataset::vector(pi, "%");
  bys.datasets["measured_improvement_percent"] = Dataset::vector(mi, "%");
  const char* ax[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    bys.datasets[std::string("predicted_sigma_") + ax[a] + "_dps"] = Dataset::vector(ps[a], "deg/s");
    bys.datasets[std::string("measured_sigma_") + ax[a] + "_dps"] = Dataset::vector(ms[a], "deg/s");
    bys.datasets[std::string("measured_low_") + ax[a] + "_dps"] = Dataset::vector(lo[a], "deg/s");
    bys.datasets[std::string("measured_high_") + ax[a] + "_dps"] = Dataset::vector(hi[a], "deg/s");
    bys.datasets[std::string("fused_mean_") + ax[a] + "_dps"] = Dataset::vector(mean[a], "deg/s");
  }
  if (!result.filter_rate_dps.empty()) put_filter_columns(bys, root, result);
  for (std::size_t i = 0; i < K; ++i) {
    const auto& fr = result.fused_rate_dps[i];
    Group& g = root.group(fmt::format("k{}", result.by_size[i].k));
    g.datasets["fused_rate_dps"] = matrix3(fr);
    if (!result.reference_dps.empty()) {
      std::vector<std::vector<double>> err = fr;
      for (std::size_t a = 0; a < err.size() && a < result.reference_dps.size(); ++a)
        for (std::size_t j = 0; j < err[a].size(); ++j) err[a][j] -= result.reference_dps[a][j];
      g.datasets["fused_error_dps"] = matrix3(err);
    }
    std::vector<double> recs;
    for (int r : result.by_size[i].recordings) recs.push_back(r + 1);
    g.datasets["recordings_1based"] = Dataset::vector(std::move(recs), "1");
    if (i < result.filter_rate_dps.size()) {
      g.datasets["filter_rate_dps"] = matrix3(result.filter_rate_dps[i]);
      if (!result.reference_dps.empty()) {
        std::vector<std::vector<double>> err = result.filter_rate_dps[i];
        for (std::size_t a = 0; a < err.size() && a < result.reference_dps.size(); ++a)
          for (std::size_t j = 0; j < err[a].size(); ++j) err[a][j] -= result.reference_dps[a][j];
        g.datasets["filter_error_dps"] = matrix3(err);
      }
    }
  }
  if (result.parity) root.groups["parity"] = parity_group(*result.parity);
  return root;
}

namespace {

std::string sensor_name(const std::vector<std::string>& names, int i) {
  if (i < 0) return "none";
  const std::string n = static_cast<std::size_t>(i) < names.size() ? names[static_cast<std::size_t>(i)] : "";
  return fmt::format("sensor {}{}", i + 1, n.empty() ? "" : " (" + n + ")");
}

nlohmann::json finite_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json parity_json(const recorded::ParityCheck& pc, const std::vector<std::string>& names) {
  nlohmann::json runs = nlohmann::json::array();
  for (const recorded::ParityAlarmRun& r : pc.runs)
    runs.push_back({{"first_sample", r.first_sample}, {"last_sample", r.last_sample},
                    {"first_time_s", finite_or_null(r.first_time_s)}, {"last_time_s", finite_or_null(r.last_time_s)},
                    {"alarms", r.alarms}, {"peak_statistic", r.peak_statistic},
                    {"blamed_sensor", r.blamed_sensor + 1}, {"blamed_name", sensor_name(names, r.blamed_sensor)},
                    {"blamed_alarms", r.blamed_alarms}});
  std::vector<std::uint64_t> blamed = pc.blamed_by_sensor;
  return {{"test", pc.test}, {"sensors", pc.sensors}, {"rows", pc.rows}, {"parity_dof", pc.parity_dof},
          {"window_samples", pc.window_samples}, {"threshold", pc.threshold},
          {"false_alarm_design", pc.false_alarm_design}, {"decisions", pc.decisions}, {"alarms", pc.alarms},
          {"alarm_rate", {{"rate", finite_or_null(pc.alarm_rate.rate)}, {"low", finite_or_null(pc.alarm_rate.low)},
                          {"high", finite_or_null(pc.alarm_rate.high)}, {"independent_decisions", pc.alarm_rate.trials},
                          {"method", pc.alarm_rate.method}}},
          {"blamed_by_sensor", blamed}, {"runs_total", pc.runs_total}, {"runs", runs},
          {"max_abs_cos", finite_or_null(pc.max_abs_cos)}, {"notes", pc.notes}};
}

}  // namespace

std::string parity_json_text(const recorded::ParityCheck& parity, const std::vector<std::string>& names) {
  return parity_json(parity, names).dump();
}

std::string parity_table(const recorded::ParityCheck& pc, const std::vector<std::string>& names) {
  std::string t = fmt::format(
      "parity test on all {} sensors ({} rows, {} parity dof): {} test{}, threshold {:.6g}, design "
      "false-alarm rate {:.3g} per decision; largest |cos| between two rows' signatures {:.4g}\n",
      pc.sensors, pc.rows, pc.parity_dof, pc.test,
      pc.test == "window" ? fmt::format(" over W = {} samples", pc.window_samples) : std::string(),
      pc.threshold, pc.false_alarm_design, pc.max_abs_cos);
  t += fmt::format("  decisions {}, alarms {}", pc.decisions, pc.alarms);
  if (pc.alarm_rate.trials > 0)
    t += fmt::format(": rate {:.4g}, 95 % interval [{:.4g}, {:.4g}] ({})", pc.alarm_rate.rate,
                     pc.alarm_rate.low, pc.alarm_rate.high, pc.alarm_rate.method);
  else
    t += fmt::format(" (no interval: {})", pc.alarm_rate.method);
  t += "\n";
  if (pc.alarms > 0) {
    t += "  alarms blamed on:";
    for (std::size_t i = 0; i < pc.blamed_by_sensor.size(); ++i)
      if (pc.blamed_by_sensor[i] > 0)
        t += fmt::format(" {}: {};", sensor_name(names, static_cast<int>(i)), pc.blamed_by_sensor[i]);
    t.back() = '\n';
    t += fmt::format("  alarm runs: {}{}\n", pc.runs_total,
                     pc.runs.size() < pc.runs_total ? fmt::format(" (the first {} listed)", pc.runs.size())
                                                    : std::string());
    for (const recorded::ParityAlarmRun& r : pc.runs) {
      const std::string when = std::isfinite(r.first_time_s)
                                   ? fmt::format(" (t {:.6g} to {:.6g} s)", r.first_time_s, r.last_time_s)
                                   : std::string();
      t += fmt::format("    samples {}-{}{}: {} alarm(s), peak statistic {:.4g}, blamed {} ({} of them)\n",
                       r.first_sample, r.last_sample, when, r.alarms, r.peak_statistic,
                       sensor_name(names, r.blamed_sensor), r.blamed_alarms);
    }
  }
  for (const std::string& n : pc.notes) t += "  note: " + n + "\n";
  return t;
}

Group parity_group(const recorded::ParityCheck& pc) {
  Group g;
  g.attributes["test"] = pc.test;
  g.attributes["alarm_rate_method"] = pc.alarm_rate.method;
  std::string notes;
  for (const std::string& n : pc.notes) notes += (notes.empty() ? "" : "\n") + n;
  g.attributes["notes"] = notes;
  g.numbers["sensors"] = pc.sensors;
  g.numbers["rows"] = pc.rows;
  g.numbers["parity_dof"] = pc.parity_dof;
  g.numbers["window_samples"] = pc.window_samples;
  g.numbers["threshold"] = pc.threshold;
  g.numbers["false_alarm_design"] = pc.false_alarm_design;
  g.numbers["decisions"] = static_cast<double>(pc.decisions);
  g.numbers["alarms"] = static_cast<double>(pc.alarms);
  g.numbers["alarm_rate"] = pc.alarm_rate.rate;
  g.numbers["alarm_rate_low"] = pc.alarm_rate.low;
  g.numbers["alarm_rate_high"] = pc.alarm_rate.high;
  g.numbers["max_abs_cos"] = pc.max_abs_cos;
  g.numbers["runs_total"] = static_cast<double>(pc.runs_total);
  std::vector<double> blamed(pc.blamed_by_sensor.begin(), pc.blamed_by_sensor.end());
  g.datasets["blamed_by_sensor"] = Dataset::vector(blamed, "1", "alarms per recording (sensor order)");
  std::vector<double> first, last, count, peak, who;
  for (const recorded::ParityAlarmRun& r : pc.runs) {
    first.push_back(static_cast<double>(r.first_sample));
    last.push_back(static_cast<double>(r.last_sample));
    count.push_back(static_cast<double>(r.alarms));
    peak.push_back(r.peak_statistic);
    who.push_back(r.blamed_sensor + 1);
  }
  g.datasets["run_first_sample"] = Dataset::vector(first, "1", "0-based fused sample");
  g.datasets["run_last_sample"] = Dataset::vector(last, "1", "0-based fused sample");
  g.datasets["run_alarms"] = Dataset::vector(count, "1");
  g.datasets["run_peak_statistic"] = Dataset::vector(peak, "1");
  g.datasets["run_blamed_sensor"] = Dataset::vector(who, "1", "1-based recording");
  return g;
}

void write_fusion_hdf5(const std::string& path, const FuseResult& result) {
  write_hdf5_atomic(path, fusion_group(result));
}

void OutputBatch::add(Item item) {
  // The file that will be replaced: a symlink's target; a device or FIFO is refused now,
  // before anything is computed or staged.
  item.path = resolve_output_path(item.path);
  for (const Item& i : items_)
    if (std::filesystem::absolute(i.path).lexically_normal() ==
        std::filesystem::absolute(item.path).lexically_normal())
      throw InvalidInput("'" + item.path + "' is given for two outputs; give each its own file");
  items_.push_back(std::move(item));
}

void OutputBatch::add_text(const std::string& path, std::string text) {
  add(Item{path, std::move(text), std::nullopt});
}

void OutputBatch::add_hdf5(const std::string& path, Group tree) {
  add(Item{path, {}, std::move(tree)});
}

void OutputBatch::commit() {
  const std::string suffix = ".staged." + std::to_string(::getpid());
  std::vector<std::string> staged;
  try {
    for (const Item& i : items_) {
      const std::string s = i.path + suffix;
      if (i.tree) {
        write_hdf5_atomic(s, *i.tree);
      } else {
        write_text_atomic(s, i.text);
      }
      staged.push_back(s);
    }
  } catch (...) {
    for (const std::string& s : staged) std::remove(s.c_str());
    throw;
  }
  for (std::size_t k = 0; k < items_.size(); ++k) {
    std::error_code ec;
    std::filesystem::rename(staged[k], items_[k].path, ec);
    if (ec) {
      for (std::size_t j = k; j < staged.size(); ++j) std::remove(staged[j].c_str());
      throw std::runtime_error("writing '" + items_[k].path + "': " + ec.message() +
                               (k > 0 ? " (the outputs before it were written)" : ""));
    }
  }
  items_.clear();
}

void OutputBatch::check_writable(const std::string& path, const std::string& flag) {
  if (path.empty()) return;
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_directory(path, ec))
    throw InvalidInput(flag + ": '" + path + "' is a directory; give a file name");
  const fs::path parent = fs::path(path).has_parent_path() ? fs::path(path).parent_path() : fs::path(".");
  if (!fs::is_directory(parent, ec))
    throw InvalidInput(flag + ": the folder '" + parent.string() + "' of '" + path + "' does not exist");
  if (::access(parent.c_str(), W_OK) != 0)
    throw InvalidInput(flag + ": cannot write into the folder '" + parent.string() + "'");
}

}  // namespace gyroarray::io
