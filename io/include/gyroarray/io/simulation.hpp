#pragma once
// The one schema of a Monte-Carlo simulation, and its one parser. The same keys are read
// from a study's `monte_carlo` run, from `gyroarray simulate --config FILE`, and from
// the `gyroarray simulate` flags (each flag sets exactly one key, docs/simulation.md has
// the table of every key and flag, generated from simulation_schema() and checked
// against it by a test).
//
//   array: {...}                 # docs/studies.md: platform faces, or sensors, or file
//   rate_hz: 100
//   duration_s: 60
//   trials: 100
//   noise: {sigma_dps, arw_deg_rt_h, bias_dps, bias_sigma_dps, bias_walk_dps_rt_s,
//           gm_sigma_dps, gm_tau_s, scale_factor_sigma, misalignment_sigma_deg,
//           common_mode_rho}
//   quantization: round          # or truncate
//   quant_step_dps: 0.0697       # 0 = no quantization
//   full_scale_dps: 2000
//   bias_method: moving-average  # none | known | calibration | moving-average | moving-average-centred
//   window: 101
//   calibration_s: 10
//   motion: {kind: sine, amplitude_deg: [30, 0, 0], frequency_hz: 0.1, phase_deg: 0}
//   histogram_bins: 0
//   allan: false
//   fusion: {method: wls, rate_model: random-walk, q_rate_dps2_per_s: 1,
//            q_acc_dpss2_per_s: 100, bias_model: from-noise, gain: steady-state,
//            datasheet: false}     # method: wls | kalman | both (docs/kalman.md)
//   faults:                      # injected faults (sim/faults.hpp, docs/fdi.md)
//     - {sensor: 5, axis: all, kind: step, start_s: 10, magnitude: 0.2, duration_s: 5}
//   fdi: {test: per-sample, false_alarm_probability: 1e-3, window_samples: 10, ...}
//
// Errors name the file, line, column and key, or the flag that set the value.

#include <string>
#include <vector>

#include <gyroarray/geometry/array.hpp>
#include <gyroarray/io/yaml.hpp>
#include <gyroarray/sim/monte_carlo.hpp>

namespace gyroarray::io {

/// kList: a list of maps (faults); its flag is repeatable, one entry per use, written
/// as key=value pairs ("kind=step,sensor=5,start_s=10,magnitude=0.2").
enum class ValueKind { kNumber, kInteger, kBool, kChoice, kVector3, kText, kPath, kIndexList, kList };

/// One key of the schema.
struct SchemaKey {
  std::string path;           ///< "noise.bias_walk_dps_rt_s"
  ValueKind kind = ValueKind::kNumber;
  std::string unit;           ///< "deg/s/sqrt(s)"; empty for none
  std::string default_value;  ///< as text; empty when there is none
  std::string flag;           ///< "--bias-walk" in `gyroarray simulate`; empty: YAML only
  std::string help;
  std::vector<std::string> choices;  ///< kChoice
};

/// Every key of a simulation, in documentation order. Keys of list entries are written
/// with "[]" ("faults[].magnitude").
const std::vector<SchemaKey>& simulation_schema();
/// The key at `path`, or nullptr; list indices match "[]" ("faults[2].kind").
const SchemaKey* find_simulation_key(const std::string& path);
/// A flag value of a kList key ("kind=step,sensor=5") as a YAML flow map text
/// ("{kind: step, sensor: 5}"); text already in braces is returned as it is. Throws
/// InvalidInput naming `flag` when a pair has no '='.
std::string list_entry_yaml(const std::string& text, const std::string& flag);

/// Where a simulation is written: a study's run (also `kind`, `name`, `sweep`; the seed
/// is the study's) or a stand-alone file / the command line (also `seed`).
enum class SimulationSource { kStudyRun, kStandalone };

/// fusion.method: the WLS path alone (as before), the Kalman filter beside it, or both
/// paths compared (the WLS path's tracking and data sheet reported too).
enum class FusionMethod { kWls, kKalman, kBoth };
std::string to_string(FusionMethod method);
/// What reads the simulation: a Monte-Carlo run (detection only with an `fdi:` section),
/// or fault detection (the `fdi` run kind and `gyroarray fdi`: detection always on, and
/// the key `simulate` is allowed; its reader reads it).
enum class SimulationRole { kMonteCarlo, kFaultDetection };

struct Simulation {
  geometry::SensorArray array{{geometry::single_axis_az_el(0.0, 0.0)}, 1.0};
  sim::SimOptions options;
  bool allan = false;     ///< Allan deviation of the first trial's fused error
  FusionMethod fusion = FusionMethod::kWls;  ///< options.filter is set unless kWls
  /// The geometry-metric settings of the `fdi:` section (false-alarm and missed-
  /// detection probabilities, window) for fdi::analyze_geometry.
  double fdi_false_alarm_probability = 1e-3;
  double fdi_missed_detection_probability = 1e-2;
  int fdi_window_samples = 10;
  std::string label;      ///< one line describing the array
  std::string raw_format = "hdf5";  ///< raw_output.format (trials: options.raw_trials)
};

/// Parses and validates a simulation. `study_root` (the whole study) supplies a
/// study-level `array` when the run has none. Relative file paths are relative to the
/// file that names them; values set by a flag, to the working directory.
Simulation parse_simulation(const YNode& node, SimulationSource source,
                            const YNode* study_root = nullptr,
                            SimulationRole role = SimulationRole::kMonteCarlo);

/// With `simulate: false` (the `fdi` run kind, `gyroarray fdi` without --simulate) only
/// the geometry metrics are computed: marks every key of `node` that they do not read
/// (all but array, noise.sigma_dps / arw_deg_rt_h and the fdi probabilities and
/// window) as having no effect, so that sweeping or flagging one is reported.
void mark_metrics_only(const YNode& node);

/// The markdown table of every key and flag, unit and default (docs/simulation.md).
std::string simulation_schema_markdown();

/// "triad" / "single-axis" and the other choice spellings that changed, for messages:
/// returns the current spelling of an old one, or empty.
std::string renamed_choice(const std::string& old_value);

}  // namespace gyroarray::io
