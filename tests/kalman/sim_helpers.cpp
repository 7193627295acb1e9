// Bodies of the test helpers declared in sim_helpers.hpp.

#include "kalman/sim_helpers.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>

namespace gyroarray::kalman::testing {

Eigen::MatrixXd dodecahedron_H() {
  const double phi = (1.0 + std::sqrt(5.0)) / 2.0;
  Eigen::MatrixXd H(6, 3);
  H << 0, 1, phi, 0, -1, phi, 1, phi, 0, -1, phi, 0, phi, 0, 1, -phi, 0, 1;
  H.rowwise().normalize();
  return H;
}

Eigen::MatrixXd diag_R(const Eigen::VectorXd& sigma_dps) {
  return sigma_dps.cwiseAbs2().asDiagonal();
}

Eigen::MatrixXd kms_R(const Eigen::VectorXd& sigma_dps, double rho) {
  const Eigen::Index n = sigma_dps.size();
  Eigen::MatrixXd R(n, n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j)
      R(i, j) = sigma_dps(i) * sigma_dps(j) * std::pow(rho, std::abs(static_cast<double>(i - j)));
  return R;
}

Eigen::MatrixXd psd_sqrt(const Eigen::MatrixXd& S) {
  if (S.rows() == 0) return S;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(S);
  return es.eigenvectors() * es.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal() *
         es.eigenvectors().transpose();
}

Eigen::VectorXd draw(const Eigen::MatrixXd& S_sqrt, std::mt19937_64& rng) {
  std::normal_distribution<double> nd(0.0, 1.0);
  Eigen::VectorXd u(S_sqrt.cols());
  for (Eigen::Index i = 0; i < u.size(); ++i) u(i) = nd(rng);
  return S_sqrt * u;
}

TruthSim::TruthSim(const ArrayModel& model, const TruthNoise& truth, std::uint64_t seed,
                   const Eigen::VectorXd& x0)
    : model_(model), truth_(truth), rng_(seed) {
  const int nx = model.layout.n_states;
  x_ = x0.size() == nx ? x0 : Eigen::VectorXd::Zero(nx);
  Eigen::VectorXd keep(nx);
  for (int s = 0; s < nx; ++s) {
    const StateKind k = model.layout.kind[static_cast<std::size_t>(s)];
    const bool on = (k == StateKind::kRate || k == StateKind::kAcceleration)
                        ? truth.rate_process
                        : (k == StateKind::kBiasRandomWalk ? truth.bias_random_walk
                                                           : truth.bias_gauss_markov);
    keep(s) = on ? 1.0 : 0.0;
  }
  Q_sqrt_ = psd_sqrt(keep.asDiagonal() * model.Qd * keep.asDiagonal());
  R_sqrt_ = truth.measurement ? Eigen::MatrixXd(model.R_dps2.llt().matrixL())
                              : Eigen::MatrixXd::Zero(model.R_dps2.rows(), model.R_dps2.cols());
  w_ = Eigen::VectorXd::Zero(model.layout.n_axes);
}

const Eigen::VectorXd& TruthSim::measure(const Eigen::VectorXd& w_dps) {
  if (started_) x_ = model_.Phi * x_ + draw(Q_sqrt_, rng_);
  started_ = true;
  const int r0 = model_.layout.rate_offset;
  if (truth_.rate_process && r0 >= 0) {
    w_ = x_.segment(r0, model_.layout.n_axes);
  } else {
    w_ = w_dps;
    if (r0 >= 0) x_.segment(r0, model_.layout.n_axes) = w_dps;
    if (model_.layout.acc_offset >= 0)
      x_.segment(model_.layout.acc_offset, model_.layout.n_axes).setZero();
  }
  m_ = model_.H * w_ + model_.C_bias * x_ + draw(R_sqrt_, rng_);
  return m_;
}

Eigen::VectorXd TruthSim::reference() const { return w_ + common_mode_dps(model_, x_); }

double overlapping_avar(const std::vector<double>& y, std::int64_t m) {
  const std::int64_t N = static_cast<std::int64_t>(y.size());
  std::vector<long double> X(static_cast<std::size_t>(N) + 1, 0.0L);
  for (std::int64_t k = 0; k < N; ++k)
    X[static_cast<std::size_t>(k) + 1] = X[static_cast<std::size_t>(k)] + y[static_cast<std::size_t>(k)];
  long double acc = 0.0L;
  const std::int64_t terms = N - 2 * m + 1;
  for (std::int64_t k = 0; k < terms; ++k) {
    const long double dlt = X[static_cast<std::size_t>(k + 2 * m)] -
                            2.0L * X[static_cast<std::size_t>(k + m)] + X[static_cast<std::size_t>(k)];
    acc += dlt * dlt;
  }
  return static_cast<double>(acc / (2.0L * m * m * terms));
}

}  // namespace gyroarray::kalman::testing
