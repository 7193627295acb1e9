#pragma once
// The sensor error model and the true motion (docs/sim.md has every formula with units).
// Rates are deg/s, times s, angles deg unless a name says otherwise.

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include <gyroarray/core/units.hpp>

namespace gyroarray::sim {

/// White-noise spellings: the angle random walk N [deg/sqrt(h)] of samples at rate f
/// [Hz] has per-sample 1-sigma sigma = N / 60 * sqrt(f) [deg/s] (REFERENCE.md 2.11, 7).
double sigma_from_arw(double arw_deg_rt_h, double rate_hz);
double arw_from_sigma(double sigma_dps, double rate_hz);

/// Slowly varying errors of one sensor axis, added to its white noise (whose covariance
/// is the geometry::SensorArray's R, the one noise model).
struct AxisErrors {
  double bias_dps = 0.0;           ///< fixed turn-on bias [deg/s]
  double bias_sigma_dps = 0.0;     ///< spread of the turn-on bias, drawn per trial [deg/s]
  double bias_walk_dps_rt_s = 0.0; ///< rate random walk K [deg/s/sqrt(s)]: step K sqrt(dt)
  double gm_sigma_dps = 0.0;       ///< bias instability: stationary 1-sigma of a first-order
                                   ///< Gauss-Markov process [deg/s]
  double gm_tau_s = 100.0;         ///< its correlation time [s]
  double scale_factor_sigma = 0.0; ///< relative scale-factor error spread, per trial [-]
  double misalignment_sigma_deg = 0.0;  ///< axis misalignment spread per component, per trial
  void validate(const char* where) const;  ///< throws InvalidInput naming the field
};

/// How the output is quantized: mid-tread rounding q*round(x/q), or truncation
/// q*floor(x/q) (two's-complement ADC truncation), or not at all.
enum class Quantization { kNone, kRound, kTruncate };

/// q * round(x / q) or q * floor(x / q) (q > 0).
double quantize(double x, double q, Quantization mode);

/// True body rate over time.
enum class MotionKind { kStatic, kConstant, kSinusoid, kSeries };

struct Motion {
  MotionKind kind = MotionKind::kStatic;
  Eigen::Vector3d rate_dps = Eigen::Vector3d::Zero();  ///< kConstant
  /// kSinusoid: angle amplitude A per body axis [deg]; angle A sin(2 pi f t + phase), so
  /// rate = 2 pi f A cos(2 pi f t + phase) [deg/s]. The thesis used A = 30 deg.
  Eigen::Vector3d amplitude_deg = Eigen::Vector3d::Zero();
  double frequency_hz = 0.1;
  double phase_deg = 0.0;
  /// kSeries: one body rate per epoch at the simulation rate [deg/s] (the studies layer
  /// reads CSV files into this); a run may not be longer than the series.
  std::vector<Eigen::Vector3d> series_dps;

  /// Body rate at time t = epoch / rate_hz.
  Eigen::Vector3d rate_at(std::int64_t epoch, double rate_hz) const;
  void validate(std::int64_t epochs) const;
};

}  // namespace gyroarray::sim
