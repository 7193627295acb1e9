#pragma once
// Characterisation of every axis of recorded gyro data (issue 6): mean (bias), std,
// Sheppard-corrected std, skewness, kurtosis, Allan deviation and the IEEE Std 952 noise
// terms. The statistics are the sim module's (sim/moments.hpp, sim/allan.hpp): there is
// no second implementation here, only the choice of the time base and the bookkeeping.

#include <optional>
#include <string>
#include <vector>

#include <gyroarray/recorded/recording.hpp>
#include <gyroarray/sim/allan.hpp>
#include <gyroarray/sim/moments.hpp>

namespace gyroarray::recorded {

enum class TimeBase {
  /// Samples taken as uniformly spaced at the mean rate (n - 1) / duration (README of
  /// the MPU6050 data: the host timestamps are jittery, the sensor clock is not).
  kUniformMean,
  /// Linear interpolation onto a uniform grid at resample_rate_hz (0 = the mean rate).
  /// Interpolated values are no longer quantized, so no Sheppard correction is applied.
  kResample,
};
TimeBase parse_time_base(const std::string& text);  ///< "uniform", "resample"
std::string to_string(TimeBase base);

struct CharacterizeOptions {
  TimeBase time_base = TimeBase::kUniformMean;
  /// Sample rate [Hz] to use instead of the one from the time column; required for
  /// recordings without a time column. 0 = from the data.
  double rate_hz = 0.0;
  double resample_rate_hz = 0.0;  ///< kResample grid rate [Hz]; 0 = the mean rate
  /// Quantization step [deg/s] for Sheppard's correction; 0 = the recording's declared
  /// step; negative = no correction.
  double quant_step_dps = 0.0;
  double sigma_confidence = 0.95;  ///< two-sided confidence of the std interval
  sim::AllanOptions allan;         ///< estimator and taus (default: overlapping, octaves)
  void validate() const;           ///< throws InvalidInput naming the field
};

struct AxisCharacterization {
  std::string channel;
  std::size_t samples = 0;
  double rate_hz = 0.0;
  double quant_step_dps = 0.0;           ///< used for Sheppard (0 = none)
  sim::Moments moments;                  ///< mean = bias [deg/s], std [deg/s], ...
  std::optional<sim::SheppardMoments> sheppard;
  sim::Interval std_interval;            ///< of moments.std, iid Gaussian, sigma_confidence
  /// The white-noise sigma a study should use [deg/s]: Sheppard-corrected std when the
  /// correction is reliable, else the plain std.
  double sigma_dps = 0.0;
  sim::AllanResult allan;
  std::optional<sim::NoiseFit> fit;      ///< empty when the fit failed (see note)
  double adev_min_dps = 0.0, tau_at_min_s = 0.0;  ///< minimum of the Allan curve
  /// Read-off bias instability B = min ADEV / 0.6643 [deg/s] (REFERENCE.md section 7),
  /// beside the fitted one: the fit may set B to 0 when other terms explain the floor.
  double bias_instability_readoff_dps = 0.0;
  std::string note;
};

struct SensorCharacterization {
  std::string sensor, source;
  TimeBase time_base = TimeBase::kUniformMean;
  double rate_hz = 0.0;
  std::string time_base_note;  ///< what was done with the time column
  std::vector<AxisCharacterization> axes;
};

/// The five IEEE-952 terms (sim/allan.hpp).
using sim::NoiseTerm;
/// "Q (quantization)", "N (angle random walk)", ...
std::string term_description(NoiseTerm term);

/// The fitted value of `term` in its sim::NoiseTerms unit (Q_deg, N_deg_rt_s, B_dps,
/// K_dps_rt_s, R_dps_per_s) when the fit identifies it, else empty: the fit's own
/// judgement (sim::NoiseFit::identified), for outputs that must not report an
/// unidentified term as a number (the Kalibr file).
std::optional<double> identified_term(const sim::NoiseFit& fit, NoiseTerm term);

/// The sample rate of the uniform time base: `given_rate_hz` when > 0, else the mean
/// rate (n - 1) / duration of the time column; `note` says which. Throws InvalidInput
/// when neither is known.
struct UniformRate {
  double rate_hz = 0.0;
  std::string note;
};
UniformRate uniform_rate(const Recording& recording, double given_rate_hz);

struct AllanAnalysisOptions {
  /// Sample rate [Hz]; 0 = the mean rate of the time column (uniform time base).
  double rate_hz = 0.0;
  sim::AllanOptions allan;  ///< estimator, taus, confidence
  void validate() const;    ///< throws InvalidInput naming the field
};

/// The Allan deviation of one channel and, for the overlapping and non-overlapping
/// estimators, the IEEE-952 fit of its terms.
struct ChannelAllan {
  std::string channel;
  int source_column = -1;             ///< 0-based column of the file (-1: unknown)
  sim::AllanResult allan;
  std::optional<sim::NoiseFit> fit;   ///< empty for modified/Hadamard, or when it failed
  std::string note;                   ///< why there is no fit
};

struct AllanAnalysis {
  std::string sensor, source;
  double rate_hz = 0.0;
  std::string time_base_note;  ///< how the rate was chosen (uniform_rate)
  std::vector<ChannelAllan> channels;
};

/// Allan deviation and IEEE-952 fit of every channel of a recording, the samples taken
/// as uniformly spaced (`gyroarray allan`; characterize() does the same per axis, with
/// the statistics besides).
AllanAnalysis allan_analysis(const Recording& recording, const AllanAnalysisOptions& options = {});
/// The same, consuming the recording's samples: the integrated angle is formed over them
/// (sim::allan_deviation), so a long record needs no second array. Same result.
AllanAnalysis allan_analysis(Recording&& recording, const AllanAnalysisOptions& options = {});

/// Characterises every channel of one recording. Throws InvalidInput when the sample
/// rate cannot be determined or a channel has fewer than 3 samples.
SensorCharacterization characterize(const Recording& recording, const CharacterizeOptions& options = {});
std::vector<SensorCharacterization> characterize(const std::vector<Recording>& recordings,
                                                 const CharacterizeOptions& options = {});

}  // namespace gyroarray::recorded
