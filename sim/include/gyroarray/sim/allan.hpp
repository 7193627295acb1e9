#pragma once
// Allan-type deviations of a rate series and the IEEE Std 952 noise-term fit
// (REFERENCE.md section 7). Conventions (docs/sim.md):
// - input: rate samples y_i [deg/s] at tau0 = 1/rate_hz; the integrated angle is
//   x_k = tau0 sum_{i<k} (y_i - mean y) [deg], k = 0..n, formed with Neumaier-compensated
//   summation (the mean removal leaves every Allan-type variance unchanged);
// - overlapping AVAR(tau = m tau0) = sum_{k=0}^{n-2m} (x_{k+2m} - 2x_{k+m} + x_k)^2 /
//   (2 tau^2 (n - 2m + 1));  non-overlapping: the same at k = 0, m, 2m, ...;
//   modified: MVAR = sum_{j=0}^{n-3m+1-1} (sum_{i=j}^{j+m-1} (x_{i+2m} - 2x_{i+m} + x_i))^2 /
//   (2 m^2 tau^2 (n - 3m + 1)); overlapping Hadamard: HVAR = sum_{k=0}^{n-3m}
//   (x_{k+3m} - 3x_{k+2m} + 3x_{k+m} - x_k)^2 / (6 tau^2 (n - 3m + 1));
// - confidence intervals: chi-square with the equivalent degrees of freedom for white
//   rate noise (white FM in time-frequency terms), computed exactly from the
//   estimator's filter: edf = 2 E[V]^2 / Var[V] for the sum V of squared, correlated
//   Gaussian terms (exact for m <= 128, filter shape rescaled beyond). Other noise types
//   have other edf; the intervals are then approximate.

#include <Eigen/Core>
#include <array>
#include <optional>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace gyroarray::sim {

enum class AllanEstimator { kOverlapping, kNonOverlapping, kModified, kHadamard };

std::string to_string(AllanEstimator estimator);

struct AllanOptions {
  AllanEstimator estimator = AllanEstimator::kOverlapping;
  /// Averaging times [s]; each is rounded to the nearest m tau0 (m >= 1). Empty: every
  /// octave m = 1, 2, 4, ... that leaves at least one term.
  std::vector<double> tau_s;
  double confidence = 0.683;  ///< two-sided confidence of the interval (1 sigma)
  void validate() const;      ///< throws InvalidInput naming the field
};

struct AllanPoint {
  double tau_s = 0.0;       ///< m tau0 [s]
  std::int64_t m = 1;       ///< averaging factor
  double variance = 0.0;    ///< [(deg/s)^2]
  double deviation = 0.0;   ///< sqrt(variance) [deg/s]
  std::int64_t terms = 0;   ///< number of squared differences summed
  double edf = 0.0;         ///< equivalent degrees of freedom (white rate noise)
  double deviation_low = 0.0, deviation_high = 0.0;  ///< confidence interval [deg/s]
};

struct AllanResult {
  AllanEstimator estimator = AllanEstimator::kOverlapping;
  double rate_hz = 1.0;
  std::int64_t samples = 0;
  double confidence = 0.683;
  /// Independent series of `samples` samples each whose AVAR was averaged into `points`
  /// (1: one series). The noise fit divides the points' covariance by it (their edf,
  /// given per point, is then that of the average).
  std::int64_t series = 1;
  std::vector<AllanPoint> points;
};

/// Allan-type deviation of n rate samples [deg/s] at rate_hz [Hz]. Throws InvalidInput
/// on n < 3, a non-finite sample, or a tau outside [tau0, the longest possible].
AllanResult allan_deviation(const double* rate_dps, std::size_t n, double rate_hz,
                            const AllanOptions& options = {});
AllanResult allan_deviation(const std::vector<double>& rate_dps, double rate_hz,
                            const AllanOptions& options = {});
/// The same, consuming the samples: when the vector has room for one more value (the
/// readers of io/ reserve it) the integrated angle is formed over the samples themselves,
/// without a second array of n doubles. The result is the same to the last bit.
AllanResult allan_deviation(std::vector<double>&& rate_dps, double rate_hz,
                            const AllanOptions& options = {});

/// The integrated angle x_k (k = 0..n) used above [deg], mean removed, compensated sum.
std::vector<double> integrated_angle(const double* rate_dps, std::size_t n, double rate_hz);

/// Equivalent degrees of freedom of an estimator at factor m with `terms` terms, for
/// white rate noise (see the file comment).
double allan_edf_white(AllanEstimator estimator, std::int64_t m, std::int64_t terms);

