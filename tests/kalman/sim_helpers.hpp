#pragma once
// Test-only helpers: standard arrays, a truth simulator driven by std::mt19937_64 and
// std::normal_distribution, and an overlapping Allan-variance estimator. Their bodies are
// in sim_helpers.cpp, compiled once for the seven test files that use them (inline here
// they cost each of those files about 3.5 s of compilation: the eigen solver, the LLT and
// the expressions instantiated again in every one).

#include <Eigen/Core>
#include <cstdint>
#include <random>
#include <vector>

#include <gyroarray/kalman/model.hpp>
#include <gyroarray/kalman/steady_state.hpp>

namespace gyroarray::kalman::testing {

/// Six single-axis gyros on the face normals of a dodecahedron (one per antipodal pair):
/// H^T H = 2 I (tight frame, REFERENCE.md section 2).
Eigen::MatrixXd dodecahedron_H();

Eigen::MatrixXd diag_R(const Eigen::VectorXd& sigma_dps);

/// Dense SPD covariance with correlation rho^|i-j| (Kac-Murdock-Szego).
Eigen::MatrixXd kms_R(const Eigen::VectorXd& sigma_dps, double rho);

/// Symmetric square root of a PSD matrix (negative round-off eigenvalues clamped).
Eigen::MatrixXd psd_sqrt(const Eigen::MatrixXd& S);

/// Draw N(0, S) with a given square root.
Eigen::VectorXd draw(const Eigen::MatrixXd& S_sqrt, std::mt19937_64& rng);

/// Simulates the truth of an ArrayModel: full state x (rate part overwritten by the given
/// deterministic rate unless truth.rate_process), measurements m = H w + C_bias x + v.
class TruthSim {
 public:
  TruthSim(const ArrayModel& model, const TruthNoise& truth, std::uint64_t seed,
           const Eigen::VectorXd& x0 = Eigen::VectorXd());

  /// Next sample (the first call does not propagate). w_dps is used as the true rate
  /// unless truth.rate_process (then the model's rate state is the truth).
  const Eigen::VectorXd& measure(const Eigen::VectorXd& w_dps);
  const Eigen::VectorXd& x() const { return x_; }
  const Eigen::VectorXd& true_rate() const { return w_; }
  /// What the fused rate estimates: w + common-mode term.
  Eigen::VectorXd reference() const;
  std::mt19937_64& rng() { return rng_; }

 private:
  const ArrayModel& model_;
  TruthNoise truth_;
  std::mt19937_64 rng_;
  Eigen::VectorXd x_, w_, m_;
  Eigen::MatrixXd Q_sqrt_, R_sqrt_;
  bool started_ = false;
};

/// Overlapping Allan variance estimate at cluster size m (IEEE Std 952 / Riley, NIST
/// SP 1065, eq. 11): 1/(2 m^2 (N - 2m + 1)) sum_k (X_{k+2m} - 2 X_{k+m} + X_k)^2 with X the
/// running sum of y (long double accumulation).
double overlapping_avar(const std::vector<double>& y, std::int64_t m);

}  // namespace gyroarray::kalman::testing
