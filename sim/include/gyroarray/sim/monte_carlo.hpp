#pragma once
// The Monte-Carlo engine: simulate what an array of MEMS rate gyros outputs, process it
// as an experimenter would (bias handling, weighted least-squares fusion, integration),
// and collect streaming statistics over many trials.
//
// Reproducibility: every random number is addressed by (seed, trial, stream, index)
// (sim/random.hpp), and trials are reduced in a fixed order: trials are grouped into
// chunks of `trials_per_chunk` consecutive trial indices, each chunk folds its trials in
// index order, and chunks fold in index order. So any thread count, and any split of the
// trials into ranges run separately and merged (TrialSet::merge), give bit-identical
// summaries.

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <gyroarray/core/stop.hpp>
#include <gyroarray/geometry/array.hpp>
#include <gyroarray/sim/bias_removal.hpp>
#include <gyroarray/sim/detection.hpp>
#include <gyroarray/sim/error_model.hpp>
#include <gyroarray/sim/filter_fusion.hpp>
#include <gyroarray/sim/faults.hpp>
#include <gyroarray/sim/moments.hpp>
#include <gyroarray/sim/prediction.hpp>

namespace gyroarray::sim {

namespace detail {
class FusionEngine;
class FaultInjector;
class DetectionSetup;
struct WalkTable;
}  // namespace detail

struct SimOptions {
  double rate_hz = 100.0;       ///< sample rate [Hz]
  double duration_s = 60.0;     ///< length of each trial's run [s] (after any calibration)
  std::int64_t trials = 100;    ///< number of Monte-Carlo trials
  std::uint64_t seed = 1;       ///< master seed of every random stream
  int threads = 0;              ///< OpenMP threads (0: OpenMP's default)

  /// Error terms of every axis (the white noise is the array's R).
  AxisErrors errors;
  /// Optional per-row errors (one per row of H) replacing `errors`.
  std::vector<AxisErrors> axis_errors;
  /// Common-mode white noise: correlation rho in [0, 1) between the white noise of every
  /// pair of axes (shared vibration or supply). Requires a diagonal array R; a full
  /// covariance set on the array (SensorArray::set_noise_covariance) is used via its
  /// Cholesky factor instead.
  double common_mode_rho = 0.0;

  Quantization quantization = Quantization::kRound;
  double quant_step_dps = kDefaultQuantStepDps;  ///< step q [deg/s]
  double full_scale_dps = kDefaultFullScaleDps;  ///< saturation at +-full scale [deg/s]

  BiasMethod bias_method = BiasMethod::kNone;
  int window = 101;             ///< moving-average points M (odd for the centred average)
  double calibration_s = 10.0;  ///< calibration window [s], before the run, static

  Motion motion;

  int histogram_bins = 0;                   ///< 0: no histograms
  double histogram_half_width_sigma = 5.0;  ///< range +- this many predicted sigmas
  std::int64_t record_trials = 0;           ///< keep time series of trials [0, this)
  std::vector<std::int64_t> raw_trials;     ///< trials (0-based) whose raw outputs go to a RawSink
  int trials_per_chunk = 16;                ///< reduction granularity (part of the result)
  /// Also fuse every trial by the Kalman filter on the same raw measurements, and set it
  /// beside the WLS path (sim/filter_fusion.hpp; SimSummary::fusion).
  std::optional<FilterFusionOptions> filter;
  /// The data sheet of the virtual gyro: the Allan deviation of every fusion path and of
  /// one raw gyro, averaged over the trials, with the IEEE-952 terms (keeps each trial's
  /// fused series in memory while it runs).
  bool datasheet = false;

  /// Injected sensor faults (sim/faults.hpp); none by default.
  std::vector<FaultSpec> faults;
  /// Fault detection, isolation and reconfiguration on the processed samples
  /// (sim/detection.hpp); off when empty.
  std::optional<DetectionOptions> detection;