/// IEEE Std 952 five-term model, REFERENCE.md section 7:
/// AVAR(tau) = 3 Q^2/tau^2 + N^2/tau + (2 ln 2/pi) B^2 + K^2 tau/3 + R^2 tau^2/2.
struct NoiseTerms {
  double Q_deg = 0.0;            ///< quantization noise [deg] (= [deg/s * s])
  double N_deg_rt_s = 0.0;       ///< angle random walk [deg/sqrt(s)]
  double B_dps = 0.0;            ///< bias instability [deg/s] (minimum ADEV = 0.6643 B)
  double K_dps_rt_s = 0.0;       ///< rate random walk [deg/s/sqrt(s)]
  double R_dps_per_s = 0.0;      ///< rate ramp [deg/s^2]
  // The same in the units of gyro data sheets.
  double N_deg_rt_h() const { return N_deg_rt_s * 60.0; }       ///< deg/sqrt(h)
  double B_deg_per_h() const { return B_dps * 3600.0; }         ///< deg/h
  double K_deg_per_h_rt_h() const { return K_dps_rt_s * 216000.0; }  ///< deg/h/sqrt(h)
  double R_deg_per_h2() const { return R_dps_per_s * 12960000.0; }   ///< deg/h^2
};

/// AVAR of the five-term model at tau [s].
double model_avar(const NoiseTerms& terms, double tau_s);

/// The five IEEE-952 terms, in the order of NoiseTerms.
enum class NoiseTerm { kQ = 0, kN = 1, kB = 2, kK = 3, kR = 4 };
std::string to_string(NoiseTerm term);  ///< "Q", "N", "B", "K", "R"

/// One term of a fit: identified by the data or not. A term that is not identified has
/// no value (the fields below are NaN): it is reported as "not identified".
struct TermEstimate {
  bool identified = false;
  double value = 0.0;             ///< in the unit of NoiseTerms (deg, deg/sqrt(s), ...)
  double low = 0.0, high = 0.0;   ///< 95 % interval from the Fisher information
  double tau_min_s = 0.0, tau_max_s = 0.0;  ///< the taus where this term is at least
                                            ///< half of the fitted AVAR (what it rests on)
  /// Increase of the generalised chi-square when the term is dropped (identified terms)
  /// or its decrease when it is added (others): its evidence, against
  /// NoiseFit::threshold.
  double delta_deviance = 0.0;
};

struct NoiseFit {
  /// The fitted values (0 for terms not identified), for drawing the model curve: report
  /// terms through `estimate` / `identified()`.
  NoiseTerms terms;
  std::array<TermEstimate, 5> estimate{};  ///< Q, N, B, K, R
  std::optional<double> identified(NoiseTerm term) const;
  // Fit quality: the generalised chi-square r^T Sigma^-1 r of the chosen model's
  // residuals (Sigma: the covariance of the AVAR points), its degrees of freedom and
  // p-value.
  double deviance = 0.0;
  int points = 0;
  int dof = 0;
  double p_value = 1.0;
  bool adequate = true;           ///< p_value >= 1e-3: the five-term model fits; otherwise
                                  ///< the evidence and intervals are scaled by the misfit
  std::string quality;            ///< one line in words
  double threshold = 10.83;       ///< deviance increase a term must bring (chi2_1, 0.1 %)
  std::string method = "maximum likelihood of the AVAR points as scaled chi-square variables "
                       "(edf from the fitted white and random-walk rate noise); every subset "
                       "of terms scored by the generalised chi-square of its residuals under "
                       "the covariance of the correlated octave points, plus the chi-square(1) "
                       "99.9 % point per term; intervals from the sandwich covariance";
};

/// Covariance matrix of overlapping AVAR estimates at factors m_i with T_i terms each,
/// for white rate noise N^2 plus a rate random walk K^2 sampled every tau0:
/// Cov(V_a, V_b) = 2 sum_{k,l} Cov(d^a_k, d^b_l)^2 / (4 tau_a^2 tau_b^2 T_a T_b) for the
/// second differences d (exact sums while m_a + m_b <= 256, the continuous limit
/// beyond). The diagonal is 2 AVAR_i^2 / edf_i with allan_edf_mixture.
Eigen::MatrixXd allan_covariance_mixture(const std::vector<std::int64_t>& m,
                                         const std::vector<std::int64_t>& terms, double tau0_s,
                                         double N2, double K2);

/// The value of `term` [unit of NoiseTerms] when identified, else NaN (for tables and
/// files that show a not-identified term as "not identified" / empty, never as 0).
double term_or_nan(const NoiseFit& fit, NoiseTerm term);

/// Fits the five terms to an overlapping or non-overlapping Allan result (the basis
/// functions differ for modified and Hadamard variances; those throw InvalidInput) and
/// keeps only the terms the data identify (docs/sim.md section 5).
NoiseFit fit_noise_terms(const AllanResult& allan);

/// Equivalent degrees of freedom of an overlapping or non-overlapping AVAR point for a
/// mixture of white rate noise (N^2 [deg^2/s]) and rate random walk (K^2 [deg^2/s^3]),
/// sampled every tau0: exact for m <= 128, the continuous-time limit beyond.
double allan_edf_mixture(AllanEstimator estimator, std::int64_t m, std::int64_t terms, double tau0_s,
                         double N2, double K2);

/// Exact AVAR at factor m of a stationary discrete first-order Gauss-Markov sequence
/// with variance sigma^2 and phi = exp(-tau0/tau_c), sampled every tau0.
double gauss_markov_avar(double sigma_dps, double tau_c_s, double tau0_s, std::int64_t m);

}  // namespace gyroarray::sim
