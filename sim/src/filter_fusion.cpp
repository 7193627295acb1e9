#include <gyroarray/sim/filter_fusion.hpp>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>

#include <gyroarray/core/distributions.hpp>
#include <gyroarray/core/errors.hpp>
#include <gyroarray/core/format.hpp>
#include <gyroarray/core/units.hpp>
#include <gyroarray/kalman/allan.hpp>
#include <gyroarray/kalman/filter.hpp>
#include <gyroarray/kalman/model.hpp>
#include <gyroarray/kalman/steady_state.hpp>
#include <gyroarray/sim/bias_removal.hpp>

#include "detail/between_trial.hpp"
#include "detail/fusion_engine.hpp"

namespace gyroarray::sim {

using Mat = Eigen::MatrixXd;
using Vec = Eigen::VectorXd;
using LD = long double;

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kBiasInstabilityFactor = 0.6643;  // minimum ADEV = 0.6643 B (IEEE Std 952)
constexpr double kDevConfidence = 0.683;

Vec nan_vec(int d) { return Vec::Constant(d, kNaN); }
}  // namespace

// --------------------------------------------------------------------------- options

std::string to_string(FilterRateModel m) {
  switch (m) {
    case FilterRateModel::kRandomWalk: return "random-walk";
    case FilterRateModel::kSecondOrder: return "second-order";
    case FilterRateModel::kUnconstrained: return "unconstrained";
  }
  return "?";
}

std::string to_string(FilterBiasModel m) {
  return m == FilterBiasModel::kFromNoise ? "from-noise" : "none";
}

std::string to_string(FilterGain g) {
  return g == FilterGain::kSteadyState ? "steady-state" : "time-varying";
}

std::optional<FilterRateModel> filter_rate_model_from_string(const std::string& text) {
  for (FilterRateModel m : {FilterRateModel::kRandomWalk, FilterRateModel::kSecondOrder, FilterRateModel::kUnconstrained})
    if (text == to_string(m)) return m;
  return std::nullopt;
}

std::optional<FilterBiasModel> filter_bias_model_from_string(const std::string& text) {
  for (FilterBiasModel m : {FilterBiasModel::kFromNoise, FilterBiasModel::kNone})
    if (text == to_string(m)) return m;
  return std::nullopt;
}

std::optional<FilterGain> filter_gain_from_string(const std::string& text) {
  for (FilterGain g : {FilterGain::kSteadyState, FilterGain::kTimeVarying})
    if (text == to_string(g)) return g;
  return std::nullopt;
}

void FilterFusionOptions::validate() const {
  auto bad = [](const std::string& m) { throw InvalidInput(m); };
  if (rate_model == FilterRateModel::kRandomWalk &&
      !(q_rate_dps2_per_s > 0.0 && std::isfinite(q_rate_dps2_per_s)))
    bad("fusion.q_rate_dps2_per_s: expected > 0 (deg/s)^2/s for a random-walk rate model (0 would "
        "freeze the rate; use rate_model: unconstrained for no prior between samples)");
  if (rate_model == FilterRateModel::kSecondOrder) {
    if (!(q_acc_dpss2_per_s > 0.0 && std::isfinite(q_acc_dpss2_per_s)))
      bad("fusion.q_acc_dpss2_per_s: expected > 0 (deg/s^2)^2/s for a second-order rate model");
    if (!(q_rate_dps2_per_s >= 0.0 && std::isfinite(q_rate_dps2_per_s)))
      bad("fusion.q_rate_dps2_per_s: expected >= 0 (deg/s)^2/s");
  }
}

std::string FilterFusionOptions::describe() const {
  std::string s;
  switch (rate_model) {
    case FilterRateModel::kRandomWalk:
      s = "random-walk rate (q_rate " + core::format_g(q_rate_dps2_per_s) + " (deg/s)^2/s)";
      break;
    case FilterRateModel::kSecondOrder:
      s = "second-order rate (q_acc " + core::format_g(q_acc_dpss2_per_s) + " (deg/s^2)^2/s" +
          (q_rate_dps2_per_s > 0.0 ? ", q_rate " + core::format_g(q_rate_dps2_per_s) + " (deg/s)^2/s" : "") + ")";
      break;
    case FilterRateModel::kUnconstrained:
      s = "unconstrained rate (per-sample WLS limit)";
      break;
  }
  s += bias_model == FilterBiasModel::kFromNoise ? ", bias states from the noise terms"
                                                 : ", no bias states";
  s += gain == FilterGain::kSteadyState ? ", steady-state gain" : ", time-varying gain";
  return s;
}

// -------------------------------------------------------------------- trial statistics

void PathTrialValues::append(const PathTrialValues& o) {
  mean.insert(mean.end(), o.mean.begin(), o.mean.end());
  var.insert(var.end(), o.var.begin(), o.var.end());
  lag.insert(lag.end(), o.lag.begin(), o.lag.end());
  sine_c.insert(sine_c.end(), o.sine_c.begin(), o.sine_c.end());
  sine_s.insert(sine_s.end(), o.sine_s.begin(), o.sine_s.end());
  avar.insert(avar.end(), o.avar.begin(), o.avar.end());
}

void FusionTrialStats::merge(const FusionTrialStats& o) {
  if (filter_fused.empty()) {
    filter_fused = o.filter_fused;
    filter_angle_end = o.filter_angle_end;
  } else {
    for (std::size_t i = 0; i < filter_fused.size() && i < o.filter_fused.size(); ++i)
      filter_fused[i].merge(o.filter_fused[i]);
    for (std::size_t i = 0; i < filter_angle_end.size() && i < o.filter_angle_end.size(); ++i)
      filter_angle_end[i].merge(o.filter_angle_end[i]);
  }
  wls.append(o.wls);
  filter.append(o.filter);
  single.append(o.single);
}

bool FusionTrialStats::empty() const {
  return filter_fused.empty() && wls.lag.empty() && wls.avar.empty() && single.avar.empty() &&
         filter.mean.empty();
}