  /// Throws InvalidInput naming the field. `rows` is the array's number of rows.
  void validate(int rows) const;
  std::int64_t epochs() const;              ///< processed run length, round(duration*rate)
  std::int64_t calibration_epochs() const;  ///< round(calibration_s*rate) if used, else 0
  BiasRemovalOptions bias_removal() const;  ///< method, window and calibration epochs
};

/// Per-trial (or merged) streaming statistics. Memory is proportional to the number of
/// channels (and histogram bins), never to the run length.
struct TrialStats {
  std::vector<MomentAccumulator> channels;  ///< error of each processed row [deg/s]
  std::vector<MomentAccumulator> fused;     ///< fused body-rate error per body axis [deg/s]
  std::vector<MomentAccumulator> angle_end; ///< integrated angle error at the end [deg],
                                            ///< one value per trial
  std::vector<Histogram> channel_histograms, fused_histograms;
  /// Per trial, in trial order: the mean and the population variance (M2 / n) of the
  /// fused error of each body axis, [trial * dimension + axis] (for the between-trial
  /// interval when samples within a trial are dependent).
  std::vector<double> trial_mean, trial_var;
  /// Samples within one quantization step of full scale (saturated), over all rows.
  std::uint64_t saturated = 0;
  FusionTrialStats fusion;  ///< filter path and data sheet (empty unless asked for)
  DetectionTrialStats detection;  ///< enabled only when SimOptions::detection is set
  void merge(const TrialStats& other);
};

/// Time series of one recorded trial (SimOptions::record_trials).
struct TimeSeries {
  std::int64_t trial = 0;
  std::int64_t first_epoch = 0;  ///< epoch (from the start of the run) of sample 0
  std::vector<std::vector<double>> channel_error_dps;  ///< [row][sample]
  std::vector<std::vector<double>> fused_error_dps;    ///< [body axis][sample]
  std::vector<std::vector<double>> angle_error_deg;    ///< [body axis][sample]
};

/// Results of a range of trials, mergeable with the results of other ranges.
class TrialSet {
 public:
  /// Adds the trials of `other` (disjoint trial indices; throws InvalidInput otherwise).
  void merge(TrialSet other);
  std::int64_t trial_count() const;
  /// The canonical fold (see the file comment). Throws InvalidInput if empty.
  TrialStats fold() const;
  const std::vector<TimeSeries>& series() const { return series_; }
  /// Replaces the recorded time series (restores a serialized set, sim/serialize.hpp).
  void set_series(std::vector<TimeSeries> series) { series_ = std::move(series); }

  struct Entry {
    std::int64_t first_trial = 0, count = 0;
    TrialStats stats;
  };
  std::vector<Entry> entries;  ///< sorted by first_trial
  int trials_per_chunk = 16;

 private:
  friend class MonteCarlo;
  std::vector<TimeSeries> series_;
};

struct ChannelResult {
  Moments moments;                          ///< of the error [deg/s]
  std::optional<SheppardMoments> sheppard;  ///< raw quantized rows only
  double predicted_std_dps = 0.0;           ///< white + quantization, after processing
  Histogram histogram;                      ///< empty unless histogram_bins > 0
};

struct SimSummary {
  int rows = 0, dimension = 3;
  std::int64_t trials = 0;
  std::int64_t epochs_per_trial = 0;      ///< generated, including calibration
  std::uint64_t samples_per_channel = 0;  ///< processed samples over all trials

  std::vector<ChannelResult> channels;    ///< one per row of H
  std::vector<ChannelResult> fused;       ///< one per body axis

  /// Predicted fused 1-sigma per body axis [deg/s], every modelled term through the
  /// bias handling (sim/prediction.hpp): prediction.fused_sigma_dps. Terms without a
  /// closed form are listed in prediction.not_predicted, never folded in silently.
  Eigen::VectorXd predicted_sigma_dps;
  ErrorPrediction prediction;
  Eigen::VectorXd white_only_sigma_dps;   ///< sqrt(diag P), thesis (2.8)
  /// Simulated fused 1-sigma: the RMS error about its mean over every sample of every
  /// trial. Independent samples: the pooled std (n - 1); dependent samples with T >= 2
  /// trials: sqrt(mean within-trial variance + between-trial variance of the trial
  /// means), unbiased for sigma^2 of sim/prediction.hpp.
  Eigen::VectorXd simulated_sigma_dps;
  Eigen::VectorXd sigma_ci_low_dps, sigma_ci_high_dps;  ///< 95 % (NaN when not available)
  /// Standard error of the simulated sigma^2 [(deg/s)^2] (NaN when not available).
  Eigen::VectorXd variance_se_dps2;
  /// How the interval was computed: "chi-square (independent samples)", "between-trial,
  /// Satterthwaite chi-square (T trials)", or why there is none.
  std::string interval_method;
  bool samples_independent = true;        ///< in time, within and between trials
  std::uint64_t saturated_samples = 0;    ///< samples at full scale (clipped)
  double processing_factor = 1.0;         ///< white-noise variance factor of the bias handling

  /// ARW [deg/sqrt(h)]: predicted from the fused sigma, (2.11): sigma sqrt(dt) * 60;
  /// from the simulated sigma likewise; and from the integrated angle error at the end
  /// of the run, sqrt(mean(theta^2) / T) * 60 (needs >= 2 trials; meaningful for bias
  /// handling none/known/calibration, not for the moving average).
  Eigen::VectorXd arw_predicted_deg_rt_h, arw_from_sigma_deg_rt_h, arw_from_angle_deg_rt_h;
  std::vector<Moments> angle_end_deg;     ///< across trials, per body axis [deg]

