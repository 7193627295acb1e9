#pragma once
// Sensor selection and fusion of recorded data (issue 6): given where each recorded
// sensor sits (a search problem whose sites carry the recording index) and its measured
// noise, the optimizer's exhaustive search gives the best set of k sensors for every k;
// the recorded rates of that set are de-biased with the sim module's bias removal
// (sim/bias_removal.hpp, the same code the Monte-Carlo engine uses), fused by weighted
// least squares (thesis (2.6)), and the measured 1-sigma of the fused error is set
// beside the predicted one (2.8).
//
// The fused error is the fused rate minus the true body rate. With a reference (a
// motion-table log of the true rate, resampled onto the recordings' epochs) it is
// exactly that; without one, the true rate is taken as constant (a static recording):
// after bias removal the fused output is the fused error.

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <gyroarray/fdi/detector.hpp>
#include <gyroarray/geometry/sensor.hpp>
#include <gyroarray/optim/objective.hpp>
#include <gyroarray/optim/search.hpp>
#include <gyroarray/recorded/characterize.hpp>
#include <gyroarray/recorded/recording.hpp>
#include <gyroarray/sim/bias_removal.hpp>
#include <gyroarray/sim/detection.hpp>
#include <gyroarray/sim/error_model.hpp>
#include <gyroarray/sim/filter_fusion.hpp>
#include <gyroarray/sim/moments.hpp>

namespace gyroarray::recorded {

struct FuseOptions {
  /// Bias removal "mean" (the default): subtract each channel's mean over the whole
  /// recording (the means go to the sim module's kKnown removal; white-noise variance
  /// factor 1 - 1/N for N samples). When false, `bias` says what is done.
  bool record_mean = true;
  /// The sim module's bias removal (used when record_mean is false): none, known,
  /// calibration, moving-average, moving-average-centred, with the window M [points].
  sim::BiasRemovalOptions bias;
  /// Calibration window [s], converted to bias.calibration_epochs = round(calibration_s
  /// x rate_hz); 0 = take bias.calibration_epochs as given.
  double calibration_s = 0.0;
  /// kKnown: the bias of every channel [recording][channel] [deg/s] (see
  /// known_biases_from_noise_yaml).
  std::vector<std::vector<double>> known_bias_dps;
  /// Sample rate [Hz]: converts the calibration window, and gives the recordings' time
  /// base when they have no time column (epoch k at k / rate_hz). 0 = unknown.
  double rate_hz = 0.0;
  int min_size = 1;             ///< smallest k
  int max_size = 0;             ///< largest k; 0 = all sensors
  optim::Objective objective;   ///< selection objective (default: trace(P), the thesis's PI)
  double confidence = 0.95;     ///< two-sided confidence of the measured sigma interval
  int threads = 1;              ///< search threads (the result does not depend on it)
  /// Also fuse the de-biased rates of every k by the Kalman filter (sim/filter_fusion.hpp,
  /// steady-state gain), beside the WLS result (FusedSize::filter). Needs rate_hz and a
  /// bias removal that keeps the rate's low frequencies (mean, none, known, calibration).
  std::optional<sim::FilterFusionOptions> filter;
  /// The filter's bias states [recording][channel]: bias_walk_dps_rt_s (and gm_sigma_dps,
  /// gm_tau_s) per channel, e.g. the rate random walk K a characterisation identified;
  /// empty = no bias states.
  std::vector<std::vector<sim::AxisErrors>> filter_noise;
  /// The parity test on every recorded sensor at once (issue 13; FuseResult::parity):
  /// the fdi detector (test, P_fa, window, CUSUM design) run over the de-biased
  /// samples, each alarm with its blamed sensor. Empty: not run.
  std::optional<fdi::DetectorOptions> parity;
  int parity_max_listed = 10;   ///< alarm runs listed in FuseResult::parity (the rest counted)
  void validate() const;        ///< throws InvalidInput naming the field