namespace detail {
namespace {

// ------------------------------------------------------------ prediction helpers

// Sums for s_j = F s_{j-1} + g_j (Cov g = Q), Cov(s_{-1}) = S0: a segment of length len
// holds F^len, T1(len; S0), T1(len; Q) and T2(len; Q) with
// T1(n; X) = sum_{i<n} F^i X F^iT, T2(n; X) = sum_{i<n} (n - i) F^i X F^iT.
struct Seg {
  std::int64_t len = 0;
  Mat Fp, T1S, T1Q, T2Q;
};

Seg seg_empty(Eigen::Index ns) {
  Seg s;
  s.Fp = Mat::Identity(ns, ns);
  s.T1S = s.T1Q = s.T2Q = Mat::Zero(ns, ns);
  return s;
}

// [0, a) of x followed by [a, a + b) of y (x.len = a, y.len = b).
Seg seg_combine(const Seg& x, const Seg& y, bool has_s, bool has_q) {
  Seg r;
  r.len = x.len + y.len;
  r.Fp = x.Fp * y.Fp;
  const Mat FpT = x.Fp.transpose();
  r.T1S = has_s ? Mat(x.T1S + x.Fp * y.T1S * FpT) : x.T1S;
  if (has_q) {
    r.T1Q = x.T1Q + x.Fp * y.T1Q * FpT;
    r.T2Q = x.T2Q + static_cast<double>(y.len) * x.T1Q + x.Fp * y.T2Q * FpT;
  } else {
    r.T1Q = x.T1Q;
    r.T2Q = x.T2Q;
  }
  return r;
}

// sum_{j=-1}^{n-2} Cov(s_j) = T1(n; S0) + T2(n - 1; Q).
Mat cov_sum(const Mat& F, const Mat& S0, const Mat& Q, std::int64_t n) {
  const Eigen::Index ns = F.rows();
  if (n <= 0) return Mat::Zero(ns, ns);
  const bool has_s = S0.size() > 0 && S0.cwiseAbs().maxCoeff() > 0.0;
  const bool has_q = Q.size() > 0 && Q.cwiseAbs().maxCoeff() > 0.0;
  Seg unit;
  unit.len = 1;
  unit.Fp = F;
  unit.T1S = has_s ? S0 : Mat::Zero(ns, ns);
  unit.T1Q = has_q ? Q : Mat::Zero(ns, ns);
  unit.T2Q = unit.T1Q;
  const std::int64_t m = n - 1;
  Seg acc = seg_empty(ns);
  int top = 62;
  while (top >= 0 && ((m >> top) & 1) == 0) --top;
  for (int bit = top; bit >= 0; --bit) {
    if (acc.len > 0) acc = seg_combine(acc, acc, has_s, has_q);
    if ((m >> bit) & 1) acc = acc.len > 0 ? seg_combine(acc, unit, has_s, has_q) : unit;
  }
  Mat out = acc.T2Q;
  if (has_s) out += acc.T1S + acc.Fp * S0 * acc.Fp.transpose();
  return out;
}

// Overlapping AVAR sums of c = a_m * h, a_m the Allan filter (-1/m for j < m, +1/m for
// m <= j < 2m) and h the bias handling's filter (a unit impulse, or minus a W-point
// moving average): AVAR = (s^2 S_white + q S_walk + sum B^2 S_gm(phi)) / 2 for white
// noise of variance s^2, a random walk of step variance q and stationary first-order
// Gauss-Markov processes of variance B^2 and coefficient phi.
struct FirSums {
  LD white = 0, walk = 0;
  std::vector<LD> gm;
};

FirSums fir_allan_sums(std::int64_t m, std::int64_t window, std::int64_t delta_at,
                       const std::vector<double>& phis) {
  const std::int64_t W = window;  // 0: no moving average
  const std::int64_t L = 2 * m + std::max<std::int64_t>(W, 1) - 1 + delta_at;
  std::vector<LD> c(static_cast<std::size_t>(L), 0);
  const LD am = 1.0L / static_cast<LD>(m);
  auto a = [&](std::int64_t j) -> LD { return j < 0 || j >= 2 * m ? 0 : (j < m ? -am : am); };
  // Prefix sums of a: A(i) = sum_{j <= i} a_j.
  auto A = [&](std::int64_t i) -> LD {
    if (i < 0) return 0;
    if (i < m) return -am * static_cast<LD>(i + 1);
    if (i < 2 * m) return -1.0L + am * static_cast<LD>(i - m + 1);
    return 0;
  };
  for (std::int64_t i = 0; i < L; ++i) {
    LD v = a(i - delta_at);
    if (W > 0) v -= (A(i) - A(i - W)) / static_cast<LD>(W);
    c[static_cast<std::size_t>(i)] = v;
  }
  FirSums s;
  LD cum = 0;
  for (std::int64_t i = 0; i < L; ++i) {
    const LD v = c[static_cast<std::size_t>(i)];
    s.white += v * v;
    cum += v;
    s.walk += cum * cum;
  }
  for (double phi : phis) {
    LD f = 0, acc = 0;
    for (std::int64_t i = 0; i < L; ++i) {
      const LD v = c[static_cast<std::size_t>(i)];
      f = v + static_cast<LD>(phi) * f;
      acc += v * f;
    }
    s.gm.push_back(2 * acc - s.white);
  }
  return s;
}

// Octave cluster sizes of sim::allan_deviation's default (m <= n / 2).
std::vector<std::int64_t> octave_m(std::int64_t n) {
  std::vector<std::int64_t> ms;
  for (std::int64_t m = 1; m <= n / 2; m *= 2) ms.push_back(m);
  return ms;
}

// Quarter-octave grid for the minimum of a predicted curve.
std::vector<std::int64_t> fine_m(std::int64_t n) {
  std::vector<std::int64_t> ms;
  for (int j = 0;; ++j) {
    const auto m = static_cast<std::int64_t>(std::llround(std::pow(2.0, j / 4.0)));
    if (m > n / 2) break;
    if (ms.empty() || m != ms.back()) ms.push_back(m);
  }
  return ms;
}

// -3 dB corner of the high-pass 1 - H(f) of a W-point moving average (causal or centred).
double moving_average_highpass_hz(std::int64_t W, bool centred, double rate_hz) {
  auto g = [&](double f) {
    const double w = 2.0 * kPi * f / rate_hz;
    std::complex<double> h = 0.0;
    if (centred) {
      const double s = std::sin(0.5 * w);
      h = std::abs(s) < 1e-300 ? 1.0 : std::sin(0.5 * static_cast<double>(W) * w) / (static_cast<double>(W) * s);
    } else {
      for (std::int64_t j = 0; j < W; ++j) h += std::polar(1.0 / static_cast<double>(W), -w * static_cast<double>(j));
    }
    return std::abs(1.0 - h);
  };
  const double target = 1.0 / std::sqrt(2.0);
  const double fmax = 0.5 * rate_hz;
  double lo = 0.0, hi = fmax;
  const int grid = 4000;
  for (int i = 1; i <= grid; ++i) {
    const double f = fmax * std::pow(1e-6, 1.0 - static_cast<double>(i) / grid);
    if (g(f) >= target) {
      hi = f;
      break;
    }
    lo = f;
  }
  for (int it = 0; it < 100; ++it) {
    const double mid = 0.5 * (lo + hi);
    (g(mid) >= target ? hi : lo) = mid;
  }
  return 0.5 * (lo + hi);
}

// Truth bias states of the filter path's prediction: per row a random walk (from 0), a
// Gauss-Markov process (stationary) and a turn-on constant (unless bias_method known).
struct Truth {
  int nt = 0;
  std::vector<double> phi, q, s0;
  std::vector<int> kind, row;  // kind 0 walk, 1 Gauss-Markov, 2 turn-on
  Mat C;                       // rows x nt
};

Truth truth_states(const std::vector<AxisErrors>& errors, double dt, bool known) {
  Truth t;
  const int n = static_cast<int>(errors.size());
  for (int r = 0; r < n; ++r) {
    const AxisErrors& e = errors[static_cast<std::size_t>(r)];
    if (e.bias_walk_dps_rt_s > 0.0) {
      t.phi.push_back(1.0);
      t.q.push_back(e.bias_walk_dps_rt_s * e.bias_walk_dps_rt_s * dt);
      t.s0.push_back(0.0);
      t.kind.push_back(0);
      t.row.push_back(r);
    }
    if (e.gm_sigma_dps > 0.0) {
      const double phi = std::exp(-dt / e.gm_tau_s);
      t.phi.push_back(phi);
      const double drive = e.gm_sigma_dps * std::sqrt(1.0 - phi * phi);  // as the engine draws it
      t.q.push_back(drive * drive);
      t.s0.push_back(e.gm_sigma_dps * e.gm_sigma_dps);
      t.kind.push_back(1);
      t.row.push_back(r);
    }
    if (!known && e.bias_sigma_dps > 0.0) {
      t.phi.push_back(1.0);
      t.q.push_back(0.0);
      t.s0.push_back(e.bias_sigma_dps * e.bias_sigma_dps);
      t.kind.push_back(2);
      t.row.push_back(r);
    }
  }
  t.nt = static_cast<int>(t.kind.size());
  t.C = Mat::Zero(n, t.nt);
  for (int i = 0; i < t.nt; ++i) t.C(t.row[static_cast<std::size_t>(i)], i) = 1.0;
  return t;
}

// Least-squares sine component (a cos + b sin) from the sums and the Gram matrix.
struct Gram2 {
  double cc = 0, ss = 0, cs = 0;
  void solve(double sc, double sn, double* a, double* b) const {
    const double det = cc * ss - cs * cs;
    *a = (ss * sc - cs * sn) / det;
    *b = (cc * sn - cs * sc) / det;
  }
};

// Output of the sine motion from the error's sine component: amplitude ratio, phase (rad)
// and rms of the error sinusoid, for a true rate Aw cos(theta).
void sine_from_ab(double Aw, double a, double b, double* ratio, double* phase, double* rms) {
  const double c = Aw + a;
  *ratio = std::sqrt(c * c + b * b) / Aw;
  *phase = std::atan2(-b, c);
  *rms = std::sqrt(0.5 * (a * a + b * b));
}

struct MeanSe {
  double mean = kNaN, se = kNaN;
};
MeanSe mean_se(const std::vector<double>& v) {
  MeanSe out;
  if (v.empty()) return out;
  LD s = 0;
  for (double x : v) s += x;
  const LD m = s / static_cast<LD>(v.size());
  out.mean = static_cast<double>(m);
  if (v.size() >= 2) {
    LD q = 0;
    for (double x : v) q += (x - m) * (x - m);
    out.se = std::sqrt(static_cast<double>(q / static_cast<LD>(v.size() - 1)) / static_cast<double>(v.size()));
  }
  return out;
}

}  // namespace

// ------------------------------------------------------------------------- the engine

struct FusionEngine::Impl {
  int n = 0, d = 3;
  double dt = 0.01, rate_hz = 100.0;
  std::int64_t Nc = 0, N = 0, total = 0, first = 0, last = -1, nout = 0;
  SimOptions o;
  std::vector<AxisErrors> errors;
  Mat H, R_eff, R_q, F;
  BiasRemovalOptions removal;
  bool known = false, datasheet = false, filter_on = false;
  bool moving = false, tracking = false, sine = false;
  std::vector<double> w_all, wdot, cth, sth;  // [epoch * d + axis], [epoch]
  Vec Aw;                                      // sine rate amplitude per axis [deg/s]
  Vec lag_den;
  Gram2 gram;
  std::vector<std::int64_t> allan_m;
  // Filter.
  FilterFusionOptions fo;
  std::unique_ptr<kalman::SteadyState> ss;
  int no = 0;
  std::vector<double> Mc, KGc, Er, Dr;  // M, K Gamma column-major; E, D row-major
  kalman::FilterPrior prior;
  bool filter_iid = false;
  // Predictions.
  PathSummary pred_wls, pred_filter;
  std::optional<Datasheet> ds_wls, ds_filter, ds_single;
  std::vector<std::string> warnings;

