#include <gyroarray/io/simulation.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>

#include <gyroarray/core/units.hpp>
#include <gyroarray/geometry/platform.hpp>
#include <gyroarray/io/recorded_files.hpp>
#include <gyroarray/io/study_array.hpp>
#include <gyroarray/io/text_columns.hpp>
#include <gyroarray/sim/detection.hpp>
#include <gyroarray/sim/error_model.hpp>
#include <gyroarray/sim/faults.hpp>

namespace gyroarray::io {
namespace {

using VK = ValueKind;

const std::vector<std::string> kBiasMethods = {"none", "known", "calibration", "moving-average",
                                               "moving-average-centred"};
const std::vector<std::string> kMotionKinds = {"static", "constant", "sine", "file"};
const std::vector<std::string> kFusionMethods = {"wls", "kalman", "both"};
const std::vector<std::string> kRateModels = {"random-walk", "second-order", "unconstrained"};
const std::vector<std::string> kDetectionTests = {"per-sample", "window", "cusum"};
const std::vector<std::string> kFaultKeys = {"sensor",          "axis",         "kind",      "start_s",
                                             "step_dps",        "ramp_dps_per_s", "noise_sigma_dps",
                                             "scale_change",    "spike_dps",    "duration_s", "probability"};
const std::vector<std::string> kFaultSizeKeys = {"step_dps", "ramp_dps_per_s", "noise_sigma_dps", "scale_change",
                                                 "spike_dps"};
const std::vector<std::string> kFdiKeys = {"test", "false_alarm_probability", "missed_detection_probability",
                                           "window_samples", "cusum_shift_sigma", "cusum_arl0_samples",
                                           "roc_false_alarm"};

std::vector<SchemaKey> make_schema() {
  const std::vector<std::string> platforms = geometry::platform_names();
  return {
      {"array.file", VK::kPath, "", "", "--sensors",
       "sensor-array YAML file (docs/array_yaml.md) instead of platform faces", {}},
      {"array.platform", VK::kChoice, "", "icosahedron", "--platform", "platform whose faces carry the sensors",
       platforms},
      {"array.faces", VK::kIndexList, "", "all", "--faces",
       "faces with a sensor: 1-based list like 1,3,5-8, 'all', or 'table2' (the test bed; flag --testbed)", {}},
      {"array.count", VK::kInteger, "sensors", "", "", "use only the first `count` of those faces", {}},
      {"array.positions", VK::kIndexList, "", "1", "--positions",
       "mounting position (1-based), one for all faces or one per face", {}},
      {"array.sensor", VK::kChoice, "", "triad", "--sensor",
       "triad (3-axis gyro panel) or single-axis (one axis along the face normal)", {"triad", "single-axis"}},
      {"array.sigma_dps", VK::kNumber, "deg/s", "0.04", "",
       "white noise of each axis of those sensors, one number or [x, y, z]", {}},
      {"array.reference_face", VK::kInteger, "", "1", "--reference-face",
       "face whose panel frame is the body frame (thesis: face 1)", {}},
      {"array.reference_position", VK::kInteger, "", "1", "--reference-position",
       "mounting position of that reference panel", {}},
      {"array.measured_noise", VK::kPath, "", "", "",
       "sensor i's measured noise from `gyroarray characterize --yaml`: per-axis sigma_dps, and the rate random "
       "walk K (as bias walk) and bias instability B (as a Gauss-Markov bias, sigma 1.076 B, tau = tau of the "
       "ADEV floor / 1.893) where the IEEE-952 fit identified them; then noise.bias_walk_dps_rt_s, gm_sigma_dps "
       "and gm_tau_s are refused", {}},
      {"rate_hz", VK::kNumber, "Hz", "100", "--rate-hz", "sample rate", {}},
      {"duration_s", VK::kNumber, "s", "60", "--duration-s", "length of each trial (after any calibration)", {}},
      {"trials", VK::kInteger, "", "100", "--trials", "Monte-Carlo trials (1 .. 4294967295)", {}},
      {"seed", VK::kInteger, "", "1", "--seed",
       "master seed (stand-alone simulations; a study's runs take the study's seed)", {}},
      {"noise.sigma_dps", VK::kNumber, "deg/s", "", "--sigma",
       "white noise of every axis per sample; replaces the array's, keeping its correlations", {}},
      {"noise.arw_deg_rt_h", VK::kNumber, "deg/sqrt(h)", "", "--arw",
       "the same as angle random walk: sigma = ARW / 60 * sqrt(rate_hz)", {}},
      {"noise.kalibr_file", VK::kPath, "", "", "--kalibr-noise",
       "Kalibr / ROS imu.yaml of one characterised gyro (its gyroscope_noise_density and "
       "gyroscope_random_walk, per axis when it has gyroarray's per-axis keys): every sensor of the "
       "array gets that noise, white sigma = density * sqrt(rate_hz) and bias walk = random walk "
       "(docs/recorded.md); instead of noise.sigma_dps / arw_deg_rt_h / bias_walk_dps_rt_s", {}},
      {"noise.bias_dps", VK::kNumber, "deg/s", "0", "--bias", "fixed turn-on bias of every axis", {}},
      {"noise.bias_sigma_dps", VK::kNumber, "deg/s", "0", "--bias-sigma",
       "spread of the turn-on bias, drawn once per trial and axis", {}},
      {"noise.bias_walk_dps_rt_s", VK::kNumber, "deg/s/sqrt(s)", "0", "--bias-walk",
       "rate random walk K of the bias (step K sqrt(dt) per sample)", {}},
      {"noise.gm_sigma_dps", VK::kNumber, "deg/s", "0", "--gm-sigma",
       "first-order Gauss-Markov bias: stationary 1-sigma", {}},
      {"noise.gm_tau_s", VK::kNumber, "s", "100", "--gm-tau", "its correlation time", {}},
      {"noise.scale_factor_sigma", VK::kNumber, "", "0", "--scale-sigma",
       "relative scale-factor error spread, drawn per trial and axis", {}},
      {"noise.misalignment_sigma_deg", VK::kNumber, "deg", "0", "--misalign-deg",
       "axis misalignment spread per rotation component, drawn per trial", {}},
      {"noise.common_mode_rho", VK::kNumber, "", "0", "--common-mode",
       "correlation of the white noise between every pair of axes, 0 <= rho < 1", {}},
      {"quantization", VK::kChoice, "", "round", "--quantization",
       "rounding q round(x/q) or truncation q floor(x/q)", {"round", "truncate"}},
      {"quant_step_dps", VK::kNumber, "deg/s", "0.0697", "--quant-step",
       "quantization step q (one LSB); 0 = no quantization", {}},
      {"full_scale_dps", VK::kNumber, "deg/s", "2000", "--full-scale", "saturation at +- this rate", {}},
      {"bias_method", VK::kChoice, "", "none", "--bias-method",
       "bias handling before fusion (docs/sim.md)", kBiasMethods},
      {"window", VK::kInteger, "samples", "101", "--window",
       "moving-average points M (odd for the centred average)", {}},
      {"calibration_s", VK::kNumber, "s", "10", "--calibration-s",
       "static calibration window before the run", {}},
      {"motion.kind", VK::kChoice, "", "static", "--motion", "true body rate", kMotionKinds},
      {"motion.rate_dps", VK::kVector3, "deg/s", "[0, 0, 0]", "--body-rate", "constant body rate x, y, z", {}},
      {"motion.amplitude_deg", VK::kVector3, "deg", "[30, 0, 0]", "--amplitude-deg",
       "sine: angle amplitude per body axis (rate 2 pi f A cos(2 pi f t + phase))", {}},
      {"motion.frequency_hz", VK::kNumber, "Hz", "0.1", "--frequency-hz", "sine frequency (below rate_hz / 2)", {}},
      {"motion.phase_deg", VK::kNumber, "deg", "0", "--phase-deg", "sine phase", {}},
      {"motion.file", VK::kPath, "", "", "--motion-file",
       "file: CSV of body rates x, y, z [deg/s], one row per sample", {}},
      {"motion.columns", VK::kText, "", "[1, 2, 3]", "", "file: the 1-based columns of x, y, z", {}},
      {"histogram_bins", VK::kInteger, "", "0", "--histogram", "histogram bins per channel (0 = none)", {}},
      {"allan", VK::kBool, "", "false", "--allan",
       "Allan deviation and IEEE-952 fit of the first trial's fused error", {}},
      {"faults", VK::kList, "", "", "--fault",
       "injected sensor faults, a list of maps with the faults[] keys (docs/fdi.md): kind, sensor (1-based), "
       "axis (1-based or all), start_s, duration_s and the kind's size step_dps, ramp_dps_per_s, "
       "noise_sigma_dps, scale_change or spike_dps (spikes: also probability); stuck and dropout take none. "
       "The flag is repeatable, one fault each: --fault kind=step,sensor=5,start_s=10,step_dps=0.2", {}},
      {"faults[].sensor", VK::kInteger, "", "", "", "faulty sensor (1-based, in array order)", {}},
      {"faults[].axis", VK::kText, "", "all", "", "its faulty axis (1-based), or all", {}},
      {"faults[].kind", VK::kChoice, "", "", "",
       "what fails: bias step, ramp, output stuck, added noise, dropout (reads 0 deg/s), scale-factor jump, "
       "intermittent spikes (docs/fdi.md: where each acts)", sim::fault_kind_names()},
      {"faults[].start_s", VK::kNumber, "s", "0", "", "start, from the start of the run (after any calibration)", {}},
      {"faults[].step_dps", VK::kNumber, "deg/s", "", "", "step: the bias jump", {}},
      {"faults[].ramp_dps_per_s", VK::kNumber, "deg/s per s", "", "", "ramp: the drift rate of the bias, from start_s", {}},
      {"faults[].noise_sigma_dps", VK::kNumber, "deg/s", "", "", "noise: 1-sigma of the added white noise", {}},
      {"faults[].scale_change", VK::kNumber, "", "", "", "scale: relative scale-factor change (0.05 = +5 %)", {}},
      {"faults[].spike_dps", VK::kNumber, "deg/s", "", "", "spikes: height of each spike (random sign)", {}},
      {"faults[].duration_s", VK::kNumber, "s", "", "", "how long the fault lasts (default: to the end of the run)", {}},
      {"faults[].probability", VK::kNumber, "", "0.01", "", "spikes: probability of a spike per sample", {}},
      {"fdi.test", VK::kChoice, "", "per-sample", "--fdi-test",
       "fault detection on the processed samples: chi-square test per sample, on the sum of a window, or CUSUM "
       "(an fdi section switches detection on)", kDetectionTests},
      {"fdi.false_alarm_probability", VK::kNumber, "", "0.001", "--false-alarm",
       "false-alarm probability per decision (per-sample and window tests; threshold from chi-square)", {}},
      {"fdi.missed_detection_probability", VK::kNumber, "", "0.01", "--missed-detection",
       "missed-detection probability of the minimum detectable fault reported", {}},
      {"fdi.window_samples", VK::kInteger, "samples", "10", "--fdi-window", "window W of the window test", {}},
      {"fdi.cusum_shift_sigma", VK::kNumber, "", "1", "--cusum-shift",
       "CUSUM design shift of the normalised parity projection [its sigma]; reference k = shift / 2", {}},
      {"fdi.cusum_arl0_samples", VK::kNumber, "samples", "10000", "--cusum-arl0",
       "CUSUM mean run length to a false alarm", {}},
      {"fdi.roc_false_alarm", VK::kText, "", "[0.0001, 0.001, 0.01, 0.1]", "",
       "false-alarm probabilities of the operating-characteristic points (per-sample and window tests)", {}},
      {"trials_per_chunk", VK::kInteger, "", "16", "",
       "trials folded together (the reduction granularity; part of the result)", {}},
      {"fusion.method", VK::kChoice, "", "wls", "--fusion",
       "wls alone, the Kalman filter beside it on the same noise, or both compared (docs/kalman.md)",
       kFusionMethods},
      {"fusion.rate_model", VK::kChoice, "", "random-walk", "--rate-model",
       "the filter's model of the body rate", kRateModels},
      {"fusion.q_rate_dps2_per_s", VK::kNumber, "(deg/s)^2/s", "1", "--q-rate",
       "random-walk: PSD of the rate walk (larger = wider bandwidth); second-order: white noise on "
       "the rate derivative (0 unless given)", {}},
      {"fusion.q_acc_dpss2_per_s", VK::kNumber, "(deg/s^2)^2/s", "100", "--q-acc",
       "second-order: PSD of the angular-acceleration walk", {}},
      {"fusion.bias_model", VK::kChoice, "", "from-noise", "--bias-model",
       "the filter's bias states: from each row's noise terms (walk K, Gauss-Markov) or none",
       {"from-noise", "none"}},
      {"fusion.gain", VK::kChoice, "", "steady-state", "--gain",
       "constant Riccati gain, or the time-varying Joseph-form filter from a prior",
       {"steady-state", "time-varying"}},
      {"fusion.datasheet", VK::kBool, "", "false", "--datasheet",
       "data sheet of the virtual gyro: trial-averaged Allan deviation and ARW, bias instability, "
       "RRW, bandwidth of each path and of one raw gyro", {}},
      {"raw_output.trials", VK::kIndexList, "", "", "--raw-trials",
       "trials (1-based list like 1,3-5) whose raw sensor outputs and true rate are written "
       "(docs/results.md)", {}},
      {"raw_output.format", VK::kChoice, "", "hdf5", "--raw-format",
       "hdf5 (one file, a group per trial) or csv (one file per trial)", {"hdf5", "csv"}},
  };
}

// Old spellings of keys, with where they went.
const std::map<std::string, std::string> kMovedTop = {
    {"errors", "the error terms are now under 'noise' (docs/simulation.md)"},
    {"bias", "use bias_method, window and calibration_s"},
    {"faces", "faces now go under 'array' (array: {faces: ...})"},
    {"platform", "the platform now goes under 'array' (array: {platform: ...})"},
    {"sigma_dps", "use noise.sigma_dps (every axis) or array.sigma_dps (face sensors)"},
    {"arw_deg_rt_h", "use noise.arw_deg_rt_h"},
    {"common_mode_rho", "it is now noise.common_mode_rho"},
    {"threads", "threads are a command-line choice (--threads), not part of the simulation"},
};

const std::map<std::string, std::string> kRenamedChoices = {
    {"moving_average", "moving-average"}, {"moving_average_centred", "moving-average-centred"},
    {"single_axis", "single-axis"},       {"sinusoid", "sine"},
    {"series", "file"},                   {"non_overlapping", "non-overlapping"},
};

std::string choice(const YNode& node, const std::string& key, const std::vector<std::string>& choices,
                   const std::string& fallback) {
  const YNode c = node[key];
  if (!c.present()) return fallback;
  const std::string v = c.as_string();
  auto it = kRenamedChoices.find(v);
  if (it != kRenamedChoices.end() &&
      std::find(choices.begin(), choices.end(), it->second) != choices.end())
    c.fail(fmt::format("'{}' is now spelled '{}'", v, it->second));
  return node.get_choice(key, choices, fallback);
}

sim::AxisErrors parse_noise_terms(const YNode& n) {
  sim::AxisErrors e;
  e.bias_dps = n.get_double("bias_dps", 0.0);
  e.bias_sigma_dps = n.non_negative("bias_sigma_dps", 0.0);
  e.bias_walk_dps_rt_s = n.non_negative("bias_walk_dps_rt_s", 0.0);
  e.gm_sigma_dps = n.non_negative("gm_sigma_dps", 0.0);
  e.gm_tau_s = n.positive("gm_tau_s", e.gm_tau_s);
  if (e.gm_sigma_dps == 0.0) n.mark_inert("gm_tau_s", "noise.gm_sigma_dps is 0");
  e.scale_factor_sigma = n.non_negative("scale_factor_sigma", 0.0);
  e.misalignment_sigma_deg = n.non_negative("misalignment_sigma_deg", 0.0);
  return e;
}

// noise.kalibr_file: one characterised gyro's noise (a Kalibr imu.yaml) on every sensor of
// the array. Axis a of a triad takes the file's axis a; a single-axis sensor the largest
// of the file's axes (Kalibr's own one value per IMU). White sigma per sample =
// N * sqrt(rate_hz), bias walk K per row (sim::SimOptions::axis_errors).
void apply_kalibr_noise(const YNode& noise, sim::SimOptions& o, geometry::SensorArray& array) {
  const YNode f = noise["kalibr_file"];
  for (const char* k : {"sigma_dps", "arw_deg_rt_h", "bias_walk_dps_rt_s"})
    if (noise.has(k))
      noise[k].fail(std::string("give noise.kalibr_file or noise.") + k +
                    ", not both (the file gives the white noise and the bias walk)");
  const KalibrNoise kn = [&] {
    try {
      return read_kalibr_imu_yaml(f.as_path());
    } catch (const InvalidInput& e) {
      f.fail(std::string("Kalibr noise file: ") + e.what());
    }
  }();
  if (kn.axes.empty()) f.fail("the file gives no gyroscope noise");
  AxisNoise largest;
  for (const AxisNoise& a : kn.axes) {
    largest.N_deg_rt_s = std::max(largest.N_deg_rt_s, a.N_deg_rt_s);
    largest.K_dps_rt_s = std::max(largest.K_dps_rt_s, a.K_dps_rt_s);
  }
  if (!(largest.N_deg_rt_s > 0.0)) f.fail("gyroscope_noise_density must be > 0");
  const int rows = array.rows();
  Eigen::VectorXd sigma(rows);
  o.axis_errors.assign(static_cast<std::size_t>(rows), o.errors);
  const auto index = array.row_index();
  for (int r = 0; r < rows; ++r) {
    const auto [sensor, axis] = index[static_cast<std::size_t>(r)];
    const bool triad = array.sensors()[static_cast<std::size_t>(sensor)].axis_count() == 3;
    const AxisNoise& a = triad && static_cast<std::size_t>(axis) < kn.axes.size()
                             ? kn.axes[static_cast<std::size_t>(axis)]
                             : largest;
    if (!(a.N_deg_rt_s > 0.0)) f.fail("gyroscope_noise_density of axis " + a.axis + " must be > 0");
    sigma(r) = a.N_deg_rt_s * std::sqrt(o.rate_hz);
    o.axis_errors[static_cast<std::size_t>(r)].bias_walk_dps_rt_s = a.K_dps_rt_s;
  }
  try {
    array = array.with_white_sigmas(sigma);
  } catch (const InvalidInput& e) {
    f.fail(e.what());
  }
}

// array.measured_noise with the K and B the characterisation's fit identified: per row,
// bias walk K and a Gauss-Markov bias for B (StudyArray; kGaussMarkovSigmaPerB).
void apply_measured_terms(const std::vector<MeasuredAxisTerms>& terms, const YNode& noise,
                          sim::SimOptions& o) {
  for (const char* k : {"bias_walk_dps_rt_s", "gm_sigma_dps", "gm_tau_s"})
    if (noise.has(k))
      noise[k].fail(std::string("array.measured_noise already gives the measured rate random walk and "
                                "bias instability per axis; give noise.") + k + " or the file, not both");
  if (noise.has("kalibr_file"))
    noise["kalibr_file"].fail("give noise.kalibr_file or array.measured_noise, not both");
  o.axis_errors.assign(terms.size(), o.errors);
  for (std::size_t r = 0; r < terms.size(); ++r) {
    const MeasuredAxisTerms& t = terms[r];
    sim::AxisErrors& e = o.axis_errors[r];
    if (std::isfinite(t.rate_random_walk_dps_rt_s)) e.bias_walk_dps_rt_s = t.rate_random_walk_dps_rt_s;
    if (std::isfinite(t.bias_instability_dps)) {
      e.gm_sigma_dps = kGaussMarkovSigmaPerB * t.bias_instability_dps;
      e.gm_tau_s = t.tau_at_adev_min_s / kGaussMarkovPeakTauPerT;
    }
  }
}

sim::Motion parse_motion(const YNode& n, double rate_hz) {
  sim::Motion m;
  if (n.present() && !n.is_map()) n.fail("expected a map (kind, ...)");
  n.expect_keys({"kind", "rate_dps", "amplitude_deg", "frequency_hz", "phase_deg", "file", "columns"});
  const std::string kind = choice(n, "kind", kMotionKinds, "static");
  // Read every key (so a misspelt or swept key is always known), then keep what applies.
  const Eigen::Vector3d rate = n.has("rate_dps") ? n["rate_dps"].as_vector3() : Eigen::Vector3d::Zero();
  const Eigen::Vector3d amplitude =
      n.has("amplitude_deg") ? n["amplitude_deg"].as_vector3() : Eigen::Vector3d(30.0, 0.0, 0.0);
  const double frequency = n.positive("frequency_hz", m.frequency_hz);
  const double phase = n.get_double("phase_deg", 0.0);
  std::vector<long long> cols = {1, 2, 3};
  if (n.has("columns")) cols = n["columns"].as_ints();
  const std::string unused = "motion.kind is " + kind;
  if (kind != "constant") n.mark_inert("rate_dps", unused);
  if (kind != "sine")
    for (const char* k : {"amplitude_deg", "frequency_hz", "phase_deg"}) n.mark_inert(k, unused);
  if (kind != "file") n.mark_inert("columns", unused);
  if (kind != "file" && n.has("file")) n["file"].fail("a motion file is read only with kind: file");
  if (kind == "constant") {
    m.kind = sim::MotionKind::kConstant;
    m.rate_dps = rate;
  } else if (kind == "sine") {
    m.kind = sim::MotionKind::kSinusoid;
    m.amplitude_deg = amplitude;
    if (!(frequency < 0.5 * rate_hz))
      n["frequency_hz"].fail(fmt::format("expected a frequency below half the sample rate ({} Hz), got {}",
                                         0.5 * rate_hz, frequency));
    m.frequency_hz = frequency;
    m.phase_deg = phase;
  } else if (kind == "file") {
    m.kind = sim::MotionKind::kSeries;
    const YNode f = n.required("file");
    if (cols.size() != 3) n["columns"].fail("expected three 1-based column numbers (x, y, z)");
    for (long long c : cols)
      if (c < 1 || c > 100000) n["columns"].fail("expected column numbers in 1..100000");
    const std::string path = f.as_path();
    try {
      const CsvColumns c = read_csv_columns(
          path, {static_cast<int>(cols[0]), static_cast<int>(cols[1]), static_cast<int>(cols[2])});
      for (std::size_t i = 0; i < c.columns[0].size(); ++i)
        m.series_dps.emplace_back(c.columns[0][i], c.columns[1][i], c.columns[2][i]);
    } catch (const YamlError&) {
      throw;
    } catch (const InvalidInput& e) {
      f.fail(e.what());
    }
  }
  return m;
}

// The fusion section: which paths run and the filter's model (sim/filter_fusion.hpp).
void parse_fusion(const YNode& n, Simulation& out) {
  if (n.present() && !n.is_map()) n.fail("expected a map (method, rate_model, ...)");
  n.expect_keys({"method", "rate_model", "q_rate_dps2_per_s", "q_acc_dpss2_per_s", "bias_model", "gain",
                 "datasheet"});
  const std::string method = choice(n, "method", kFusionMethods, "wls");
  const std::string rate = choice(n, "rate_model", kRateModels, "random-walk");
  sim::FilterFusionOptions f;
  const double q_default = rate == "second-order" ? 0.0 : f.q_rate_dps2_per_s;
  f.q_rate_dps2_per_s = rate == "random-walk" ? n.positive("q_rate_dps2_per_s", q_default)
                                              : n.non_negative("q_rate_dps2_per_s", q_default);
  f.q_acc_dpss2_per_s = n.positive("q_acc_dpss2_per_s", f.q_acc_dpss2_per_s);
  const std::string bias = choice(n, "bias_model", {"from-noise", "none"}, "from-noise");
  const std::string gain = choice(n, "gain", {"steady-state", "time-varying"}, "steady-state");
  out.options.datasheet = n.get_bool("datasheet", false);
  // choice() admitted only these names
  f.rate_model = *sim::filter_rate_model_from_string(rate);
  f.bias_model = *sim::filter_bias_model_from_string(bias);
  f.gain = *sim::filter_gain_from_string(gain);
  if (method == "wls") {
    for (const char* k : {"rate_model", "q_rate_dps2_per_s", "q_acc_dpss2_per_s", "bias_model", "gain"})
      n.mark_inert(k, "fusion.method is wls (no filter runs)");
    out.fusion = FusionMethod::kWls;
    return;
  }
  if (rate != "second-order") n.mark_inert("q_acc_dpss2_per_s", "fusion.rate_model is " + rate);
  if (rate == "unconstrained") n.mark_inert("q_rate_dps2_per_s", "fusion.rate_model is unconstrained");
  out.fusion = method == "both" ? FusionMethod::kBoth : FusionMethod::kKalman;
  out.options.filter = f;
}

// raw_output: which trials' raw outputs are written, and in which format.
void parse_raw_output(const YNode& n, sim::SimOptions& o, Simulation& out) {
  if (!n.present()) return;
  if (!n.is_map()) n.fail("expected a map (trials, format)");
  n.expect_keys({"trials", "format"});
  out.raw_format = choice(n, "format", {"hdf5", "csv"}, "hdf5");
  if (!n.has("trials")) {
    n.mark_inert("format", "raw_output.trials is not given (no raw output)");
    return;
  }
  const int count = static_cast<int>(std::min<std::int64_t>(o.trials, 1000000));
  for (int t : yaml_index_list(n["trials"], count, "raw_output.trials")) o.raw_trials.push_back(t);
}

// Re-raises a validation message "key: what" at the node of that key.
[[noreturn]] void fail_at_key(const YNode& node, const std::string& message) {
  const std::size_t colon = message.find(": ");
  if (colon != std::string::npos && colon < 60 && message.find(' ') > colon) {
    std::string key = message.substr(0, colon);
    YNode at = node;
    std::size_t pos = 0;
    bool found = true;
    while (pos <= key.size()) {
      const std::size_t dot = key.find('.', pos);
      const std::string part = key.substr(pos, dot == std::string::npos ? std::string::npos : dot - pos);
      if (!at.has(part)) {
        found = false;
        break;
      }
      at = at[part];
      if (dot == std::string::npos) break;
      pos = dot + 1;
    }
    if (found) at.fail(message.substr(colon + 2));
    node.fail(message);
  }
  node.fail(message);
}

// The `faults:` list, checked against the array (sensor numbers and axes are 1-based).
std::vector<sim::FaultSpec> parse_faults(const YNode& list, const geometry::SensorArray& array,
                                         double run_s) {
  std::vector<sim::FaultSpec> out;
  if (!list.present()) return out;
  if (!list.is_sequence())
    list.fail("expected a list of faults, each a map {sensor, axis, kind, start_s, step_dps, duration_s, ...}");
  std::vector<int> axes;
  for (const auto& sensor : array.sensors()) axes.push_back(sensor.axis_count());
  for (std::size_t i = 0; i < list.size(); ++i) {
    const YNode f = list.at(i);
    if (!f.is_map()) f.fail("expected a map {sensor, axis, kind, start_s, step_dps, duration_s, ...}");
    f.expect_keys(kFaultKeys);
    sim::FaultSpec spec;
    (void)f.required("kind");
    spec.kind = sim::parse_fault_kind(f.get_choice("kind", sim::fault_kind_names(), "step"));
    (void)f.required("sensor");
    spec.sensor = static_cast<int>(f.get_int_in("sensor", 1, 1, array.sensor_count())) - 1;
    const int n_axes = axes[static_cast<std::size_t>(spec.sensor)];
    if (f.has("axis")) {
      const YNode a = f["axis"];
      if (a.is_scalar() && a.as_string() == "all") {
        spec.axis = -1;
      } else {
        if (!a.is_scalar()) a.fail("expected an axis number or all");
        const long long v = a.as_int();
        if (v < 1 || v > n_axes)
          a.fail(fmt::format("sensor {} has {} {}: expected 1..{} or all, got {}", spec.sensor + 1, n_axes,
                             n_axes == 1 ? "axis" : "axes", n_axes, v));
        spec.axis = static_cast<int>(v) - 1;
      }
    }
    spec.start_s = f.non_negative("start_s", 0.0);
    if (!(spec.start_s < run_s))
      f["start_s"].fail(fmt::format("starts at or after the end of the run (duration_s = {} s)", run_s));
    const std::string kind = sim::to_string(spec.kind);
    // Each kind takes its own size key, the unit in its name (sim::fault_magnitude_key).
    const std::string size_key = sim::fault_magnitude_key(spec.kind);
    for (const std::string& k : kFaultSizeKeys) {
      if (k == size_key || !f.has(k)) continue;
      f[k].fail(size_key.empty()
                    ? kind + " takes no size (" +
                          (spec.kind == sim::FaultKind::kStuck ? std::string("the output keeps its value at start_s")
                                                               : std::string("the output reads 0 deg/s")) +
                          ")"
                    : fmt::format("{} applies to another kind of fault; a {} fault takes {}", k, kind, size_key));
    }
    if (!size_key.empty()) {
      if (!f.has(size_key))
        f.fail(fmt::format("a {} fault needs {} ({})", kind, size_key,
                           sim::fault_magnitude_unit(spec.kind) == "1" ? "relative"
                                                                       : sim::fault_magnitude_unit(spec.kind)));
      spec.magnitude = f[size_key].as_double();
    }
    if (f.has("duration_s")) spec.duration_s = f.positive("duration_s", 0.0);
    if (spec.kind == sim::FaultKind::kSpikes) {
      spec.probability = f.get_double("probability", spec.probability);
      if (!(spec.probability > 0.0 && spec.probability <= 1.0))
        f["probability"].fail("expected a probability per sample in (0, 1]");
    } else if (f.has("probability")) {
      f["probability"].fail("probability applies to spikes only");
    }
    try {
      spec.validate(static_cast<int>(i), axes);
    } catch (const InvalidInput& e) {
      const std::string m = e.what();
      const std::size_t dot = m.find("].");
      const std::size_t colon = m.find(": ");
      const std::string key = dot != std::string::npos && colon != std::string::npos ? m.substr(dot + 2, colon - dot - 2) : "";
      if (!key.empty() && f.has(key)) f[key].fail(m.substr(colon + 2));
      f.fail(m);
    }
    out.push_back(spec);
  }
  return out;
}

// The `fdi:` section: the detector, and the settings of the closed-form metrics.
void parse_fdi(const YNode& fd, bool always, Simulation& out) {
  if (fd.present() && !fd.is_map())
    fd.fail("expected a map of detection settings (test, false_alarm_probability, window_samples, ...)");
  fd.expect_keys(kFdiKeys);
  sim::DetectionOptions d;
  fdi::DetectorOptions& o = d.detector;
  const std::string test = fd.get_choice("test", kDetectionTests, "per-sample");
  o.test = sim::parse_detection_test(test);
  auto probability = [&](const std::string& key, double fallback) {
    const double v = fd.get_double(key, fallback);
    if (!(v > 0.0 && v < 1.0)) fd[key].fail(fmt::format("expected a probability in (0, 1), got {}", v));
    return v;
  };
  o.false_alarm_probability = probability("false_alarm_probability", 1e-3);
  d.missed_detection_probability = probability("missed_detection_probability", 1e-2);
  if (!(d.missed_detection_probability < 1.0 - o.false_alarm_probability))
    fd["missed_detection_probability"].fail("expected less than 1 - false_alarm_probability");
  o.window_samples = static_cast<int>(fd.get_int_in("window_samples", 10, 1, 100000));
  o.cusum_shift_sigma = fd.positive("cusum_shift_sigma", 1.0);
  o.cusum_target_arl0_samples = fd.get_double("cusum_arl0_samples", 1e4);
  if (!(o.cusum_target_arl0_samples > 1.0))
    fd["cusum_arl0_samples"].fail("expected a mean run length > 1 sample");
  if (fd.has("roc_false_alarm")) {
    d.roc_false_alarm = fd["roc_false_alarm"].as_doubles();
    if (d.roc_false_alarm.size() > 100) fd["roc_false_alarm"].fail("at most 100 points");
    for (double p : d.roc_false_alarm)
      if (!(p > 0.0 && p < 1.0)) fd["roc_false_alarm"].fail("expected probabilities in (0, 1)");
  }
  const std::string why = "fdi.test is " + test;
  // (The fdi run kind's metrics read the window whatever the test.)
  if (test != "window" && !always) fd.mark_inert("window_samples", why);
  if (test != "cusum")
    for (const char* k : {"cusum_shift_sigma", "cusum_arl0_samples"}) fd.mark_inert(k, why);
  if (test == "cusum") fd.mark_inert("roc_false_alarm", why);
  out.fdi_false_alarm_probability = o.false_alarm_probability;
  out.fdi_missed_detection_probability = d.missed_detection_probability;
  out.fdi_window_samples = o.window_samples;
  if (fd.present() || always) out.options.detection = d;
}

}  // namespace

std::string list_entry_yaml(const std::string& text, const std::string& flag) {
  std::string t = text;
  while (!t.empty() && t.front() == ' ') t.erase(0, 1);
  if (!t.empty() && t.front() == '{') return t;
  std::string out = "{";
  std::size_t pos = 0;
  bool first = true;
  while (pos <= t.size()) {
    const std::size_t comma = t.find(',', pos);
    const std::string pair = t.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
    const std::size_t eq = pair.find('=');
    if (eq == std::string::npos || eq == 0)
      throw InvalidInput(flag + " '" + text + "': expected key=value pairs separated by commas, like "
                         "kind=step,sensor=5,start_s=10,step_dps=0.2");
    out += (first ? "" : ", ") + pair.substr(0, eq) + ": " + pair.substr(eq + 1);
    first = false;
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  return out + "}";
}

const std::vector<SchemaKey>& simulation_schema() {
  static const std::vector<SchemaKey> schema = make_schema();
  return schema;
}

const SchemaKey* find_simulation_key(const std::string& path) {
  // "faults[2].kind" -> "faults[].kind"
  std::string p;
  for (std::size_t i = 0; i < path.size(); ++i) {
    p += path[i];
    if (path[i] == '[') {
      std::size_t j = i + 1;
      while (j < path.size() && std::isdigit(static_cast<unsigned char>(path[j]))) ++j;
      if (j < path.size() && path[j] == ']' && j > i + 1) i = j - 1;
    }
  }
  for (const SchemaKey& k : simulation_schema())
    if (k.path == p) return &k;
  return nullptr;
}

std::string to_string(FusionMethod method) {
  switch (method) {
    case FusionMethod::kWls: return "wls";
    case FusionMethod::kKalman: return "kalman";
    case FusionMethod::kBoth: return "both";
  }
  return "?";
}

std::string renamed_choice(const std::string& old_value) {
  auto it = kRenamedChoices.find(old_value);
  return it == kRenamedChoices.end() ? std::string() : it->second;
}

Simulation parse_simulation(const YNode& node, SimulationSource source, const YNode* study_root,
                            SimulationRole role) {
  if (!node.is_map()) node.fail("expected a map of simulation settings");
  std::vector<std::string> keys = {"array", "rate_hz", "duration_s", "trials", "noise",
                                   "quantization", "quant_step_dps", "full_scale_dps", "bias_method",
                                   "window", "calibration_s", "motion", "histogram_bins", "allan",
                                   "trials_per_chunk", "fusion", "raw_output", "faults", "fdi"};
  if (role == SimulationRole::kFaultDetection) keys.push_back("simulate");
  std::map<std::string, std::string> moved = kMovedTop;
  if (source == SimulationSource::kStudyRun) {
    keys.insert(keys.end(), {"kind", "name", "sweep"});
    moved["seed"] = "the seed is set once for the whole study (the top-level 'seed')";
  } else {
    keys.push_back("seed");
  }
  node.expect_keys(keys, moved);

  Simulation out;
  sim::SimOptions& o = out.options;
  o.rate_hz = node.positive("rate_hz", o.rate_hz);
  o.duration_s = node.positive("duration_s", o.duration_s);
  o.trials = node.get_int_in("trials", o.trials, 1, 0xFFFFFFFFLL);
  if (source == SimulationSource::kStandalone)
    o.seed = static_cast<std::uint64_t>(
        node.get_int_in("seed", 1, 0, std::numeric_limits<long long>::max()));

  const YNode noise = node["noise"];
  if (noise.present() && !noise.is_map()) noise.fail("expected a map of noise terms");
  noise.expect_keys({"sigma_dps", "arw_deg_rt_h", "kalibr_file", "bias_dps", "bias_sigma_dps",
                     "bias_walk_dps_rt_s", "gm_sigma_dps", "gm_tau_s", "scale_factor_sigma",
                     "misalignment_sigma_deg", "common_mode_rho"});
  o.errors = parse_noise_terms(noise);
  o.common_mode_rho = noise.in_range("common_mode_rho", 0.0, 0.0, 0.999999);

  if (node.has("quantization") && node["quantization"].is_scalar() &&
      node["quantization"].as_string() == "none")
    node["quantization"].fail("'none' is now spelled quant_step_dps: 0 (no quantization)");
  o.quantization = choice(node, "quantization", {"round", "truncate"}, "round") == "truncate"
                       ? sim::Quantization::kTruncate
                       : sim::Quantization::kRound;
  const double q = node.non_negative("quant_step_dps", kDefaultQuantStepDps);
  if (q == 0.0) {
    o.quantization = sim::Quantization::kNone;
    node.mark_inert("quantization", "quant_step_dps is 0 (no quantization)");
  } else {
    o.quant_step_dps = q;
  }
  o.full_scale_dps = node.positive("full_scale_dps", o.full_scale_dps);

  const std::string bm = choice(node, "bias_method", kBiasMethods, "none");
  o.bias_method = sim::parse_bias_method(bm);
  o.window = static_cast<int>(node.get_int_in("window", o.window, 1, 100000000));
  o.calibration_s = node.positive("calibration_s", o.calibration_s);
  if (bm != "moving-average" && bm != "moving-average-centred")
    node.mark_inert("window", "bias_method is " + bm);
  if (bm != "calibration") node.mark_inert("calibration_s", "bias_method is " + bm);

  o.motion = parse_motion(node["motion"], o.rate_hz);
  o.histogram_bins = static_cast<int>(node.get_int_in("histogram_bins", 0, 0, 100000));
  out.allan = node.get_bool("allan", false);
  if (out.allan) o.record_trials = 1;
  o.trials_per_chunk = static_cast<int>(node.get_int_in("trials_per_chunk", o.trials_per_chunk, 1, 1000000));
  parse_fusion(node["fusion"], out);
  parse_raw_output(node["raw_output"], o, out);

  // The array, then the white-noise override (which keeps the array's correlations).
  const YNode array_yaml = [&]() -> YNode {
    if (node.has("array") || !study_root) return node["array"];
    return array_node(node, *study_root);
  }();
  StudyArray sa = parse_study_array(array_yaml);
  out.array = std::move(sa.array);
  out.label = sa.label;
  if (!sa.measured_terms.empty()) apply_measured_terms(sa.measured_terms, noise, o);
  if (noise.has("sigma_dps") && noise.has("arw_deg_rt_h"))
    noise["arw_deg_rt_h"].fail("give noise.sigma_dps or noise.arw_deg_rt_h, not both");
  if (noise.has("kalibr_file")) apply_kalibr_noise(noise, o, out.array);
  if (noise.has("sigma_dps") || noise.has("arw_deg_rt_h")) {
    const double sigma = noise.has("sigma_dps")
                             ? noise.positive("sigma_dps", 0.0)
                             : sim::sigma_from_arw(noise.positive("arw_deg_rt_h", 0.0), o.rate_hz);
    out.array = out.array.with_white_sigma(sigma);
  }
  if (o.common_mode_rho > 0.0 && !out.array.diagonal_noise())
    noise["common_mode_rho"].fail(
        "the array already has a full noise covariance (correlations or covariance): give the "
        "correlation there, not both");
  o.faults = parse_faults(node["faults"], out.array, o.duration_s);
  parse_fdi(node["fdi"], role == SimulationRole::kFaultDetection, out);
  try {
    o.validate(out.array.rows());
  } catch (const InvalidInput& e) {
    fail_at_key(node, e.what());
  }
  return out;
}

namespace {
void mark_tree(const YNode& parent, const std::string& key, const std::string& why) {
  parent.mark_inert(key, why);
  const YNode child = parent[key];
  if (child.is_map()) {
    for (const std::string& k : child.keys()) mark_tree(child, k, why);
  } else if (child.is_sequence()) {
    for (std::size_t i = 0; i < child.size(); ++i) {
      const YNode e = child.at(i);
      if (e.is_map())
        for (const std::string& k : e.keys()) mark_tree(e, k, why);
    }
  }
}
}  // namespace

void mark_metrics_only(const YNode& node) {
  const std::string why = "simulate is false: only the geometry metrics are computed (simulate: true runs the simulation)";
  const bool arw = node["noise"].has("arw_deg_rt_h") || node["noise"].has("kalibr_file");
  for (const std::string& key : node.keys()) {
    if (key == "kind" || key == "name" || key == "sweep" || key == "simulate" || key == "array") continue;
    if (key == "rate_hz" && arw) continue;
    if (key == "noise" || key == "fdi") {
      const YNode sub = node[key];
      for (const std::string& k : sub.keys()) {
        if (key == "noise" && (k == "sigma_dps" || k == "arw_deg_rt_h" || k == "kalibr_file")) continue;
        if (key == "fdi" && (k == "false_alarm_probability" || k == "missed_detection_probability" || k == "window_samples"))
          continue;
        mark_tree(sub, k, why);
      }
      continue;
    }
    mark_tree(node, key, why);
  }
}

std::string simulation_schema_markdown() {
  std::string md = "| key | flag | unit | default | meaning |\n|---|---|---|---|---|\n";
  for (const SchemaKey& k : simulation_schema()) {
    std::string meaning = k.help;
    if (!k.choices.empty() && k.path != "array.platform") {
      meaning += " (";
      for (std::size_t i = 0; i < k.choices.size(); ++i) meaning += (i ? ", " : "") + k.choices[i];
      meaning += ")";
    }
    auto cell = [](const std::string& s) { return s.empty() ? std::string() : "`" + s + "`"; };
    md += fmt::format("| `{}` | {} | {} | {} | {} |\n", k.path, cell(k.flag), k.unit,
                      cell(k.default_value), meaning);
  }
  return md;
}

}  // namespace gyroarray::io
