#include <gyroarray/kalman/steady_state.hpp>

#include <Eigen/LU>
#include <cmath>
#include <sstream>

#include <gyroarray/core/errors.hpp>
#include <gyroarray/core/units.hpp>

#include "detail/closed_loop.hpp"
#include "detail/linalg.hpp"

namespace gyroarray::kalman {

void SteadyStateOptions::validate() const {
  dare.validate();
  if (grid_points < 16 || grid_points > 10000000)
    throw InvalidInput("SteadyStateOptions.grid_points: expected 16..1e7");
  if (!(grid_min_fraction > 0.0 && grid_min_fraction < 0.1))
    throw InvalidInput("SteadyStateOptions.grid_min_fraction: expected a value in (0, 0.1)");
}

namespace detail {

ClosedLoop closed_loop(const ArrayModel& model, const DareSummary& dare) {
  const ReducedModel& f = model.filter;
  const Eigen::Index no = f.A.rows();
  ClosedLoop cl;
  const Eigen::MatrixXd IKC = Eigen::MatrixXd::Identity(no, no) - dare.K * f.C;
  cl.M = IKC * f.A;
  cl.IKC_Po = IKC * model.reduction.P_o;
  cl.KG = dare.K * f.Gamma;
  cl.E = f.E_rate;
  cl.D = f.D_rate;
  cl.L = model.reduction.L;
  cl.G_cm = model.reduction.G_cm;
  return cl;
}

Eigen::MatrixXd truth_process_noise(const ArrayModel& model, bool rate, bool bias_rw,
                                    bool bias_gm) {
  const int nx = model.layout.n_states;
  Eigen::VectorXd keep(nx);
  for (int s = 0; s < nx; ++s) {
    const StateKind k = model.layout.kind[static_cast<std::size_t>(s)];
    const bool on = (k == StateKind::kRate || k == StateKind::kAcceleration)
                        ? rate
                        : (k == StateKind::kBiasRandomWalk ? bias_rw : bias_gm);
    keep(s) = on ? 1.0 : 0.0;
  }
  return keep.asDiagonal() * model.Qd * keep.asDiagonal();
}

StationaryError stationary_error(const ArrayModel& model, const ClosedLoop& cl,
                                 const Eigen::MatrixXd& Qt, const Eigen::MatrixXd& Rt) {
  StationaryError se;
  const Eigen::MatrixXd& P_o = model.reduction.P_o;
  const Eigen::Index no = cl.M.rows();
  const Eigen::MatrixXd drive = cl.IKC_Po * Qt * cl.IKC_Po.transpose() +
                                cl.KG * Rt * cl.KG.transpose();
  se.post = solve_stein(cl.M, drive, &se.ok);
  symmetrize(se.post);
  se.prior = model.filter.A * se.post * model.filter.A.transpose() + P_o * Qt * P_o.transpose();
  symmetrize(se.prior);
  const Eigen::MatrixXd ev = cl.E * cl.KG * Rt * cl.D.transpose();  // cov(E e, D v)
  se.rate_cov = cl.E * se.post * cl.E.transpose() + ev + ev.transpose() +
                cl.D * Rt * cl.D.transpose();
  symmetrize(se.rate_cov);
  se.S0 = se.post * cl.E.transpose() + cl.KG * Rt * cl.D.transpose();
  const Eigen::Index nu = cl.L.rows();
  if (nu > 0 && no > 0) {
    const Eigen::MatrixXd rhs = -cl.IKC_Po * Qt * cl.L.transpose();
    se.cross = (Eigen::MatrixXd::Identity(no, no) - cl.M).partialPivLu().solve(rhs);
  } else {
    se.cross = Eigen::MatrixXd::Zero(no, nu);
  }
  return se;
}

}  // namespace detail

namespace {

Eigen::MatrixXcd response_at(const ArrayModel& model, const detail::ClosedLoop& cl,
                             const Eigen::MatrixXd& KGH, double theta) {
  const Eigen::Index no = cl.M.rows();
  const Eigen::MatrixXcd DH = (cl.D * model.H).cast<std::complex<double>>();
  if (no == 0) return DH;
  const std::complex<double> zinv = std::polar(1.0, -theta);
  const Eigen::MatrixXcd Mi = Eigen::MatrixXcd::Identity(no, no) - zinv * cl.M.cast<std::complex<double>>();
  const Eigen::MatrixXcd X = Mi.partialPivLu().solve(KGH.cast<std::complex<double>>());
  return cl.E.cast<std::complex<double>>() * X + DH;
}

}  // namespace

SteadyState analyze_steady_state(const ArrayModel& model, const SteadyStateOptions& options) {
  options.validate();
  SteadyState ss;
  ss.model = model;
  ss.options = options;
  const ReducedModel& f = model.filter;
  ss.dare = solve_dare(f.A, f.C, f.Q, f.R, options.dare);
  ss.valid = ss.dare.ok();
  ss.message = ss.dare.message;
  if (!ss.valid) return ss;

  const int d = model.layout.n_axes;
  const double dt = model.dt_s;
  const detail::ClosedLoop cl = detail::closed_loop(model, ss.dare);
  ss.M = cl.M;

  // Truth as requested.
  const TruthNoise& t = options.truth;
  const Eigen::MatrixXd Qt =
      detail::truth_process_noise(model, t.rate_process, t.bias_random_walk, t.bias_gauss_markov);
  const Eigen::MatrixXd Rt = t.measurement ? model.R_dps2 : Eigen::MatrixXd::Zero(model.R_dps2.rows(), model.R_dps2.cols());
  const detail::StationaryError se = detail::stationary_error(model, cl, Qt, Rt);
  if (!se.ok) {
    ss.valid = false;
    ss.message += "; the Stein equation of the closed loop did not converge";
    return ss;
  }
  ss.error_cov_post = se.post;
  ss.error_cov_prior = se.prior;
  ss.rate_error_cov_dps2 = se.rate_cov;
  ss.sigma_rate_dps = se.rate_cov.diagonal().cwiseMax(0.0).cwiseSqrt();
  // Without states in the cross term (an inner dimension 0) the product is zero; Eigen's
  // lazy product would otherwise index into an empty matrix (UBSan: offset to null).
  ss.cross_common_mode_dps2 = se.cross.size() == 0 || cl.E.cols() == 0 || cl.G_cm.cols() == 0
                                  ? Eigen::VectorXd::Zero(cl.E.rows())
                                  : Eigen::VectorXd(2.0 * (cl.E * se.cross * cl.G_cm.transpose()).diagonal());
  const Eigen::MatrixXd drift = cl.G_cm * cl.L * Qt * cl.L.transpose() * cl.G_cm.transpose() / dt;
  ss.common_mode_drift_dps2_per_s = drift.diagonal();
  ss.common_mode_k_dps_per_rt_s = drift.diagonal().cwiseMax(0.0).cwiseSqrt();

  // Truth = model: the filter's own claim.
  const detail::StationaryError sm = detail::stationary_error(
      model, cl, detail::truth_process_noise(model, true, true, true), model.R_dps2);
  ss.sigma_rate_model_dps = sm.rate_cov.diagonal().cwiseMax(0.0).cwiseSqrt();

  // White-noise density at DC (Parseval: the low-frequency two-sided PSD per sample is
  // T_v(1) R T_v(1)^T, so AVAR -> dt T R T^T / tau).
  const Eigen::Index no = cl.M.rows();
  Eigen::MatrixXd Tv = cl.D;
  if (no > 0 && cl.KG.cols() > 0)
    Tv += cl.E * (Eigen::MatrixXd::Identity(no, no) - cl.M).partialPivLu().solve(cl.KG);
  ss.dc_gain_noise = Tv;
  ss.white_density_dps_rt_hz =
      (dt * (Tv * model.R_dps2 * Tv.transpose()).diagonal()).cwiseMax(0.0).cwiseSqrt();
  const Eigen::MatrixXd& F = model.fusion_wls;
  ss.wls_white_density_dps_rt_hz =
      (dt * (F * model.R_dps2 * F.transpose()).diagonal()).cwiseMax(0.0).cwiseSqrt();
  ss.apparent_density_dps_rt_hz = ss.sigma_rate_dps * std::sqrt(dt);

  // Bandwidth per axis.
  const double fs = 1.0 / dt;
  const double nyq = 0.5 * fs;
  const Eigen::MatrixXd KGH = cl.KG * model.H;
  const Eigen::MatrixXcd G0 = response_at(model, cl, KGH, 0.0);
  const int N = options.grid_points;
  std::vector<double> grid(static_cast<std::size_t>(N));
  const double f_lo = options.grid_min_fraction * fs;
  for (int k = 0; k < N; ++k)
    grid[static_cast<std::size_t>(k)] = f_lo * std::pow(nyq / f_lo, static_cast<double>(k) / (N - 1));
  std::vector<Eigen::MatrixXcd> Gg(static_cast<std::size_t>(N));
  for (int k = 0; k < N; ++k)
    Gg[static_cast<std::size_t>(k)] =
        response_at(model, cl, KGH, 2.0 * kPi * grid[static_cast<std::size_t>(k)] * dt);
  ss.bandwidth.resize(static_cast<std::size_t>(d));
  for (int i = 0; i < d; ++i) {
    RateBandwidth& bw = ss.bandwidth[static_cast<std::size_t>(i)];
    bw.dc_gain = std::abs(G0(i, i));
    const double half = 0.5 * bw.dc_gain * bw.dc_gain;
    auto g2 = [&](double fr) {
      return std::norm(response_at(model, cl, KGH, 2.0 * kPi * fr * dt)(i, i));
    };
    bw.peak_gain = bw.dc_gain;
    bw.f_peak_hz = 0.0;
    double prev_f = 0.0;
    bw.f_3db_found = false;
    bw.f_3db_hz = nyq;
    for (int k = 0; k < N; ++k) {
      const double fk = grid[static_cast<std::size_t>(k)];
      const double gk = std::abs(Gg[static_cast<std::size_t>(k)](i, i));
      if (gk > bw.peak_gain) { bw.peak_gain = gk; bw.f_peak_hz = fk; }
      if (!bw.f_3db_found && gk * gk <= half) {
        // Bisection on |G|^2 - half between the last grid point above and this one.
        double lo = prev_f, hi = fk;
        for (int it = 0; it < 200 && hi - lo > 1e-15 * hi; ++it) {
          const double mid = 0.5 * (lo + hi);
          if (g2(mid) > half) lo = mid; else hi = mid;
        }
        bw.f_3db_hz = 0.5 * (lo + hi);
        bw.f_3db_found = true;
      }
      prev_f = fk;
    }
    // Noise-equivalent bandwidth through Parseval and a Stein equation.
    const double g0 = (cl.D * model.H)(i, i) + (no > 0 ? (cl.E * KGH)(i, i) : 0.0);
    double sum_g2 = g0 * g0;
    if (no > 0) {
      const Eigen::VectorXd b = KGH.col(i);
      bool ok = true;
      const Eigen::MatrixXd Wb = detail::solve_stein(cl.M, b * b.transpose(), &ok);
      const Eigen::RowVectorXd eM = cl.E.row(i) * cl.M;
      sum_g2 += eM * Wb * eM.transpose();
    }
    bw.noise_bandwidth_hz = nyq * sum_g2 / (bw.dc_gain * bw.dc_gain);
  }
  return ss;
}

Eigen::MatrixXcd rate_frequency_response(const SteadyState& ss, double f_hz) {
  if (!ss.valid) throw InvalidInput("rate_frequency_response: steady state is not valid");
  const double nyq = 0.5 / ss.model.dt_s;
  if (!(f_hz >= 0.0 && f_hz <= nyq * (1.0 + 1e-12)))
    throw InvalidInput("rate_frequency_response: f_hz must lie in [0, fs/2]");
  const detail::ClosedLoop cl = detail::closed_loop(ss.model, ss.dare);
  return response_at(ss.model, cl, cl.KG * ss.model.H, 2.0 * kPi * f_hz * ss.model.dt_s);
}

SineResponse sine_response(const SteadyState& ss, int axis, double amplitude_dps, double f_hz) {
  if (axis < 0 || axis >= ss.model.layout.n_axes)
    throw InvalidInput("sine_response: axis must be in [0, n_axes)");
  if (!(std::isfinite(amplitude_dps) && amplitude_dps >= 0.0))
    throw InvalidInput("sine_response: amplitude_dps must be finite and >= 0");
  if (!(f_hz > 0.0)) throw InvalidInput("sine_response: f_hz must be > 0");
  const Eigen::MatrixXcd G = rate_frequency_response(ss, f_hz);
  SineResponse r;
  r.response = G.col(axis);
  const std::complex<double> gii = G(axis, axis);
  r.amplitude_ratio = std::abs(gii);
  r.phase_rad = std::arg(gii);
  r.lag_s = -r.phase_rad / (2.0 * kPi * f_hz);
  Eigen::VectorXcd err = r.response;
  err(axis) -= 1.0;
  r.tracking_rms_dps = amplitude_dps * err.cwiseAbs() / std::sqrt(2.0);
  r.tracking_rms_total_dps = amplitude_dps * err.norm() / std::sqrt(2.0);
  r.total_rms_dps =
      (r.tracking_rms_dps.cwiseAbs2() + ss.sigma_rate_dps.cwiseAbs2()).cwiseSqrt();
  return r;
}

std::vector<Eigen::MatrixXd> rate_error_autocovariances(const SteadyState& ss, int max_lag) {
  if (!ss.valid) throw InvalidInput("rate_error_autocovariances: steady state is not valid");
  if (max_lag < 0) throw InvalidInput("rate_error_autocovariances: max_lag must be >= 0");
  const detail::ClosedLoop cl = detail::closed_loop(ss.model, ss.dare);
  const TruthNoise& t = ss.options.truth;
  const Eigen::MatrixXd Qt = detail::truth_process_noise(ss.model, t.rate_process,
                                                         t.bias_random_walk, t.bias_gauss_markov);
  const Eigen::MatrixXd Rt = t.measurement ? ss.model.R_dps2
                                           : Eigen::MatrixXd::Zero(ss.model.R_dps2.rows(), ss.model.R_dps2.cols());
  const detail::StationaryError se = detail::stationary_error(ss.model, cl, Qt, Rt);
  std::vector<Eigen::MatrixXd> r(static_cast<std::size_t>(max_lag) + 1);
  r[0] = se.rate_cov;
  Eigen::MatrixXd T = se.S0;  // M^l S0
  for (int l = 1; l <= max_lag; ++l) {
    const Eigen::MatrixXd Tn = cl.M * T;
    T = Tn;
    r[static_cast<std::size_t>(l)] = cl.E * T;
  }
  return r;
}

}  // namespace gyroarray::kalman