  double w_at(std::int64_t e, int a) const {
    return moving ? w_all[static_cast<std::size_t>(e * d + a)] : 0.0;
  }
  void step_steady(std::vector<double>& z, std::vector<double>& zn, const double* m, double* y) const;
  void deterministic_wls(std::vector<std::vector<double>>& mu) const;
  void deterministic_filter(std::vector<std::vector<double>>& mu) const;
  void predict_tracking(const std::vector<std::vector<double>>& mu, PathSummary& p) const;
  void build_filter();
  void predict_filter_terms();
  void predict_datasheets(const std::vector<std::vector<double>>& mu_wls,
                          const std::vector<std::vector<double>>& mu_f);
};

void FusionEngine::Impl::step_steady(std::vector<double>& z, std::vector<double>& zn, const double* m,
                                     double* y) const {
  const auto uno = static_cast<std::size_t>(no);
  for (std::size_t i = 0; i < uno; ++i) zn[i] = 0.0;
  for (int c = 0; c < n; ++c) {
    const double mc = m[c];
    const double* col = KGc.data() + static_cast<std::size_t>(c) * uno;  // data(): no element when uno == 0
    for (std::size_t i = 0; i < uno; ++i) zn[i] += col[i] * mc;
  }
  for (std::size_t j = 0; j < uno; ++j) {
    const double zj = z[j];
    const double* col = Mc.data() + j * uno;
    for (std::size_t i = 0; i < uno; ++i) zn[i] += col[i] * zj;
  }
  z.swap(zn);
  for (int a = 0; a < d; ++a) {
    double acc = 0.0;
    const double* er = Er.data() + static_cast<std::size_t>(a) * uno;
    for (std::size_t j = 0; j < uno; ++j) acc += er[j] * z[j];
    const double* dr = &Dr[static_cast<std::size_t>(a) * static_cast<std::size_t>(n)];
    for (int c = 0; c < n; ++c) acc += dr[c] * m[c];
    y[a] = acc;
  }
}

// Noise-free WLS path: H w + mean bias through the bias handling and F, minus w.
void FusionEngine::Impl::deterministic_wls(std::vector<std::vector<double>>& mu) const {
  mu.assign(static_cast<std::size_t>(d), std::vector<double>());
  std::vector<double> b0(static_cast<std::size_t>(n));
  for (int r = 0; r < n; ++r) b0[static_cast<std::size_t>(r)] = errors[static_cast<std::size_t>(r)].bias_dps;
  BiasRemover rem(n, removal, b0.data());
  const std::size_t B = 256;
  std::vector<double> x(B * static_cast<std::size_t>(n)), y(B * static_cast<std::size_t>(n));
  std::vector<std::int64_t> oe(B);
  for (std::int64_t e0 = 0; e0 < total; e0 += static_cast<std::int64_t>(B)) {
    const std::size_t nb = static_cast<std::size_t>(std::min<std::int64_t>(static_cast<std::int64_t>(B), total - e0));
    for (std::size_t j = 0; j < nb; ++j) {
      const std::int64_t e = e0 + static_cast<std::int64_t>(j);
      for (int r = 0; r < n; ++r) {
        double v = b0[static_cast<std::size_t>(r)];
        for (int c = 0; c < d; ++c) v += H(r, c) * w_at(e, c);
        x[j * static_cast<std::size_t>(n) + static_cast<std::size_t>(r)] = v;
      }
    }
    const std::size_t k = rem.process(x.data(), nb, y.data(), oe.data());
    for (std::size_t i = 0; i < k; ++i)
      for (int a = 0; a < d; ++a) {
        double v = 0.0;
        for (int r = 0; r < n; ++r) v += F(a, r) * y[i * static_cast<std::size_t>(n) + static_cast<std::size_t>(r)];
        mu[static_cast<std::size_t>(a)].push_back(v - w_at(oe[i], a));
      }
  }
}

// Noise-free filter path (steady-state gain): H w + mean bias, minus w.
void FusionEngine::Impl::deterministic_filter(std::vector<std::vector<double>>& mu) const {
  mu.assign(static_cast<std::size_t>(d), std::vector<double>());
  std::vector<double> z(static_cast<std::size_t>(no), 0.0), zn(z), m(static_cast<std::size_t>(n)), y(static_cast<std::size_t>(d));
  for (std::int64_t e = 0; e <= last; ++e) {
    for (int r = 0; r < n; ++r) {
      double v = known ? 0.0 : errors[static_cast<std::size_t>(r)].bias_dps;
      for (int c = 0; c < d; ++c) v += H(r, c) * w_at(e, c);
      m[static_cast<std::size_t>(r)] = v;
    }
    step_steady(z, zn, m.data(), y.data());
    if (e < first) continue;
    for (int a = 0; a < d; ++a) mu[static_cast<std::size_t>(a)].push_back(y[static_cast<std::size_t>(a)] - w_at(e, a));
  }
}

// Predicted mean, deterministic variance, lag and sine response from mu (output epochs).
void FusionEngine::Impl::predict_tracking(const std::vector<std::vector<double>>& mu, PathSummary& p) const {
  p.tracking = tracking;
  p.sine = sine;
  p.lag_pred_s = nan_vec(d);
  p.ratio_pred = p.phase_pred_deg = p.tracking_rms_pred_dps = nan_vec(d);
  if (!tracking) return;
  for (int a = 0; a < d; ++a) {
    const std::vector<double>& m = mu[static_cast<std::size_t>(a)];
    LD sl = 0, sc = 0, sn = 0;
    for (std::int64_t k = 0; k < nout; ++k) {
      const std::int64_t e = first + k;
      const double v = m[static_cast<std::size_t>(k)];
      sl += static_cast<LD>(v) * wdot[static_cast<std::size_t>(e * d + a)];
      if (sine) {
        sc += static_cast<LD>(v) * cth[static_cast<std::size_t>(e)];
        sn += static_cast<LD>(v) * sth[static_cast<std::size_t>(e)];
      }
    }
    if (lag_den(a) > 0.0) p.lag_pred_s(a) = -static_cast<double>(sl) / lag_den(a);
    if (sine && Aw(a) > 0.0) {
      double ca, cb, ratio, phase, rms;
      gram.solve(static_cast<double>(sc), static_cast<double>(sn), &ca, &cb);
      sine_from_ab(Aw(a), ca, cb, &ratio, &phase, &rms);
      p.ratio_pred(a) = ratio;
      p.phase_pred_deg(a) = rad_to_deg(phase);
      p.tracking_rms_pred_dps(a) = rms;
    }
  }
}

}  // namespace detail

namespace {

// The filter's model options: the rate model and one bias model per row from its terms.
kalman::ModelOptions model_options(const FilterFusionOptions& fo, const std::vector<AxisErrors>& errors) {
  kalman::ModelOptions mo;
  switch (fo.rate_model) {
    case FilterRateModel::kRandomWalk: mo.rate = kalman::RateModel::random_walk(fo.q_rate_dps2_per_s); break;
    case FilterRateModel::kSecondOrder:
      mo.rate = kalman::RateModel::second_order(fo.q_acc_dpss2_per_s, fo.q_rate_dps2_per_s);
      break;
    case FilterRateModel::kUnconstrained: mo.rate = kalman::RateModel::unconstrained(); break;
  }
  if (fo.bias_model == FilterBiasModel::kFromNoise) {
    for (const AxisErrors& e : errors) {
      const bool rw = e.bias_walk_dps_rt_s > 0.0, gm = e.gm_sigma_dps > 0.0;
      if (rw && gm)
        mo.bias.push_back(kalman::BiasModel::random_walk_plus_gauss_markov(e.bias_walk_dps_rt_s, e.gm_sigma_dps, e.gm_tau_s));
      else if (rw)
        mo.bias.push_back(kalman::BiasModel::random_walk(e.bias_walk_dps_rt_s));
      else if (gm)
        mo.bias.push_back(kalman::BiasModel::gauss_markov(e.gm_sigma_dps, e.gm_tau_s));
      else
        mo.bias.push_back(kalman::BiasModel::none());
    }
  }
  return mo;
}

// Model and steady state; InvalidInput in the words of the fusion options.
std::unique_ptr<kalman::SteadyState> steady_filter(const Mat& H, const Mat& R, double dt,
                                                   const FilterFusionOptions& fo,
                                                   const std::vector<AxisErrors>& errors) {
  fo.validate();
  kalman::ArrayModel model;
  try {
    model = kalman::build_model(H, R, dt, model_options(fo, errors));
  } catch (const UnobservableError&) {
    throw;
  } catch (const InvalidInput& e) {
    throw InvalidInput(std::string("fusion: the filter model cannot be built: ") + e.what());
  }
  auto ss = std::make_unique<kalman::SteadyState>(kalman::analyze_steady_state(model));
  if (!ss->valid)
    throw InvalidInput("fusion: the filter has no steady state (" + ss->message +
                       "); check fusion.q_rate_dps2_per_s / fusion.q_acc_dpss2_per_s");
  return ss;
}

}  // namespace