  geometry::Analysis analysis;            ///< of the array with the effective R
  std::vector<std::string> warnings;
  std::vector<TimeSeries> series;
  /// WLS and Kalman paths side by side, data sheets (SimOptions::filter / datasheet).
  std::optional<FusionSummary> fusion;
  /// Detection, isolation and reconfiguration figures (SimOptions::detection).
  std::optional<DetectionSummary> detection;
};

/// Receives the raw simulated sensor outputs of chosen trials while they are made, for
/// users who feed their own pipelines (io/raw_output.hpp writes HDF5 and CSV). The
/// engine calls it from its worker threads: one trial's calls come in epoch order from
/// one thread, different trials from different threads (implementations lock).
class RawSink {
 public:
  virtual ~RawSink() = default;
  virtual void begin_trial(std::int64_t trial) = 0;
  /// `nb` epochs from epoch `first_epoch` (0 = the first of the calibration window, if
  /// any): m[j * rows + r] the output of row r [deg/s] after saturation and quantization,
  /// w[j * 3 + c] the true body rate [deg/s].
  virtual void block(std::int64_t trial, std::int64_t first_epoch, std::size_t nb, const double* m,
                     const double* w) = 0;
  virtual void end_trial(std::int64_t trial) = 0;
};

/// Progress: trials finished so far and in total (called from any thread, serialised).
using ProgressCallback = std::function<void(std::int64_t done, std::int64_t total)>;

class MonteCarlo {
 public:
  /// Validates the options against the array and precomputes the fusion. Throws
  /// InvalidInput (bad options) or UnobservableError (array cannot observe the rate).
  MonteCarlo(const geometry::SensorArray& array, SimOptions options);

  /// Runs trials [begin, end) (OpenMP over chunks of trials).
  /// A stop request (`stop`) ends the run within one block of epochs per thread (about
  /// a millisecond) by throwing core::Interrupted.
  /// `raw` (optional) receives the raw outputs of the trials in SimOptions::raw_trials.
  TrialSet run(std::int64_t begin, std::int64_t end, const ProgressCallback& progress = {},
               const core::StopToken& stop = {}, RawSink* raw = nullptr) const;
  /// Predictions, statistics, confidence intervals and warnings of a set of trials.
  SimSummary summarize(const TrialSet& set) const;
  /// run(0, trials) then summarize.
  SimSummary run_all(const ProgressCallback& progress = {}, const core::StopToken& stop = {},
                     RawSink* raw = nullptr) const;

  const SimOptions& options() const { return options_; }
  const geometry::Analysis& analysis() const { return analysis_; }
  /// Fusion matrix F (dimension x rows) used on the processed measurements.
  const Eigen::MatrixXd& fusion() const { return analysis_.fusion; }

  struct Workspace;  // per-thread buffers (defined in the .cpp)

 private:
  class Trial;  // one trial, block by block (the .cpp)
  void run_trial(std::int64_t trial, Workspace& ws, TrialStats& stats, TimeSeries* series,
                 const core::StopToken& stop, RawSink* raw) const;
  TrialStats empty_stats() const;

  SimOptions options_;
  geometry::Analysis analysis_;
  int rows_ = 0, dim_ = 3;
  Eigen::MatrixXd H_;        // nominal rows x dim
  std::vector<double> fusion_rowmajor_;  // F, dimension x rows, row-major
  Eigen::MatrixXd chol_;     // lower Cholesky factor of a full R (empty if not used)
  std::vector<double> sigma_, sigma_indep_, sigma_common_;
  std::vector<AxisErrors> errors_;
  std::vector<std::pair<int, int>> row_index_;
  std::vector<std::uint32_t> streams_white_, streams_walk_, streams_gm_;  // per row
  double predicted_channel_var_factor_ = 1.0;
  ErrorPrediction prediction_;
  bool samples_independent_ = true;
  Eigen::VectorXd white_fused_sigma_;
  std::shared_ptr<const detail::FusionEngine> fusion_;  // SimOptions::filter / datasheet
  std::shared_ptr<const detail::FaultInjector> faults_;     // null without faults
  std::shared_ptr<const detail::DetectionSetup> detection_;  // null without detection
  std::shared_ptr<const detail::WalkTable> walk_;  // innovations-form coefficients, or null
};

/// What a simulation will need, estimated before any work (shown by --dry-run, used to
/// refuse runs that would not fit): peak memory of this process, result size, time.
struct ResourceEstimate {
  double memory_bytes = 0.0;     ///< peak, all threads, statistics and recorded series
  double output_bytes = 0.0;     ///< results written (HDF5 group, histograms, series)
  double row_samples = 0.0;      ///< trials x epochs x rows: the work
  double seconds = 0.0;          ///< at 5 ns per row-sample and thread (Release build)
};
ResourceEstimate estimate_resources(const SimOptions& options, int rows, int dimension, int threads);

/// MonteCarlo(array, options).run_all(progress).
SimSummary simulate(const geometry::SensorArray& array, const SimOptions& options,
                    const ProgressCallback& progress = {});

}  // namespace gyroarray::sim