  /// "mean" or the sim method's name (sim::to_string).
  std::string bias_name() const;
  /// The sim options actually applied (the record mean becomes kKnown with the means;
  /// the calibration window in epochs).
  sim::BiasRemovalOptions removal() const;
  /// White-noise variance factor of the bias removal for `epochs` samples: 1 - 1/N for
  /// the record mean, else sim's BiasRemovalOptions::white_variance_factor().
  double variance_factor(std::int64_t epochs) const;
};

/// Sets `options.record_mean` and `options.bias.method` from "mean" or one of the sim
/// module's names (none, known, calibration, moving-average, moving-average-centred;
/// an underscore may replace a hyphen). Throws InvalidInput listing the choices.
void set_fusion_bias(FuseOptions& options, const std::string& name);
/// "mean, none, known, calibration, moving-average, moving-average-centred".
std::string fusion_bias_choices();

struct FusedSize {
  int k = 0;
  std::vector<int> recordings;        ///< 0-based recording index of each chosen sensor
  std::vector<std::string> labels;    ///< site labels of the chosen sensors
  std::uint64_t ties = 0;             ///< configurations tying with the chosen optimum
  double objective_value = 0.0;       ///< of the chosen configuration
  int dimension = 3;                  ///< body axes the array observes (the first `dimension` entries)
  double predicted_trace = 0.0;       ///< trace(P) [(deg/s)^2], (2.8) times the bias factor
  Eigen::Vector3d predicted_sigma_dps = Eigen::Vector3d::Zero();  ///< per body axis
  Eigen::Vector3d measured_sigma_dps = Eigen::Vector3d::Zero();   ///< std of the fused error
  Eigen::Vector3d measured_low_dps = Eigen::Vector3d::Zero();     ///< iid chi-square interval
  Eigen::Vector3d measured_high_dps = Eigen::Vector3d::Zero();
  Eigen::Vector3d fused_mean_dps = Eigen::Vector3d::Zero();       ///< mean of the fused error
  double predicted_mean_sigma_dps = 0.0, measured_mean_sigma_dps = 0.0;  ///< over the axes
  double measured_mean_low_dps = 0.0, measured_mean_high_dps = 0.0;      ///< mean of the bounds
  /// Improvement (5.3) against the k = 1 optimum of the same run [%].
  double predicted_improvement_percent = 0.0, measured_improvement_percent = 0.0;
  /// The Kalman filter on the same rates (FuseOptions::filter), when it ran.
  struct Filter {
    /// Predicted: the stationary 1-sigma of the observable error (Riccati), its cross
    /// term and the common-mode drift's spread about its mean over the record,
    /// K_cm^2 T / 6: sqrt(sigma_ss^2 + cross + K_cm^2 T / 6).
    Eigen::Vector3d predicted_sigma_dps = Eigen::Vector3d::Zero();
    Eigen::Vector3d steady_sigma_dps = Eigen::Vector3d::Zero();
    Eigen::Vector3d common_mode_k_dps_rt_s = Eigen::Vector3d::Zero();
    Eigen::Vector3d measured_sigma_dps = Eigen::Vector3d::Zero();  ///< std of the fused error
    /// Chi-square interval with the effective number of samples: n / (1 + 2 sum rho_l^2)
    /// from the predicted autocorrelation (Bartlett) for the stationary part, combined
    /// (Satterthwaite) with the common-mode drift's spread about its mean, whose
    /// relative variance is 0.8 (one realisation of a walk); effective_samples - 1 are
    /// the interval's degrees of freedom.
    Eigen::Vector3d measured_low_dps = Eigen::Vector3d::Zero(), measured_high_dps = Eigen::Vector3d::Zero();
    Eigen::Vector3d effective_samples = Eigen::Vector3d::Zero();
    Eigen::Vector3d arw_deg_rt_h = Eigen::Vector3d::Zero();         ///< white-noise density x 60
    Eigen::Vector3d f_3db_hz = Eigen::Vector3d::Zero(), noise_bandwidth_hz = Eigen::Vector3d::Zero();
    double predicted_mean_sigma_dps = 0.0, measured_mean_sigma_dps = 0.0;
    int states = 0;
  };
  std::optional<Filter> filter;
};

/// Consecutive alarm samples of the parity test (a gap of one quiet sample ends a run).
struct ParityAlarmRun {
  std::int64_t first_sample = 0, last_sample = 0;  ///< 0-based fused samples
  double first_time_s = 0.0, last_time_s = 0.0;    ///< NaN when the time base is unknown
  std::uint64_t alarms = 0;
  double peak_statistic = 0.0;
  int blamed_sensor = -1;        ///< 0-based recording blamed most often in the run
  std::uint64_t blamed_alarms = 0;  ///< how often
};

/// The parity test over a whole recording (FuseOptions::parity).
struct ParityCheck {
  std::string test;              ///< "per-sample", "window", "cusum"
  int sensors = 0, rows = 0, parity_dof = 0, window_samples = 1;
  double threshold = 0.0;        ///< chi-square threshold (or the CUSUM h)
  double false_alarm_design = 0.0;  ///< per decision (CUSUM: 1 / target ARL0)
  std::uint64_t decisions = 0, alarms = 0;
  /// The alarm rate over the independent decisions (every decision of the per-sample
  /// test, every W-th of the window test; none for the CUSUM), Clopper-Pearson, valid
  /// only if the de-biased samples are white (method says so).
  sim::Proportion alarm_rate;
  std::vector<std::uint64_t> blamed_by_sensor;  ///< alarms per recording
  std::uint64_t runs_total = 0;
  std::vector<ParityAlarmRun> runs;  ///< the first parity_max_listed runs
  double max_abs_cos = 0.0;      ///< the array's isolability (fdi), 1: some pair cannot be told apart
  std::vector<std::string> notes;  ///< the noise model and what it leaves out
};

struct FuseResult {
  std::size_t samples = 0;        ///< fused samples (processed epochs) per axis
  std::size_t record_samples = 0; ///< samples of each recording before bias removal
  std::int64_t first_epoch = 0;   ///< recording epoch (0-based) of fused sample 0
  double first_time_s = 0.0;      ///< its time [s] (NaN when the time base is unknown)
  /// Time of every fused sample [s]: the recordings' time column, else epoch / rate_hz;
  /// empty when neither is known.
  std::vector<double> time_s;
  std::string bias_method;        ///< "mean" or the sim method's name
  int window = 0;                 ///< moving-average window M [points] (0 = not used)
  std::int64_t calibration_epochs = 0;  ///< calibration window [epochs] (0 = not used)
  double variance_factor = 1.0;   ///< white-noise variance factor of the bias removal
  std::string bias_note;          ///< what bias handling did
  std::string reference;          ///< source of the reference log (empty: static assumption)
  /// How the error was measured, and warnings (moving average with a moving reference).
  std::vector<std::string> notes;
  std::string description;        ///< of the search problem
  std::vector<FusedSize> by_size;
  /// Fused body rate of the optimum of each size [k - min_size][axis][sample] (deg/s).
  std::vector<std::vector<std::vector<double>>> fused_rate_dps;
  /// Reference body rate at the fused samples [axis][sample] (deg/s); empty without one.
  std::vector<std::vector<double>> reference_dps;
  /// The filter's fused rate, as fused_rate_dps (empty without FuseOptions::filter).
  std::vector<std::vector<std::vector<double>>> filter_rate_dps;
  std::string filter_description;   ///< the filter's model, in words
  std::string filter_observability; ///< of the largest k
  std::optional<ParityCheck> parity;  ///< FuseOptions::parity, on every recorded sensor
};

/// A search problem over an explicit list of sensors (no platform): site i is sensor
/// i, recording i, with the spec's per-axis white noise. No symmetry is assumed.
optim::SearchProblem listed_sensors_problem(const std::vector<geometry::SensorSpec>& sensors);

/// The recordings minus the motion the reference explains, to measure the sensors' noise
/// on a moving table: channel a of recording i minus s_a . w(t), with s_a the axis
/// direction (body frame) of the site naming recording i and w the reference body rate
/// interpolated at the recording's times (time column, else epoch / rate_hz). The
/// reference must cover every recording. The quantization step is cleared.
std::vector<Recording> subtract_reference(const std::vector<Recording>& recordings,
                                          const optim::SearchProblem& problem,
                                          const Recording& reference, double rate_hz);

/// Selection and fusion. `recordings` must be synchronised (same length) and each must
/// have as many channels as its sensor has axes, in the sensor's axis order; site.sensor
/// of every site of `problem` is the index of its recording. The sites' sigma_xyz_dps in
/// `problem` are the noise used for the selection and the prediction (pass the measured
/// ones). `reference` (optional, from read_rate_reference) is the true body rate: it is
/// linearly interpolated onto the fused samples' times (the first recording's time
/// column, else epoch / rate_hz) and must cover them. Throws InvalidInput on a mismatch.
FuseResult fuse_recordings(const std::vector<Recording>& recordings,
                           const optim::SearchProblem& problem, const FuseOptions& options = {},
                           const Recording* reference = nullptr);

/// Triads mounted on faces of a platform, one per recording (thesis Table 2 for the test
/// bed: faces testbed_table2_faces()).
struct MountedTriads {
  std::string platform = "icosahedron";  ///< geometry::platform_by_name
  std::vector<int> faces;                ///< 0-based face of each recording's triad
  std::vector<int> positions = {0};      ///< 0-based mounting position: one, or one per recording
  int reference_face = 0;                ///< 0-based; its panel frame is the body frame
  int reference_position = 0;
};

/// Where each recorded sensor sits, in recording order: an explicit sensor list (its
/// sigmas are replaced by the measured ones), or, when that is empty, mounted triads.
struct FusionGeometry {
  /// Listed sensors, geometry only: their noise is the one measured on the recordings.
  std::vector<geometry::Sensor> sensors;
  MountedTriads triads;
};

/// The noise used for selection and prediction.
enum class NoiseSigma {
  kStd,       ///< the measured std (quantization noise included, as in the fused data)
  kSheppard,  ///< the Sheppard-corrected sigma where reliable (AxisCharacterization::sigma_dps)
};
NoiseSigma parse_noise_sigma(const std::string& text);  ///< "std", "sheppard"
/// The axis' sigma [deg/s] of the given kind.
double measured_sigma(const AxisCharacterization& axis, NoiseSigma sigma);

struct MeasuredFuseOptions {
  FuseOptions fuse;                     ///< fuse.rate_hz is set from the measured rate
  NoiseSigma sigma = NoiseSigma::kStd;
  /// Sample rate [Hz] of the uniform time base (0 = the mean rate of the time column).
  double rate_hz = 0.0;
  void validate() const;                ///< throws InvalidInput naming the field
};

struct MeasuredFusion {
  /// Each sensor's measured noise as used for the selection and the prediction (with a
  /// reference: measured on the recording minus the motion the reference explains).
  std::vector<SensorCharacterization> noise;
  optim::SearchProblem problem;  ///< the geometry with the measured per-axis sigmas
  FuseResult result;
  /// With the filter (fuse.filter): the data sheet of the recorded virtual gyro, the Allan
  /// deviation and IEEE-952 fit of one raw channel (the first channel of the largest k's
  /// first sensor), of the WLS fused body x and of the filter's body x at the largest k.
  /// The filter's fit uses the taus from 1 / f_3dB on, where its output is white again.
  std::optional<AllanAnalysis> datasheet;
};

/// `gyroarray fuse` as one call: characterises every recording (uniform time base),
/// builds the search problem of `geometry` with each sensor axis' measured sigma, and
/// with a reference measures the noise again on the recordings minus the motion the
/// reference explains (axis direction . reference rate) before fuse_recordings. With a
/// filter (fuse.filter) whose bias model is from-noise and no fuse.filter_noise, each
/// channel's bias state is the rate random walk K its IEEE-952 fit identified (none when
/// the fit does not identify K). Throws InvalidInput on a geometry that does not match the recordings.
MeasuredFusion fuse_measured(const std::vector<Recording>& recordings,
                             const FusionGeometry& geometry, const MeasuredFuseOptions& options,
                             const Recording* reference = nullptr);

}  // namespace gyroarray::recorded