namespace detail {

void FusionEngine::Impl::build_filter() {
  ss = steady_filter(H, R_q, dt, fo, errors);
  const kalman::ArrayModel& md = ss->model;
  no = static_cast<int>(ss->M.rows());
  const Mat KG = ss->dare.K * md.filter.Gamma;
  Mc.assign(ss->M.data(), ss->M.data() + ss->M.size());
  KGc.assign(KG.data(), KG.data() + KG.size());
  Er.resize(static_cast<std::size_t>(d) * static_cast<std::size_t>(no));
  Dr.resize(static_cast<std::size_t>(d) * static_cast<std::size_t>(n));
  for (int a = 0; a < d; ++a) {
    for (int j = 0; j < no; ++j) Er[static_cast<std::size_t>(a * no + j)] = md.filter.E_rate(a, j);
    for (int c = 0; c < n; ++c) Dr[static_cast<std::size_t>(a * n + c)] = md.filter.D_rate(a, c);
  }
  // Prior of the time-varying filter: rate 0 +- 100 deg/s; random-walk biases start at 0
  // (+ the turn-on bias unless it is removed): their spread.
  double b2 = 0.0;
  for (const AxisErrors& e : errors) {
    double v = e.bias_walk_dps_rt_s * e.bias_walk_dps_rt_s * dt;
    if (!known) v += e.bias_dps * e.bias_dps + e.bias_sigma_dps * e.bias_sigma_dps;
    b2 = std::max(b2, v);
  }
  if (b2 > 0.0) prior.sigma_bias_rw_dps = std::sqrt(b2);
}

void FusionEngine::Impl::predict_filter_terms() {
  const kalman::ArrayModel& md = ss->model;
  const Truth t = truth_states(errors, dt, known);
  const int nt = t.nt, ns = nt + no, nw = nt + n;
  const Mat M = ss->M;
  const Mat KG = ss->dare.K * md.filter.Gamma;
  const Mat& E = md.filter.E_rate;
  const Mat& D = md.filter.D_rate;
  Mat Phi = Mat::Zero(nt, nt);
  for (int i = 0; i < nt; ++i) Phi(i, i) = t.phi[static_cast<std::size_t>(i)];
  Mat Fa = Mat::Zero(ns, ns);
  Fa.topLeftCorner(nt, nt) = Phi;
  Fa.bottomLeftCorner(no, nt) = KG * t.C * Phi;
  Fa.bottomRightCorner(no, no) = M;
  Mat Ga = Mat::Zero(ns, nw);
  Ga.topLeftCorner(nt, nt).setIdentity();
  Ga.bottomLeftCorner(no, nt) = KG * t.C;
  Ga.bottomRightCorner(no, n) = KG;
  Mat c(d, ns);
  c.leftCols(nt) = D * t.C;
  c.rightCols(no) = E;
  Mat J = c * Ga;
  J.rightCols(n) += D;
  // Common-mode output G_cm L x (random-walk states of the full filter model).
  const bool has_cm = md.reduction.U.cols() > 0 && fo.bias_model == FilterBiasModel::kFromNoise;
  Mat ccm = Mat::Zero(d, ns);
  if (has_cm) {
    const Mat GL = md.reduction.G_cm * md.reduction.L;  // d x n_states
    for (int i = 0; i < nt; ++i) {
      if (t.kind[static_cast<std::size_t>(i)] != 0) continue;
      const int s = md.layout.rw_state[static_cast<std::size_t>(t.row[static_cast<std::size_t>(i)])];
      if (s >= 0) ccm.col(i) = GL.col(s);
    }
  }
  const Mat Jcm = ccm * Ga;

  struct Source {
    std::string term;
    Mat S0, W;
    std::string assumption;
  };
  std::vector<Source> sources;
  auto source = [&](const std::string& term, const std::string& assumption) -> Source& {
    sources.push_back({term, Mat::Zero(ns, ns), Mat::Zero(nw, nw), assumption});
    return sources.back();
  };
  {
    Source& s = source("white noise", "");
    s.W.bottomRightCorner(n, n) = R_eff;
  }
  if (o.quantization != Quantization::kNone) {
    Source& s = source("quantization", "white, variance q^2/12 (in the filter's R too)");
    s.W.bottomRightCorner(n, n) = (o.quant_step_dps * o.quant_step_dps / 12.0) * Mat::Identity(n, n);
  }
  for (int kind = 0; kind < 3; ++kind) {
    bool any = false;
    for (int i = 0; i < nt; ++i) any |= t.kind[static_cast<std::size_t>(i)] == kind;
    if (!any) continue;
    static const char* names[3] = {"bias walk", "Gauss-Markov bias", "turn-on bias"};
    Source& s = source(names[kind], "");
    for (int i = 0; i < nt; ++i) {
      if (t.kind[static_cast<std::size_t>(i)] != kind) continue;
      s.W(i, i) = t.q[static_cast<std::size_t>(i)];
      s.S0(i, i) = t.s0[static_cast<std::size_t>(i)];
    }
  }
  const double nd = static_cast<double>(nout);
  PathSummary& p = pred_filter;
  Vec total_var = Vec::Zero(d);
  p.common_mode_sigma_dps = Vec::Zero(d);
  for (const Source& s : sources) {
    const Mat Q = Ga * s.W * Ga.transpose();
    const Mat dsum = cov_sum(Fa, s.S0, Q, last + 1) - cov_sum(Fa, s.S0, Q, first);
    // diag(A M A^T); zero without columns (a filter without states: Eigen's lazy product
    // would index into the empty matrix, UBSan's offset to a null pointer).
    auto quad_diag = [](const Mat& lhs, const Mat& mid) -> Vec {
      if (lhs.cols() == 0) return Vec::Zero(lhs.rows());
      return (lhs * mid * lhs.transpose()).diagonal();
    };
    auto mean_var = [&](const Mat& cc, const Mat& JJ) -> Vec {
      const Mat cF = cc * Fa;
      return (quad_diag(cF, dsum) + nd * quad_diag(JJ, s.W)) / nd;
    };
    Vec v = mean_var(c, J);
    if (s.term == "bias walk" && has_cm) {
      const Vec vcm = mean_var(ccm, Jcm);
      TermPrediction obs{"bias walk, observable part (with its cross term)", v - vcm, {}, ""};
      TermPrediction cm{"bias walk, common mode (unobservable, grows as K_cm^2 t)", vcm, {}, ""};
      p.terms.push_back(obs);
      p.terms.push_back(cm);
      p.common_mode_sigma_dps = vcm.cwiseMax(0.0).cwiseSqrt();
    } else {
      p.terms.push_back({s.term, v, {}, s.assumption});
    }
    total_var += v;
  }
  p.predicted_mean_dps = Vec::Zero(d);
  p.predicted_sigma_dps = total_var.cwiseMax(0.0).cwiseSqrt();
}

void FusionEngine::Impl::predict_datasheets(const std::vector<std::vector<double>>& mu_wls,
                                            const std::vector<std::vector<double>>& mu_f) {
  const std::vector<std::int64_t> fine = fine_m(nout);
  const Mat Pw = F * R_q * F.transpose();
  // The bias handling's filter of the WLS path.
  std::int64_t W = 0, delta_at = 0;
  if (is_moving_average(o.bias_method)) {
    W = o.window;
    if (o.bias_method == BiasMethod::kMovingAverageCentred) delta_at = (W - 1) / 2;
  }
  std::vector<double> phis;
  for (const AxisErrors& e : errors) phis.push_back(e.gm_sigma_dps > 0.0 ? std::exp(-dt / e.gm_tau_s) : 0.0);
  // Deterministic Allan parts (exact for the estimator: the noise adds in expectation).
  auto det_avar = [&](const std::vector<std::vector<double>>& mu, int a,
                      const std::vector<std::int64_t>& ms) -> std::vector<double> {
    std::vector<double> out(ms.size(), 0.0);
    if (!moving || mu.empty() || mu[static_cast<std::size_t>(a)].size() < 3) return out;
    AllanOptions ao;
    for (std::int64_t m : ms) ao.tau_s.push_back(static_cast<double>(m) * dt);
    const AllanResult r = allan_deviation(mu[static_cast<std::size_t>(a)], rate_hz, ao);
    for (std::size_t j = 0; j < ms.size(); ++j) out[j] = r.points[j].variance;
    return out;
  };
  // FIR prediction (WLS path rows through F, or one raw row).
  auto fir_curve = [&](const std::vector<std::int64_t>& ms, double s2, double qw, const std::vector<double>& gm_b2,
                       std::int64_t window, std::int64_t dat) {
    std::vector<double> out;
    for (std::int64_t m : ms) {
      const FirSums fs = fir_allan_sums(m, window, dat, phis);
      LD v = static_cast<LD>(s2) * fs.white + static_cast<LD>(qw) * fs.walk;
      for (std::size_t r = 0; r < gm_b2.size(); ++r) v += static_cast<LD>(gm_b2[r]) * fs.gm[r];
      out.push_back(static_cast<double>(v / 2));
    }
    return out;
  };
  auto min_reading = [&](const std::vector<std::int64_t>& ms, const std::vector<double>& avar, DatasheetAxis& ax) {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < ms.size(); ++j)
      if (avar[j] > 0.0 && std::sqrt(avar[j]) < best) {
        best = std::sqrt(avar[j]);
        ax.bias_instability_tau_s = static_cast<double>(ms[j]) * dt;
      }
    ax.bias_instability_deg_h = std::isfinite(best) ? best / kBiasInstabilityFactor * 3600.0 : kNaN;
  };
  const double nyq = 0.5 * rate_hz;
  // The longest run of points whose white part is within 10 % of N^2 / tau.
  auto white_range = [&](const std::vector<double>& white_avar, double N2, DatasheetAxis& ax) {
    std::size_t best0 = 0, best1 = 0, j = 0;
    while (j < allan_m.size()) {
      std::size_t k = j;
      auto ok = [&](std::size_t i) {
        const double tau = static_cast<double>(allan_m[i]) * dt;
        const double r = white_avar[i] * tau / N2;
        return r > 0.9 && r < 1.1;
      };
      while (k < allan_m.size() && ok(k)) ++k;
      if (k - j > best1 - best0) {
        best0 = j;
        best1 = k;
      }
      j = k + 1;
    }
    ax.fit_tau_min_s = best1 > best0 ? static_cast<double>(allan_m[best0]) * dt : kNaN;
    ax.fit_tau_max_s = best1 > best0 ? static_cast<double>(allan_m[best1 - 1]) * dt : kNaN;
  };

  // One raw gyro (row 1).
  {
    Datasheet ds;
    ds.label = "one gyro (row 1, raw)";
    DatasheetAxis ax;
    const AxisErrors& e = errors[0];
    const double K2dt = e.bias_walk_dps_rt_s * e.bias_walk_dps_rt_s * dt;
    std::vector<double> gm(static_cast<std::size_t>(n), 0.0);
    gm[0] = e.gm_sigma_dps * e.gm_sigma_dps;
    ax.arw_deg_rt_h = std::sqrt(R_q(0, 0) * dt) * 60.0;
    ax.rrw_deg_h_rt_h = e.bias_walk_dps_rt_s * 216000.0;
    ax.f_3db_hz = ax.noise_bandwidth_hz = nyq;
    min_reading(fine, fir_curve(fine, R_q(0, 0), K2dt, gm, 0, 0), ax);
    ax.predicted_adev_dps = fir_curve(allan_m, R_q(0, 0), K2dt, gm, 0, 0);
    for (double& v : ax.predicted_adev_dps) v = std::sqrt(std::max(0.0, v));
    ax.fit_tau_min_s = static_cast<double>(allan_m.front()) * dt;
    ax.fit_tau_max_s = static_cast<double>(allan_m.back()) * dt;
    ds.axes.push_back(ax);
    if (o.motion.kind != MotionKind::kStatic)
      ds.notes.push_back("the raw gyro's error is its output minus the nominal projection of the true rate");
    ds_single = ds;
  }
  // WLS path.
  {
    Datasheet ds;
    ds.label = "WLS (2.6), bias " + to_string(o.bias_method) +
               (W > 0 ? " (M = " + std::to_string(W) + ")" : std::string());
    for (int a = 0; a < d; ++a) {
      DatasheetAxis ax;
      double qw = 0.0, k2 = 0.0;
      std::vector<double> gm(static_cast<std::size_t>(n), 0.0);
      for (int r = 0; r < n; ++r) {
        const AxisErrors& e = errors[static_cast<std::size_t>(r)];
        const double f2 = F(a, r) * F(a, r);
        k2 += f2 * e.bias_walk_dps_rt_s * e.bias_walk_dps_rt_s;
        qw += f2 * e.bias_walk_dps_rt_s * e.bias_walk_dps_rt_s * dt;
        gm[static_cast<std::size_t>(r)] = f2 * e.gm_sigma_dps * e.gm_sigma_dps;
      }
      ax.arw_deg_rt_h = std::sqrt(Pw(a, a) * dt) * 60.0;
      ax.rrw_deg_h_rt_h = W > 0 ? 0.0 : std::sqrt(k2) * 216000.0;
      ax.f_3db_hz = ax.noise_bandwidth_hz = nyq;
      if (W > 0) ax.highpass_hz = moving_average_highpass_hz(W, o.bias_method == BiasMethod::kMovingAverageCentred, rate_hz);
      std::vector<double> fv = fir_curve(fine, Pw(a, a), qw, gm, W, delta_at);
      const std::vector<double> fdet = det_avar(mu_wls, a, fine);
      for (std::size_t j = 0; j < fv.size(); ++j) fv[j] += fdet[j];
      min_reading(fine, fv, ax);
      ax.predicted_adev_dps = fir_curve(allan_m, Pw(a, a), qw, gm, W, delta_at);
      white_range(fir_curve(allan_m, Pw(a, a), 0.0, std::vector<double>(static_cast<std::size_t>(n), 0.0), W, delta_at),
                  Pw(a, a) * dt, ax);
      const std::vector<double> odet = det_avar(mu_wls, a, allan_m);
      for (std::size_t j = 0; j < allan_m.size(); ++j)
        ax.predicted_adev_dps[j] = std::sqrt(std::max(0.0, ax.predicted_adev_dps[j] + odet[j]));
      ds.axes.push_back(ax);
    }
    if (W > 0)
      ds.notes.push_back("the moving average removes the bias drift with every rate slower than its "
                         "high-pass corner: no DC response (rate random walk 0)");
    ds.notes.push_back("predicted: exact Allan variance of the white, walk and Gauss-Markov terms through "
                       "the bias handling and F (quantization as white noise)");
    ds_wls = ds;
  }
  // Filter path.
  if (filter_on) {
    Datasheet ds;
    ds.label = "Kalman filter, " + fo.describe();
    bool truth_outside = false;
    if (fo.bias_model == FilterBiasModel::kNone)
      for (const AxisErrors& e : errors) truth_outside |= e.bias_walk_dps_rt_s > 0.0 || e.gm_sigma_dps > 0.0;
    std::vector<kalman::AllanPoint> pf, po;
    if (!truth_outside) {
      pf = kalman::predict_allan_variance(*ss, fine);
      po = kalman::predict_allan_variance(*ss, allan_m);
    } else {
      ds.notes.push_back("not predicted: the Allan curve with bias_model none while the sensors have a "
                         "bias walk or Gauss-Markov bias (the biases are outside the filter's model)");
    }
    const Vec& dens = ss->white_density_dps_rt_hz;
    for (int a = 0; a < d; ++a) {
      DatasheetAxis ax;
      ax.arw_deg_rt_h = dens(a) * 60.0;
      double k = 0.0;
      if (fo.bias_model == FilterBiasModel::kFromNoise) {
        k = ss->common_mode_k_dps_per_rt_s.size() > a ? ss->common_mode_k_dps_per_rt_s(a) : 0.0;
      } else {
        for (int r = 0; r < n; ++r) {
          const double g = ss->dc_gain_noise(a, r);
          k += g * g * errors[static_cast<std::size_t>(r)].bias_walk_dps_rt_s * errors[static_cast<std::size_t>(r)].bias_walk_dps_rt_s;
        }
        k = std::sqrt(k);
      }
      ax.rrw_deg_h_rt_h = k * 216000.0;
      const kalman::RateBandwidth& bw = ss->bandwidth[static_cast<std::size_t>(a)];
      ax.f_3db_hz = bw.f_3db_found ? bw.f_3db_hz : nyq;
      ax.noise_bandwidth_hz = bw.noise_bandwidth_hz;
      if (!truth_outside) {
        std::vector<double> fv(fine.size());
        const std::vector<double> fdet = det_avar(mu_f, a, fine);
        for (std::size_t j = 0; j < fine.size(); ++j) fv[j] = pf[j].avar_dps2(a) + fdet[j];
        min_reading(fine, fv, ax);
        const std::vector<double> odet = det_avar(mu_f, a, allan_m);
        std::vector<double> white;
        for (std::size_t j = 0; j < allan_m.size(); ++j) {
          ax.predicted_adev_dps.push_back(std::sqrt(std::max(0.0, po[j].avar_dps2(a) + odet[j])));
          white.push_back(po[j].avar_measurement_dps2(a));
        }
        white_range(white, dens(a) * dens(a), ax);
      } else {
        ax.bias_instability_deg_h = ax.bias_instability_tau_s = kNaN;
        const double tc = 1.0 / std::max(1e-12, 1.0 - ss->dare.spectral_radius);  // closed-loop samples
        ax.fit_tau_min_s = std::min(static_cast<double>(allan_m.back()), 10.0 * tc) * dt;
        ax.fit_tau_max_s = static_cast<double>(allan_m.back()) * dt;
      }
      ds.axes.push_back(ax);
    }
    ds.notes.push_back("predicted: exact stationary Allan variance of the steady-state filter "
                       "(kalman::predict_allan_variance; start-up transient not included)");
    ds_filter = ds;
  }
}

FusionEngine::Runner::Runner() = default;
FusionEngine::Runner::~Runner() = default;
FusionEngine::Runner::Runner(Runner&&) noexcept = default;
FusionEngine::Runner& FusionEngine::Runner::operator=(Runner&&) noexcept = default;

FusionEngine::~FusionEngine() = default;

FusionEngine::FusionEngine(const Eigen::MatrixXd& H, const Eigen::MatrixXd& R_eff,
                           const Eigen::MatrixXd& F, const std::vector<AxisErrors>& errors,
                           const SimOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& I = *impl_;
  I.o = options;
  I.n = static_cast<int>(H.rows());
  I.d = static_cast<int>(H.cols());
  I.rate_hz = options.rate_hz;
  I.dt = 1.0 / options.rate_hz;
  I.H = H;
  I.R_eff = R_eff;
  I.F = F;
  I.errors = errors;
  I.removal = options.bias_removal();
  I.known = options.bias_method == BiasMethod::kKnown;
  I.datasheet = options.datasheet;
  I.filter_on = options.filter.has_value();
  filter_on_ = I.filter_on;
  I.Nc = options.calibration_epochs();
  I.N = options.epochs();
  I.total = I.Nc + I.N;
  I.first = I.removal.leading_epochs();
  I.last = I.total - 1 - I.removal.trailing_epochs();
  I.nout = I.last - I.first + 1;
  I.R_q = R_eff;
  if (options.quantization != Quantization::kNone)
    I.R_q += (options.quant_step_dps * options.quant_step_dps / 12.0) * Mat::Identity(I.n, I.n);
  const int d = I.d;

  // The true motion, its derivative and the sine's phase at every epoch.
  const Motion& mo = options.motion;
  I.moving = mo.kind != MotionKind::kStatic;
  I.tracking = mo.kind == MotionKind::kSinusoid || mo.kind == MotionKind::kSeries;
  I.sine = mo.kind == MotionKind::kSinusoid;
  I.Aw = Vec::Zero(d);
  if (I.moving) {
    const auto ut = static_cast<std::size_t>(I.total);
    I.w_all.assign(ut * static_cast<std::size_t>(d), 0.0);
    I.wdot.assign(ut * static_cast<std::size_t>(d), 0.0);
    for (std::int64_t e = I.Nc; e < I.total; ++e) {
      const Eigen::Vector3d w = mo.rate_at(e - I.Nc, I.rate_hz);
      for (int a = 0; a < d; ++a) I.w_all[static_cast<std::size_t>(e * d + a)] = w(a);
    }
    if (I.sine) {
      I.cth.assign(ut, 0.0);
      I.sth.assign(ut, 0.0);
      const double om = 2.0 * kPi * mo.frequency_hz;
      for (int a = 0; a < d; ++a) I.Aw(a) = om * mo.amplitude_deg(a);
      for (std::int64_t e = I.Nc; e < I.total; ++e) {
        const double th = om * static_cast<double>(e - I.Nc) * I.dt + deg_to_rad(mo.phase_deg);
        I.cth[static_cast<std::size_t>(e)] = std::cos(th);
        I.sth[static_cast<std::size_t>(e)] = std::sin(th);
        for (int a = 0; a < d; ++a)
          I.wdot[static_cast<std::size_t>(e * d + a)] = -om * om * mo.amplitude_deg(a) * std::sin(th);
      }
    } else {
      for (std::int64_t e = I.Nc; e < I.total; ++e) {
        const std::int64_t lo = std::max(I.Nc, e - 1), hi = std::min(I.total - 1, e + 1);
        if (hi == lo) continue;
        for (int a = 0; a < d; ++a)
          I.wdot[static_cast<std::size_t>(e * d + a)] =
              (I.w_all[static_cast<std::size_t>(hi * d + a)] - I.w_all[static_cast<std::size_t>(lo * d + a)]) /
              (static_cast<double>(hi - lo) * I.dt);
      }
    }
  }
  I.lag_den = Vec::Zero(d);
  if (I.tracking) {
    for (std::int64_t e = I.first; e <= I.last; ++e) {
      for (int a = 0; a < d; ++a) {
        const double v = I.wdot[static_cast<std::size_t>(e * d + a)];
        I.lag_den(a) += v * v;
      }
      if (I.sine) {
        const double c = I.cth[static_cast<std::size_t>(e)], s = I.sth[static_cast<std::size_t>(e)];
        I.gram.cc += c * c;
        I.gram.ss += s * s;
        I.gram.cs += c * s;
      }
    }
  }
  if (I.datasheet) {
    if (I.nout < 4) throw InvalidInput("datasheet: the run has fewer than 4 processed samples per trial");
    I.allan_m = octave_m(I.nout);
  }

  if (I.filter_on) {
    I.fo = *options.filter;
    I.fo.validate();
    I.build_filter();
    I.predict_filter_terms();
    // The filter path's iid case: no filter state (the WLS limit) and independent samples.
    I.filter_iid = I.no == 0;
    for (const AxisErrors& e : errors)
      if (e.bias_walk_dps_rt_s > 0.0 || e.gm_sigma_dps > 0.0 || (!I.known && e.bias_sigma_dps > 0.0))
        I.filter_iid = false;
    if (I.moving) {
      for (const AxisErrors& e : errors)
        if (e.scale_factor_sigma > 0.0 || e.misalignment_sigma_deg > 0.0) {
          I.pred_filter.not_predicted.push_back(
              "scale-factor and misalignment errors under motion (outside the filter prediction)");
          I.filter_iid = false;
          break;
        }
    }
    if (I.fo.gain == FilterGain::kTimeVarying)
      for (TermPrediction& t : I.pred_filter.terms)
        t.assumption += std::string(t.assumption.empty() ? "" : "; ") +
                        "for the steady-state gain: the time-varying filter's start-up differs";
  }
  std::vector<std::vector<double>> mu_wls, mu_f;
  if (I.moving) I.deterministic_wls(mu_wls);
  if (I.filter_on && (I.moving || (!I.known && [&] {
        for (const AxisErrors& e : errors)
          if (e.bias_dps != 0.0) return true;
        return false;
      }()))) {
    I.deterministic_filter(mu_f);
    PathSummary& p = I.pred_filter;
    Vec var = Vec::Zero(d);
    for (int a = 0; a < d; ++a) {
      const std::vector<double>& m = mu_f[static_cast<std::size_t>(a)];
      LD s = 0;
      for (double v : m) s += v;
      const LD mean = s / static_cast<LD>(m.size());
      LD q = 0;
      for (double v : m) q += (v - mean) * (v - mean);
      p.predicted_mean_dps(a) = static_cast<double>(mean);
      var(a) = static_cast<double>(q / static_cast<LD>(m.size()));
    }
    p.terms.push_back({I.moving ? "motion and mean bias through the filter (deterministic)"
                                : "mean turn-on bias through the filter (deterministic)",
                       var, {}, ""});
    p.predicted_sigma_dps = (p.predicted_sigma_dps.array().square() + var.array()).sqrt().matrix();
  }
  if (I.moving) {
    I.predict_tracking(mu_wls, I.pred_wls);
    if (I.filter_on) {
      if (mu_f.empty()) I.deterministic_filter(mu_f);
      I.predict_tracking(mu_f, I.pred_filter);
    }
  }
  if (I.filter_on) {
    PathSummary& p = I.pred_filter;
    p.steady_sigma_dps = I.ss->sigma_rate_dps;
    p.common_mode_k_dps_rt_s =
        I.fo.bias_model == FilterBiasModel::kFromNoise && I.ss->common_mode_k_dps_per_rt_s.size() == d
            ? I.ss->common_mode_k_dps_per_rt_s
            : Vec::Zero(d);
    p.arw_deg_rt_h = I.ss->white_density_dps_rt_hz * 60.0;
    p.f_3db_hz.resize(d);
    p.noise_bandwidth_hz.resize(d);
    for (int a = 0; a < d; ++a) {
      const kalman::RateBandwidth& bw = I.ss->bandwidth[static_cast<std::size_t>(a)];
      p.f_3db_hz(a) = bw.f_3db_found ? bw.f_3db_hz : 0.5 * I.rate_hz;
      p.noise_bandwidth_hz(a) = bw.noise_bandwidth_hz;
    }
    p.steady_ratio = p.steady_phase_deg = p.steady_lag_s = nan_vec(d);
    if (I.sine)
      for (int a = 0; a < d; ++a) {
        if (!(I.Aw(a) > 0.0)) continue;
        const kalman::SineResponse sr = kalman::sine_response(*I.ss, a, I.Aw(a), options.motion.frequency_hz);
        p.steady_ratio(a) = sr.amplitude_ratio;
        p.steady_phase_deg(a) = rad_to_deg(sr.phase_rad);
        p.steady_lag_s(a) = sr.lag_s;
      }
  }
  if (I.datasheet) I.predict_datasheets(mu_wls, mu_f);
}

FusionTrialStats FusionEngine::empty_stats() const {
  FusionTrialStats s;
  if (impl_->filter_on) {
    s.filter_fused.resize(static_cast<std::size_t>(impl_->d));
    s.filter_angle_end.resize(static_cast<std::size_t>(impl_->d));
  }
  return s;
}

void FusionEngine::start_trial(Runner& r, const double* bias_on) const {
  const Impl& I = *impl_;
  const auto ud = static_cast<std::size_t>(I.d);
  r.bias_on = bias_on;
  r.m.assign(static_cast<std::size_t>(I.n), 0.0);
  if (I.filter_on) {
    if (I.fo.gain == FilterGain::kSteadyState) {
      r.z.assign(static_cast<std::size_t>(I.no), 0.0);
      r.zn = r.z;
      r.tv.reset();
    } else {
      r.tv = std::make_unique<kalman::ArrayFilter>(I.ss->model, I.prior);
    }
  }
  for (auto* v : {&r.lag_f, &r.sc_f, &r.ss_f, &r.lag_w, &r.sc_w, &r.ss_w, &r.angle_f}) v->assign(ud, 0.0);
  if (I.datasheet) {
    r.series_filter.assign(I.filter_on ? ud : 0, {});
    r.series_wls.assign(ud, {});
    for (auto& s : r.series_filter) s.reserve(static_cast<std::size_t>(I.nout));
    for (auto& s : r.series_wls) s.reserve(static_cast<std::size_t>(I.nout));
    r.series_single.clear();
    r.series_single.reserve(static_cast<std::size_t>(I.nout));
  }
}

void FusionEngine::raw_block(Runner& r, const double* x, std::size_t nb, std::int64_t e0,
                             FusionTrialStats& stats) const {
  const Impl& I = *impl_;
  const int n = I.n, d = I.d;
  if (!I.filter_on && !I.datasheet) return;
  if (I.filter_on) r.err.resize(static_cast<std::size_t>(d) * nb);
  std::size_t count = 0;
  double y[3] = {0.0, 0.0, 0.0};
  for (std::size_t j = 0; j < nb; ++j) {
    const std::int64_t e = e0 + static_cast<std::int64_t>(j);
    const double* xm = x + j * static_cast<std::size_t>(n);
    if (I.filter_on) {
      for (int c = 0; c < n; ++c) r.m[static_cast<std::size_t>(c)] = I.known ? xm[c] - r.bias_on[c] : xm[c];
      if (I.fo.gain == FilterGain::kSteadyState) {
        I.step_steady(r.z, r.zn, r.m.data(), y);
      } else {
        r.tv->update(Eigen::Map<const Eigen::VectorXd>(r.m.data(), n));
        for (int a = 0; a < d; ++a) y[a] = r.tv->rate_dps()(a);
      }
    }
    if (e < I.first || e > I.last) continue;
    if (I.filter_on) {
      for (int a = 0; a < d; ++a) {
        const double err = y[a] - I.w_at(e, a);
        r.err[static_cast<std::size_t>(a) * nb + count] = err;
        r.angle_f[static_cast<std::size_t>(a)] += err * I.dt;
        if (I.tracking) {
          r.lag_f[static_cast<std::size_t>(a)] += err * I.wdot[static_cast<std::size_t>(e * d + a)];
          if (I.sine) {
            r.sc_f[static_cast<std::size_t>(a)] += err * I.cth[static_cast<std::size_t>(e)];
            r.ss_f[static_cast<std::size_t>(a)] += err * I.sth[static_cast<std::size_t>(e)];
          }
        }
        if (I.datasheet) r.series_filter[static_cast<std::size_t>(a)].push_back(err);
      }
    }
    if (I.datasheet) {
      double v = xm[0];
      for (int c = 0; c < d; ++c) v -= I.H(0, c) * I.w_at(e, c);
      r.series_single.push_back(v);
    }
    ++count;
  }
  if (I.filter_on)
    for (int a = 0; a < d; ++a)
      stats.filter_fused[static_cast<std::size_t>(a)].add_block(&r.err[static_cast<std::size_t>(a) * nb], count);
}

void FusionEngine::wls_block(Runner& r, const double* fused, std::size_t stride, std::size_t nout,
                             const std::int64_t* out_epoch) const {
  const Impl& I = *impl_;
  if (!I.tracking && !I.datasheet) return;
  const int d = I.d;
  for (int a = 0; a < d; ++a) {
    const double* f = fused + static_cast<std::size_t>(a) * stride;
    if (I.tracking) {
      double sl = r.lag_w[static_cast<std::size_t>(a)], sc = r.sc_w[static_cast<std::size_t>(a)],
             sn = r.ss_w[static_cast<std::size_t>(a)];
      for (std::size_t k = 0; k < nout; ++k) {
        const std::int64_t e = out_epoch[k];
        sl += f[k] * I.wdot[static_cast<std::size_t>(e * d + a)];
        if (I.sine) {
          sc += f[k] * I.cth[static_cast<std::size_t>(e)];
          sn += f[k] * I.sth[static_cast<std::size_t>(e)];
        }
      }
      r.lag_w[static_cast<std::size_t>(a)] = sl;
      r.sc_w[static_cast<std::size_t>(a)] = sc;
      r.ss_w[static_cast<std::size_t>(a)] = sn;
    }
    if (I.datasheet) r.series_wls[static_cast<std::size_t>(a)].insert(r.series_wls[static_cast<std::size_t>(a)].end(), f, f + nout);
  }
}

void FusionEngine::end_trial(Runner& r, FusionTrialStats& stats) const {
  const Impl& I = *impl_;
  const int d = I.d;
  if (I.filter_on) {
    for (int a = 0; a < d; ++a) {
      const MomentAccumulator& f = stats.filter_fused[static_cast<std::size_t>(a)];
      stats.filter.mean.push_back(f.mean());
      stats.filter.var.push_back(f.count() ? f.m2() / static_cast<double>(f.count()) : 0.0);
      stats.filter_angle_end[static_cast<std::size_t>(a)].add(r.angle_f[static_cast<std::size_t>(a)]);
    }
  }
  if (I.tracking) {
    for (int a = 0; a < d; ++a) {
      stats.wls.lag.push_back(r.lag_w[static_cast<std::size_t>(a)]);
      if (I.sine) {
        stats.wls.sine_c.push_back(r.sc_w[static_cast<std::size_t>(a)]);
        stats.wls.sine_s.push_back(r.ss_w[static_cast<std::size_t>(a)]);
      }
      if (I.filter_on) {
        stats.filter.lag.push_back(r.lag_f[static_cast<std::size_t>(a)]);
        if (I.sine) {
          stats.filter.sine_c.push_back(r.sc_f[static_cast<std::size_t>(a)]);
          stats.filter.sine_s.push_back(r.ss_f[static_cast<std::size_t>(a)]);
        }
      }
    }
  }
  if (I.datasheet) {
    auto push = [&](const std::vector<double>& series, PathTrialValues& v) {
      const AllanResult ar = allan_deviation(series, I.rate_hz);
      if (ar.points.size() != I.allan_m.size())
        throw InvalidInput("datasheet: internal: the Allan grid differs between trials");
      for (const AllanPoint& p : ar.points) v.avar.push_back(p.variance);
    };
    for (int a = 0; a < d; ++a) push(r.series_wls[static_cast<std::size_t>(a)], stats.wls);
    if (I.filter_on)
      for (int a = 0; a < d; ++a) push(r.series_filter[static_cast<std::size_t>(a)], stats.filter);
    push(r.series_single, stats.single);
  }
}

namespace {

// The trial-averaged Allan curve of one output (axis `a` of `axes` outputs).
void simulated_datasheet(const std::vector<double>& avar, std::int64_t trials, int axes, int a,
                         const std::vector<std::int64_t>& ms, std::int64_t nout, double rate_hz,
                         DatasheetAxis& ax) {
  const std::size_t Z = ms.size();
  AllanResult r;
  r.estimator = AllanEstimator::kOverlapping;
  r.rate_hz = rate_hz;
  r.samples = nout;
  r.confidence = kDevConfidence;
  r.series = trials;
  ax.simulated_adev_se_dps.clear();
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t j = 0; j < Z; ++j) {
    std::vector<double> v;
    for (std::int64_t t = 0; t < trials; ++t)
      v.push_back(avar[(static_cast<std::size_t>(t) * static_cast<std::size_t>(axes) + static_cast<std::size_t>(a)) * Z + j]);
    const MeanSe ms_ = mean_se(v);
    AllanPoint p;
    p.m = ms[j];
    p.tau_s = static_cast<double>(p.m) / rate_hz;
    p.variance = ms_.mean;
    p.deviation = std::sqrt(std::max(0.0, p.variance));
    p.terms = nout - 2 * p.m + 1;
    p.edf = static_cast<double>(trials) * allan_edf_white(AllanEstimator::kOverlapping, p.m, p.terms);
    const double c = kDevConfidence;
    p.deviation_low = p.deviation * std::sqrt(p.edf / core::chi2_quantile(0.5 * (1.0 + c), p.edf));
    p.deviation_high = p.deviation * std::sqrt(p.edf / core::chi2_quantile(0.5 * (1.0 - c), p.edf));
    r.points.push_back(p);
    ax.simulated_adev_se_dps.push_back(p.deviation > 0.0 ? ms_.se / (2.0 * p.deviation) : kNaN);
    if (p.deviation > 0.0 && p.deviation < best) {
      best = p.deviation;
      ax.bias_instability_sim_tau_s = p.tau_s;
    }
  }
  ax.bias_instability_sim_deg_h = std::isfinite(best) ? best / kBiasInstabilityFactor * 3600.0 : kNaN;
  AllanResult within = r;
  within.points.clear();
  for (const AllanPoint& p : r.points)
    if (p.tau_s >= ax.fit_tau_min_s * (1 - 1e-12) && p.tau_s <= ax.fit_tau_max_s * (1 + 1e-12)) within.points.push_back(p);
  if (within.points.size() < 3) {
    ax.fit_error = "fewer than 3 Allan points where the output is white (its white part follows N^2/tau "
                   "within 10 %): no IEEE-952 fit";
  } else {
    try {
      ax.fit = fit_noise_terms(within);
    } catch (const InvalidInput& e) {
      ax.fit_error = e.what();
    }
  }
  ax.simulated = std::move(r);
}

// A path's predicted data sheet with the simulated Allan figures of its `axes` axes.
Datasheet with_simulated(Datasheet ds, const std::vector<double>& avar, std::int64_t trials, int axes,
                         const std::vector<std::int64_t>& ms, std::int64_t nout, double rate_hz) {
  for (int a = 0; a < axes; ++a)
    simulated_datasheet(avar, trials, axes, a, ms, nout, rate_hz, ds.axes[static_cast<std::size_t>(a)]);
  return ds;
}

// Between-trial lag and sine statistics of one path.
void simulated_tracking(const PathTrialValues& v, std::int64_t trials, int d, const Vec& lag_den,
                        const Gram2& gram, const Vec& Aw, bool sine, PathSummary& p) {
  p.lag_sim_s = p.lag_se_s = nan_vec(d);
  p.ratio_sim = p.ratio_se = p.phase_sim_deg = p.phase_se_deg = p.tracking_rms_sim_dps = p.tracking_rms_se_dps = nan_vec(d);
  for (int a = 0; a < d; ++a) {
    if (lag_den(a) > 0.0 && v.lag.size() == static_cast<std::size_t>(trials * d)) {
      std::vector<double> lags;
      for (std::int64_t t = 0; t < trials; ++t) lags.push_back(-v.lag[static_cast<std::size_t>(t * d + a)] / lag_den(a));
      const MeanSe m = mean_se(lags);
      p.lag_sim_s(a) = m.mean;
      p.lag_se_s(a) = m.se;
    }
    if (sine && Aw(a) > 0.0 && v.sine_c.size() == static_cast<std::size_t>(trials * d)) {
      std::vector<double> as, bs;
      for (std::int64_t t = 0; t < trials; ++t) {
        double ca, cb;
        gram.solve(v.sine_c[static_cast<std::size_t>(t * d + a)], v.sine_s[static_cast<std::size_t>(t * d + a)], &ca, &cb);
        as.push_back(ca);
        bs.push_back(cb);
      }
      const MeanSe ma = mean_se(as), mb = mean_se(bs);
      double ratio, phase, rms;
      sine_from_ab(Aw(a), ma.mean, mb.mean, &ratio, &phase, &rms);
      p.ratio_sim(a) = ratio;
      p.phase_sim_deg(a) = rad_to_deg(phase);
      p.tracking_rms_sim_dps(a) = rms;
      if (trials >= 2) {
        // Linearised through the means' standard errors (a and b estimated independently).
        const double c = Aw(a) + ma.mean, b = mb.mean, R = std::sqrt(c * c + b * b);
        p.ratio_se(a) = std::sqrt(c * c * ma.se * ma.se + b * b * mb.se * mb.se) / (R * Aw(a));
        p.phase_se_deg(a) = rad_to_deg(std::sqrt(b * b * ma.se * ma.se + c * c * mb.se * mb.se) / (R * R));
        const double r2 = std::sqrt(ma.mean * ma.mean + mb.mean * mb.mean);
        p.tracking_rms_se_dps(a) = r2 > 0.0 ? std::sqrt(0.5 * (ma.mean * ma.mean * ma.se * ma.se + mb.mean * mb.mean * mb.se * mb.se)) / r2 : kNaN;
      }
    }
  }
}

}  // namespace

FusionSummary FusionEngine::summarize(const FusionTrialStats& all, std::int64_t trials,
                                      const SimSummary& s) const {
  const Impl& I = *impl_;
  const int d = I.d;
  FusionSummary out;
  out.warnings = I.warnings;
  // WLS path: the engine's numbers, plus tracking and the data sheet.
  PathSummary w = I.pred_wls;
  w.method = "wls";
  w.description = "weighted least squares (2.6) sample by sample after bias handling " + to_string(I.o.bias_method);
  w.predicted_sigma_dps = s.predicted_sigma_dps;
  w.simulated_sigma_dps = s.simulated_sigma_dps;
  w.sigma_ci_low_dps = s.sigma_ci_low_dps;
  w.sigma_ci_high_dps = s.sigma_ci_high_dps;
  w.variance_se_dps2 = s.variance_se_dps2;
  w.interval_method = s.interval_method;
  w.terms = s.prediction.terms;
  w.not_predicted = s.prediction.not_predicted;
  w.predicted_mean_dps = s.prediction.fused_mean_dps;
  w.simulated_mean_dps.resize(d);
  for (int a = 0; a < d; ++a) w.simulated_mean_dps(a) = s.fused[static_cast<std::size_t>(a)].moments.mean;
  {
    const Mat Pw = I.F * I.R_q * I.F.transpose();
    w.arw_deg_rt_h.resize(d);
    for (int a = 0; a < d; ++a) w.arw_deg_rt_h(a) = std::sqrt(Pw(a, a) * I.dt) * 60.0;
  }
  w.apparent_arw_deg_rt_h = s.arw_predicted_deg_rt_h;
  w.arw_from_angle_deg_rt_h = s.arw_from_angle_deg_rt_h;
  w.f_3db_hz = w.noise_bandwidth_hz = Vec::Constant(d, 0.5 * I.rate_hz);
  if (I.tracking) simulated_tracking(all.wls, trials, d, I.lag_den, I.gram, I.Aw, I.sine, w);
  if (I.datasheet && I.ds_wls) {
    w.datasheet = with_simulated(*I.ds_wls, all.wls.avar, trials, d, I.allan_m, I.nout, I.rate_hz);
    out.single = with_simulated(*I.ds_single, all.single.avar, trials, 1, I.allan_m, I.nout, I.rate_hz);
  }
  out.wls = w;

  if (I.filter_on) {
    PathSummary f = I.pred_filter;
    f.method = "kalman";
    f.description = "Kalman filter: " + I.fo.describe();
    out.filter_states = I.no;
    out.undetectable = I.ss->model.observability.undetectable_dim;
    out.observability = I.ss->model.observability.description;
    const kalman::DareSummary& dr = I.ss->dare;
    out.dare = std::string(kalman::to_string(dr.status)) + ", " + std::to_string(dr.iterations) +
               " doublings, spectral radius of the closed loop " + core::format_g(dr.spectral_radius, 8) +
               ", relative residual " + core::format_g(dr.residual_rel, 3);
    f.simulated_sigma_dps = f.sigma_ci_low_dps = f.sigma_ci_high_dps = nan_vec(d);
    f.variance_se_dps2 = nan_vec(d);
    f.simulated_mean_dps = nan_vec(d);
    f.arw_from_angle_deg_rt_h = nan_vec(d);
    const bool between = !I.filter_iid && trials >= 2 &&
                         all.filter.mean.size() == static_cast<std::size_t>(trials * d);
    f.interval_method = I.filter_iid ? "chi-square (independent samples)"
                        : between ? "between-trial, Satterthwaite chi-square (" + std::to_string(trials) + " trials)"
                                  : "none: the filter's output samples are dependent and there is 1 trial; run >= 2 trials";
    const double T = static_cast<double>(I.nout) * I.dt;
    for (int a = 0; a < d; ++a) {
      const Moments mo = moments(all.filter_fused[static_cast<std::size_t>(a)]);
      f.simulated_sigma_dps(a) = mo.std;
      f.simulated_mean_dps(a) = mo.mean;
      if (I.filter_iid && mo.count > 2) {
        const Interval ci = std_confidence_interval(mo.std, static_cast<double>(mo.count - 1), 0.95);
        f.sigma_ci_low_dps(a) = ci.low;
        f.sigma_ci_high_dps(a) = ci.high;
        f.variance_se_dps2(a) = mo.variance * std::sqrt(2.0 / static_cast<double>(mo.count - 1));
      } else if (between) {
        const BetweenTrial bt = between_trial_sigma(all.filter.mean, all.filter.var, trials, d, a, 0.95);
        f.simulated_sigma_dps(a) = bt.sigma;
        f.sigma_ci_low_dps(a) = bt.low;
        f.sigma_ci_high_dps(a) = bt.high;
        f.variance_se_dps2(a) = bt.variance_se;
      }
      const MomentAccumulator& ae = all.filter_angle_end[static_cast<std::size_t>(a)];
      if (ae.count() >= 2 && T > 0.0) {
        const double mean_sq = ae.m2() / static_cast<double>(ae.count()) + ae.mean() * ae.mean();
        f.arw_from_angle_deg_rt_h(a) = std::sqrt(mean_sq / T) * 60.0;
      }
    }
    f.apparent_arw_deg_rt_h = f.predicted_sigma_dps * std::sqrt(I.dt) * 60.0;
    if (I.tracking) simulated_tracking(all.filter, trials, d, I.lag_den, I.gram, I.Aw, I.sine, f);
    if (I.datasheet && I.ds_filter) {
      f.datasheet = with_simulated(*I.ds_filter, all.filter.avar, trials, d, I.allan_m, I.nout, I.rate_hz);
    }
    if (s.saturated_samples > 0)
      f.not_predicted.push_back("saturation: clipped samples reach the filter (see the run's warnings)");
    out.filter = f;
  }
  return out;
}

}  // namespace detail

SeriesFilter filter_series(const Eigen::MatrixXd& H, const Eigen::MatrixXd& R, double rate_hz,
                           const std::vector<AxisErrors>& noise, const FilterFusionOptions& options,
                           const std::vector<const std::vector<double>*>& rows) {
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz)) throw InvalidInput("fusion: the sample rate must be > 0 Hz");
  const int n = static_cast<int>(H.rows()), d = static_cast<int>(H.cols());
  if (static_cast<int>(rows.size()) != n || static_cast<int>(noise.size()) != n || R.rows() != n)
    throw InvalidInput("filter_series: one series and one set of noise terms per row of H");
  const std::size_t N = rows.empty() ? 0 : rows[0]->size();
  for (const auto* r : rows)
    if (r->size() != N) throw InvalidInput("filter_series: the series differ in length");
  const double dt = 1.0 / rate_hz;
  const std::unique_ptr<kalman::SteadyState> ss = steady_filter(H, R, dt, options, noise);
  const kalman::ArrayModel& md = ss->model;
  SeriesFilter out;
  out.description = options.describe();
  out.observability = md.observability.description;
  out.states = static_cast<int>(ss->M.rows());
  out.steady_sigma_dps = ss->sigma_rate_dps;
  out.common_mode_k_dps_rt_s = options.bias_model == FilterBiasModel::kFromNoise &&
                                       ss->common_mode_k_dps_per_rt_s.size() == d
                                   ? ss->common_mode_k_dps_per_rt_s
                                   : Vec::Zero(d);
  out.cross_dps2 = ss->cross_common_mode_dps2.size() == d ? ss->cross_common_mode_dps2 : Vec::Zero(d);
  out.arw_deg_rt_h = ss->white_density_dps_rt_hz * 60.0;
  out.f_3db_hz.resize(d);
  out.noise_bandwidth_hz.resize(d);
  for (int a = 0; a < d; ++a) {
    const kalman::RateBandwidth& bw = ss->bandwidth[static_cast<std::size_t>(a)];
    out.f_3db_hz(a) = bw.f_3db_found ? bw.f_3db_hz : 0.5 * rate_hz;
    out.noise_bandwidth_hz(a) = bw.noise_bandwidth_hz;
  }
  // Effective samples: the predicted autocorrelation summed while it matters (ten
  // closed-loop time constants, at most 1e5 lags).
  {
    const double rho = ss->dare.spectral_radius;
    const double tc = rho < 1.0 ? 1.0 / std::max(1e-12, 1.0 - rho) : 1e5;
    const int lags = static_cast<int>(std::min<double>({1e5, std::ceil(10.0 * tc), static_cast<double>(std::max<std::size_t>(N, 2) - 1)}));
    const std::vector<Mat> r = kalman::rate_error_autocovariances(*ss, std::max(1, lags));
    out.variance_inflation = Vec::Ones(d);
    for (int a = 0; a < d; ++a) {
      const double r0 = r[0](a, a);
      if (!(r0 > 0.0)) continue;
      LD s2 = 0;
      for (std::size_t l = 1; l < r.size(); ++l) {
        const LD rl = r[l](a, a) / r0;
        s2 += rl * rl;
      }
      out.variance_inflation(a) = static_cast<double>(1 + 2 * s2);
    }
  }
  // The closed loop, as the engine runs it.
  const Mat KG = ss->dare.K * md.filter.Gamma;
  const Mat& M = ss->M;
  const Mat& E = md.filter.E_rate;
  const Mat& D = md.filter.D_rate;
  Vec z = Vec::Zero(M.rows()), m(n);
  out.rate_dps.assign(static_cast<std::size_t>(d), std::vector<double>(N));
  for (std::size_t k = 0; k < N; ++k) {
    for (int r = 0; r < n; ++r) m(r) = (*rows[static_cast<std::size_t>(r)])[k];
    const Vec zn = M * z + KG * m;
    z = zn;
    const Vec y = E * z + D * m;
    for (int a = 0; a < d; ++a) out.rate_dps[static_cast<std::size_t>(a)][k] = y(a);
  }
  return out;
}

}  // namespace gyroarray::sim
