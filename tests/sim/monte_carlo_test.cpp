#include <catch2/catch.hpp>

#include <atomic>
#include <cmath>
#include <cstring>
#include <vector>

#include <gyroarray/core/errors.hpp>
#include <gyroarray/core/units.hpp>
#include <gyroarray/geometry/platform.hpp>
#include <gyroarray/geometry/sensor.hpp>
#include <gyroarray/sim/monte_carlo.hpp>

#include "support/sim_fixtures.hpp"
#include "support/test_stats.hpp"

using namespace gyroarray;
using namespace gyroarray::sim;

namespace {
using gyroarray::sim::test::triads;
SimOptions quiet(double duration_s, std::int64_t trials) { return test::unquantized(duration_s, trials); }

using test::MeanSe;
using test::mean_se;

// Per-trial variance of channel `row` (or of fused axis `axis` when row < 0).
std::vector<double> per_trial_variance(const MonteCarlo& mc, int row, int axis) {
  std::vector<double> v;
  for (std::int64_t t = 0; t < mc.options().trials; ++t) {
    const TrialStats s = mc.run(t, t + 1).fold();
    v.push_back(moments(row >= 0 ? s.channels[row] : s.fused[axis]).variance);
  }
  return v;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

bool identical(const SimSummary& a, const SimSummary& b) {
  if (a.channels.size() != b.channels.size()) return false;
  for (std::size_t r = 0; r < a.channels.size(); ++r) {
    const Moments &x = a.channels[r].moments, &y = b.channels[r].moments;
    if (x.count != y.count || !same_bits(x.mean, y.mean) || !same_bits(x.variance, y.variance) ||
        !same_bits(x.skewness, y.skewness) || !same_bits(x.kurtosis, y.kurtosis))
      return false;
  }
  for (std::size_t i = 0; i < a.fused.size(); ++i) {
    if (!same_bits(a.fused[i].moments.variance, b.fused[i].moments.variance)) return false;
    if (!same_bits(a.fused[i].moments.kurtosis, b.fused[i].moments.kurtosis)) return false;
    if (!same_bits(a.angle_end_deg[i].mean, b.angle_end_deg[i].mean)) return false;
    if (!same_bits(a.angle_end_deg[i].variance, b.angle_end_deg[i].variance)) return false;
  }
  return true;
}
}  // namespace

TEST_CASE("monte_carlo: fused 1-sigma of 4 triads agrees with the analytic covariance (2.8)",
          "[sim][monte_carlo][fusion]") {
  const geometry::SensorArray array = triads(4, 0.04);
  SimOptions o = quiet(50.0, 8);  // 8 trials x 5000 epochs = 40 000 iid fused samples
  const SimSummary s = simulate(array, o);
  REQUIRE(s.samples_per_channel == 40000);
  for (int i = 0; i < 3; ++i) {
    // Analytic: sigma/sqrt(4) = 0.02 deg/s for any triad orientations (REFERENCE.md 2).
    CHECK(s.white_only_sigma_dps(i) == Approx(0.02).epsilon(1e-12));
    // 95 % chi-square interval from 40 000 iid samples: false-failure probability 5 % per
    // axis would be too high, so compare with a 99.99 % interval (1e-4 per axis).
    const Interval ci = std_confidence_interval(s.simulated_sigma_dps(i), 39999, 0.9999);
    CHECK(ci.low <= s.predicted_sigma_dps(i));
    CHECK(s.predicted_sigma_dps(i) <= ci.high);
  }
}

TEST_CASE("monte_carlo: WLS with unequal and common-mode correlated noise meets its "
          "analytic covariance",
          "[sim][monte_carlo][fusion][correlation]") {
  std::vector<geometry::Sensor> sensors = {
      geometry::single_axis_az_el(0, 0), geometry::single_axis_az_el(90, 0), geometry::single_axis_az_el(0, 90),
      geometry::single_axis_az_el(45, 35), geometry::single_axis_az_el(200, -20)};
  const Eigen::VectorXd sigma = (Eigen::VectorXd(5) << 0.02, 0.05, 0.03, 0.04, 0.06).finished();
  const geometry::SensorArray array(sensors, sigma);
  SimOptions o = quiet(100.0, 4);  // 40 000 samples
  o.common_mode_rho = 0.4;
  const SimSummary s = simulate(array, o);
  CHECK(s.analysis.covariance(0, 1) != 0.0);  // the correlation changes P
  for (int i = 0; i < 3; ++i) {
    // 99.99 % interval per axis (false-failure 1e-4 each).
    const Interval ci = std_confidence_interval(s.simulated_sigma_dps(i), 39999, 0.9999);
    INFO("axis " << i << " sim " << s.simulated_sigma_dps(i) << " pred " << s.predicted_sigma_dps(i));
    CHECK(ci.low <= s.predicted_sigma_dps(i));
    CHECK(s.predicted_sigma_dps(i) <= ci.high);
  }
  // The same through a full covariance (Cholesky path).
  Eigen::MatrixXd R(5, 5);
  for (int a = 0; a < 5; ++a)
    for (int b = 0; b < 5; ++b)
      R(a, b) = (a == b ? 1.0 : 0.4) * std::sqrt(array.R()(a, a) * array.R()(b, b));
  geometry::SensorArray full(sensors, sigma);
  full.set_noise_covariance(R);
  const SimSummary f = simulate(full, quiet(100.0, 4));
  for (int i = 0; i < 3; ++i) {
    CHECK(f.predicted_sigma_dps(i) == Approx(s.predicted_sigma_dps(i)).epsilon(1e-12));
    const Interval ci = std_confidence_interval(f.simulated_sigma_dps(i), 39999, 0.9999);
    CHECK(ci.low <= f.predicted_sigma_dps(i));
    CHECK(f.predicted_sigma_dps(i) <= ci.high);
  }
}

TEST_CASE("monte_carlo: quantized channels have std sqrt(sigma^2 + q^2/12), Sheppard "
          "recovers sigma",
          "[sim][monte_carlo][quantization]") {
  const double q = kDefaultQuantStepDps;
  for (double ratio : {0.5, 1.0, 2.0}) {
    const geometry::SensorArray array = triads(1, ratio * q);
    SimOptions o;
    o.duration_s = 500.0;  // 50 000 samples per channel
    o.trials = 1;
    o.errors.bias_dps = 0.013;  // off-grid offset, as in a real sensor
    const SimSummary s = simulate(array, o);
    for (const auto& c : s.channels) {
      const double n = static_cast<double>(c.moments.count);
      const double sigma = ratio * q;
      const double expect = std::sqrt(sigma * sigma + q * q / 12.0);
      // Statistics: std error of a sample std std/sqrt(2n), 4.4 of them (1e-5 two-sided).
      // Model: the quantized-Gaussian variance differs from sigma^2 + q^2/12 by at most
      // sum_k (q^2/(pi^2 k^2) + 4 sigma^2) exp(-2 pi^2 k^2 sigma^2/q^2) (Widrow-Kollar).
      double model = 0.0;
      for (int k = 1; k <= 5; ++k)
        model += (q * q / (kPi * kPi * k * k) + 4 * sigma * sigma) *
                 std::exp(-2 * kPi * kPi * k * k * sigma * sigma / (q * q));
      CHECK(c.moments.std == Approx(expect).margin(4.4 * expect / std::sqrt(2 * n) + model / (2 * expect)));
      REQUIRE(c.sheppard);
      CHECK(c.sheppard->corrected.std ==
            Approx(sigma).margin(4.4 * expect * expect / sigma / std::sqrt(2 * n) + model / (2 * sigma)));
      CHECK(c.predicted_std_dps == Approx(expect));
    }
  }
}

TEST_CASE("monte_carlo: Gauss-Markov bias has its stationary variance and autocorrelation "
          "phi^k",
          "[sim][monte_carlo][gauss_markov]") {
  const double rate = 100.0, sigma_gm = 0.05, tau_c = 0.2;
  const geometry::SensorArray array = triads(1, 1e-9);
  SimOptions o = quiet(1000.0, 1);  // 1e5 samples, correlation time 20 samples
  o.errors.gm_sigma_dps = sigma_gm;
  o.errors.gm_tau_s = tau_c;
  o.record_trials = 1;
  const SimSummary s = simulate(array, o);
  REQUIRE(s.series.size() == 1);
  const std::vector<double>& g = s.series[0].channel_error_dps[0];
  const double N = static_cast<double>(g.size());
  const double phi = std::exp(-1.0 / (rate * tau_c));
  // Variance of the sample variance of an AR(1): 2 sigma^4 (1 + phi^2) / (N (1 - phi^2));
  // 4.4 standard errors (1e-5).
  const double var = s.channels[0].moments.variance;
  CHECK(std::abs(var - sigma_gm * sigma_gm) <
        4.4 * sigma_gm * sigma_gm * std::sqrt(2 * (1 + phi * phi) / (N * (1 - phi * phi))));
  const double mean = s.channels[0].moments.mean;
  for (int lag : {1, 5, 20, 60}) {
    double c = 0;
    for (std::size_t i = 0; i + lag < g.size(); ++i) c += (g[i] - mean) * (g[i + lag] - mean);
    const double r = c / (N - lag) / var;
    const double rho = std::pow(phi, lag);
    // Bartlett's variance of r_k for AR(1):
    // [(1 + phi^2)(1 - phi^2k)/(1 - phi^2) - 2 k phi^2k] / N; 4.4 standard errors each.
    const double p2k = std::pow(phi, 2 * lag);
    const double se = std::sqrt(((1 + phi * phi) * (1 - p2k) / (1 - phi * phi) - 2 * lag * p2k) / N);
    INFO("lag " << lag << " r " << r << " rho " << rho << " se " << se);
    CHECK(std::abs(r - rho) < 4.4 * se);
  }
}

TEST_CASE("monte_carlo: the moving average removes a bias walk, leaving its closed-form "
          "residual plus sigma^2 (1 - 1/M), causal and centred",
          "[sim][monte_carlo][bias]") {
  const double sigma = 0.04, K = 0.02, rate = 100.0;  // strong walk: 2 deg/s after 1e4 s
  const int M = 51;
  const geometry::SensorArray array = triads(1, sigma);
  for (BiasMethod method : {BiasMethod::kMovingAverageCausal, BiasMethod::kMovingAverageCentred}) {
    SimOptions o = quiet(60.0, 30);
    o.errors.bias_walk_dps_rt_s = K;
    o.errors.bias_dps = 0.5;
    o.bias_method = method;
    o.window = M;
    const MonteCarlo mc(array, o);
    const double step2 = K * K / rate;
    // Walk residual: causal s^2 (M-1)(2M-1)/(6M); centred (M = 2h+1) s^2 h(h+1)/(3M).
    const double h = (M - 1) / 2.0;
    const double walk = method == BiasMethod::kMovingAverageCausal
                            ? step2 * (M - 1) * (2.0 * M - 1) / (6.0 * M)
                            : step2 * h * (h + 1) / (3.0 * M);
    const double expect = sigma * sigma * (1.0 - 1.0 / M) + walk;
    // 30 independent trials; 4.4 standard errors of their mean (t, 29 dof: ~2e-4).
    const MeanSe v = mean_se(per_trial_variance(mc, 0, 0));
    INFO("variance " << v.mean << " expect " << expect << " se " << v.se);
    CHECK(std::abs(v.mean - expect) < 4.4 * v.se);
    // Without de-biasing the same walk dominates: pooled variance ~ sigma^2 + s^2 N/2
    // = 0.0136 (deg/s)^2, eight times the de-biased value; a factor 4 leaves room for the
    // trial-to-trial spread of a walk's mean square (~25 % over 30 trials).
    SimOptions raw = o;
    raw.bias_method = BiasMethod::kNone;
    CHECK(simulate(array, raw).channels[0].moments.variance > 4 * expect);
  }
}

TEST_CASE("monte_carlo: moving-average de-biasing scales white noise by (1 - 1/M), causal and "
          "centred, and a calibration window by (1 + 1/Nc) across trials",
          "[sim][monte_carlo][bias]") {
  const double sigma = 0.05;
  const geometry::SensorArray array = triads(1, sigma);
  for (int M : {5, 101}) {
    for (BiasMethod method : {BiasMethod::kMovingAverageCausal, BiasMethod::kMovingAverageCentred}) {
      SimOptions o = quiet(100.0, 20);
      o.bias_method = method;
      o.window = M;
      const MonteCarlo mc(array, o);
      const MeanSe v = mean_se(per_trial_variance(mc, 0, 0));
      const double expect = sigma * sigma * (1.0 - 1.0 / M);
      INFO("M " << M << " variance " << v.mean << " expect " << expect << " se " << v.se);
      // 4.4 standard errors of a mean of 20 trials (t, 19 dof: ~3e-4 two-sided).
      CHECK(std::abs(v.mean - expect) < 4.4 * v.se);
      CHECK(mc.run_all().samples_per_channel == 20u * (10000u - M + 1u));
    }
  }
  // Calibration mean of Nc = 10 samples: pooled variance sigma^2 (1 + 1/Nc) over trials.
  SimOptions o = quiet(1.0, 400);
  o.bias_method = BiasMethod::kCalibrationWindow;
  o.calibration_s = 0.1;
  o.errors.bias_sigma_dps = 1.0;
  const SimSummary s = simulate(array, o);
  const double n = static_cast<double>(s.channels[0].moments.count);  // 40 000
  // The pooled variance of 400 trials of 100 samples sharing a bias error: effective
  // dof ~ 400 for the 1/Nc part; bound with the trial-level standard error:
  // var(s^2) ~ 2 sigma^4 [1/n + (1/Nc)^2/400]; 4.4 of those.
  const double expect = sigma * sigma * 1.1;
  const double se = sigma * sigma * std::sqrt(2.0 * (1.0 / n + 0.01 / 400.0));
  CHECK(std::abs(s.channels[0].moments.variance - expect) < 4.4 * se);
  CHECK(s.predicted_sigma_dps(0) == Approx(std::sqrt(expect)).epsilon(1e-3));
}

TEST_CASE("monte_carlo: 1, 2 and 8 threads give bit-identical results; different seeds differ",
          "[sim][monte_carlo][determinism]") {
  const geometry::SensorArray array = triads(3, 0.04);
  SimOptions o;
  o.duration_s = 5.0;
  o.trials = 37;  // not a multiple of the chunk size
  o.errors.bias_walk_dps_rt_s = 1e-3;
  o.errors.gm_sigma_dps = 0.01;
  o.errors.bias_sigma_dps = 0.1;
  o.errors.scale_factor_sigma = 1e-3;
  o.errors.misalignment_sigma_deg = 0.5;
  o.motion.kind = MotionKind::kSinusoid;
  o.motion.amplitude_deg = Eigen::Vector3d(30, 0, 10);
  o.motion.frequency_hz = 0.5;
  o.bias_method = BiasMethod::kMovingAverageCausal;
  o.window = 21;
  o.threads = 1;
  const SimSummary one = simulate(array, o);
  o.threads = 2;
  const SimSummary two = simulate(array, o);
  o.threads = 8;
  const SimSummary eight = simulate(array, o);
  CHECK(identical(one, two));
  CHECK(identical(one, eight));
  // Any split of the trials, run separately and merged, gives the same bits.
  const MonteCarlo mc(array, o);
  TrialSet a = mc.run(0, 5), b = mc.run(5, 22), c = mc.run(22, 37);
  c.merge(std::move(a));
  c.merge(std::move(b));
  CHECK(identical(one, mc.summarize(c)));
  o.seed = 2;
  CHECK_FALSE(identical(one, simulate(array, o)));
  CHECK_THROWS_AS(c.merge(mc.run(3, 4)), InvalidInput);
}

TEST_CASE("monte_carlo: the interleaved path (whole vectors over padded rows) and the "
          "epoch-major path give the same bits for every row count",
          "[sim][monte_carlo][determinism]") {
  // A constant zero body rate sends the noise through the epoch-major path (normals per
  // row, motion added, lanes across the rows of an epoch); static uses the interleaved
  // one (groups of 8 padded rows, each over all epochs, the last group's stores cut to
  // its rows). The arithmetic per value is the same, so every row count must give the
  // same bits: 3 and 6 rows (one partial group), 9, 12, 30 and 33. A store that ran past
  // its epoch's rows zeroed whole epochs (std 0.041 -> 0.030 for 3 rows) when this was
  // written; dropping the last group's 2-value piece fails 6 of these checks.
  for (int k : {1, 2, 3, 4, 10, 11}) {
    CAPTURE(k);
    const geometry::SensorArray array = triads(k, 0.04);
    SimOptions o;
    o.duration_s = 6.0;
    o.trials = 3;
    o.errors.bias_walk_dps_rt_s = 1e-3;
    o.errors.gm_sigma_dps = 0.01;
    o.errors.bias_sigma_dps = 0.1;
    o.bias_method = BiasMethod::kMovingAverageCausal;
    o.window = 21;
    const SimSummary still = simulate(array, o);
    o.motion.kind = MotionKind::kConstant;
    o.motion.rate_dps = Eigen::Vector3d::Zero();
    const SimSummary zero_rate = simulate(array, o);
    CHECK(identical(still, zero_rate));
    o.quantization = Quantization::kTruncate;
    const SimSummary truncated = simulate(array, o);
    o.motion.kind = MotionKind::kStatic;
    CHECK(identical(truncated, simulate(array, o)));
    CHECK_FALSE(identical(still, truncated));
  }
}

namespace {
// Takes the raw outputs and drops them: asking for them sends every block through the
// stages one after the other (composition, clipped count, moving average, transpose).
class DropRaw : public RawSink {
 public:
  void begin_trial(std::int64_t) override {}
  void block(std::int64_t, std::int64_t, std::size_t nb, const double*, const double*) override { epochs += nb; }
  void end_trial(std::int64_t) override {}
  std::atomic<std::size_t> epochs{0};  // the trials run on several threads
};

SimOptions fused_kernel_options(int variant, bool raw) {
  SimOptions o;
  o.duration_s = 30.8;
  o.trials = 2;
  o.full_scale_dps = 0.17;
  o.bias_method = BiasMethod::kMovingAverageCausal;
  o.window = 21;
  if (variant == 1 || variant == 2) o.errors.bias_walk_dps_rt_s = 1e-3;
  if (variant >= 2) o.errors.gm_sigma_dps = 0.01;
  if (variant == 2) o.quantization = Quantization::kTruncate;
  if (raw) o.raw_trials = {0, 1};
  return o;
}
}  // namespace

TEST_CASE("monte_carlo: the fused moving-average kernel gives the bits of the stages one "
          "after the other, clipped counts included",
          "[sim][monte_carlo][determinism]") {
  // Without a raw sink the epochs of a causal moving average past its first M - 1 go
  // through one kernel on the per-row path, in blocks of whole groups of 8 epochs; with
  // one, every block goes through the stages. M = 21: the first block of 1024 epochs
  // through the stages (the warm-up), the next two through the kernel with exact
  // recomputations of the sums (every 336 epochs, three in the first), and 30.8 s at
  // 100 Hz ends on a partial block of 8 epochs (a multiple of 8: the kernel). A full
  // scale of 0.17 deg/s (the count starts a level below it, at 0.17 - 0.0697) against
  // white noise of 0.04 counts 1-6 % of the samples. Row counts 3 (one partial group),
  // 8, 16 (whole groups and pairs), 24 and 30 (a pair with a partial second group);
  // white noise alone, with a walk (innovations), with a walk, a Gauss-Markov bias and
  // truncation (the generic instantiations), and with a Gauss-Markov bias and rounding
  // (its own clones, as the MPI benchmark study). Each of four mutations I tried fails it:
  // counting the lanes beyond the rows, the running sum's update, the ring's slot,
  // skipping the recomputation.
  for (int k : {3, 8, 16, 24, 30}) {
    CAPTURE(k);
    const geometry::SensorArray array = k % 3 == 0 ? triads(k / 3, 0.04) : test::single_axes(k, 0.04);
    for (int variant = 0; variant < 4; ++variant) {
      CAPTURE(variant);
      const SimOptions o = fused_kernel_options(variant, false), with_raw = fused_kernel_options(variant, true);
      const MonteCarlo mc(array, o);
      const SimSummary fused = mc.run_all();
      const MonteCarlo staged_mc(array, with_raw);
      DropRaw sink;
      const SimSummary staged = staged_mc.run_all({}, {}, &sink);
      CHECK(sink.epochs == 2 * 3080);
      CHECK(identical(fused, staged));
      CHECK(fused.saturated_samples == staged.saturated_samples);
      const double clipped = static_cast<double>(fused.saturated_samples) /
                             (2.0 * 3080.0 * static_cast<double>(fused.rows));
      CHECK(clipped > 0.002);
      CHECK(clipped < 0.15);
    }
  }
  // The kernel's state (ring, sums) is per thread and reset per trial: any thread count
  // gives the same bits.
  SimOptions one = fused_kernel_options(1, false), three = one;
  one.trials = three.trials = 7;
  one.threads = 1;
  three.threads = 3;
  const geometry::SensorArray array = triads(10, 0.04);
  CHECK(identical(simulate(array, one), simulate(array, three)));
}

TEST_CASE("monte_carlo: fused error is unbiased under sinusoidal motion with a perfect "
          "array, and the angle walk matches the ARW prediction (2.11)",
          "[sim][monte_carlo][motion]") {
  const geometry::SensorArray array = triads(2, 0.05);
  SimOptions o = quiet(20.0, 200);
  o.motion.kind = MotionKind::kSinusoid;
  o.motion.amplitude_deg = Eigen::Vector3d(30, 30, 0);
  o.motion.frequency_hz = 0.2;
  const SimSummary s = simulate(array, o);
  for (int i = 0; i < 3; ++i) {
    const Moments& m = s.fused[i].moments;
    // Mean of 800 000 iid samples: standard error sigma/sqrt(n); 4.4 of them.
    CHECK(std::abs(m.mean) < 4.4 * m.std / std::sqrt(static_cast<double>(m.count)));
    // ARW from the end angle of 200 trials: mean square has relative std sqrt(2/200) = 0.1,
    // so the ARW (its square root) 0.05; 4.4 of those (1e-5).
    CHECK(s.arw_from_angle_deg_rt_h(i) == Approx(s.arw_predicted_deg_rt_h(i)).epsilon(4.4 * 0.05));
  }
  // 0.05 deg/s / sqrt(2) at 100 Hz: ARW = 0.0354 * 0.1 * 60 = 0.212 deg/sqrt(h).
  CHECK(s.arw_predicted_deg_rt_h(0) == Approx(0.05 / std::sqrt(2.0) * 0.1 * 60.0));
}

TEST_CASE("monte_carlo: saturation clips at full scale and scale-factor errors show as "
          "motion-proportional error",
          "[sim][monte_carlo][motion]") {
  const geometry::SensorArray array = triads(1, 0.01);
  SimOptions o = quiet(1.0, 1);
  o.motion.kind = MotionKind::kConstant;
  o.motion.rate_dps = Eigen::Vector3d(2500, 0, 0);
  o.full_scale_dps = 2000;
  o.record_trials = 1;
  const SimSummary s = simulate(array, o);
  for (double e : s.series[0].channel_error_dps[0]) CHECK(e == Approx(-500.0));
  o.full_scale_dps = 1e9;
  o.motion.rate_dps = Eigen::Vector3d(100, 0, 0);
  o.errors.scale_factor_sigma = 0.01;
  o.trials = 300;
  o.record_trials = 0;
  const SimSummary t = simulate(array, o);
  // Per-trial scale error 1 % of 100 deg/s: across trials the channel error spreads by
  // ~1 deg/s (pooled std of 300 trials: standard error 1/sqrt(2*300) relative; 4.4 of it).
  CHECK(t.channels[0].moments.std == Approx(1.0).epsilon(4.4 / std::sqrt(600.0)));
}

TEST_CASE("monte_carlo: bad options are rejected naming the field", "[sim][monte_carlo]") {
  const geometry::SensorArray array = triads(1, 0.04);
  SimOptions o;
  o.trials = 0;
  CHECK_THROWS_WITH(MonteCarlo(array, o), Catch::Contains("trials"));
  o = SimOptions{};
  o.bias_method = BiasMethod::kMovingAverageCentred;
  o.window = 10;
  CHECK_THROWS_WITH(MonteCarlo(array, o), Catch::Contains("odd"));
  o = SimOptions{};
  o.errors.gm_tau_s = 0;
  CHECK_THROWS_WITH(MonteCarlo(array, o), Catch::Contains("gm_tau_s"));
  o = SimOptions{};
  o.motion.kind = MotionKind::kSeries;
  o.motion.series_dps.resize(10);
  CHECK_THROWS_WITH(MonteCarlo(array, o), Catch::Contains("series_dps"));
  o = SimOptions{};
  o.axis_errors.resize(2);
  CHECK_THROWS_WITH(MonteCarlo(array, o), Catch::Contains("axis_errors"));
  const MonteCarlo mc(array, SimOptions{});
  CHECK_THROWS_AS(mc.run(5, 2), InvalidInput);
}

TEST_CASE("monte_carlo: 10 triads, 1 h at 100 Hz, with bias walk and quantization run "
          "to completion with predicted 1-sigma",
          "[sim][monte_carlo][slow]") {
  // sigma/q = 1.43: the q^2/12 model is exact to ~1e-17 here (Widrow-Kollar bound).
  const geometry::SensorArray array = triads(10, 0.1);
  SimOptions o;
  o.duration_s = 3600.0;
  o.trials = 2;
  o.errors.bias_walk_dps_rt_s = 1e-5;
  o.bias_method = BiasMethod::kMovingAverageCausal;
  o.window = 101;
  const SimSummary s = simulate(array, o);
  for (int i = 0; i < 3; ++i) {
    const Interval ci = std_confidence_interval(s.simulated_sigma_dps(i),
                                                static_cast<double>(s.samples_per_channel - 1), 0.9999);
    // 99.99 % interval (1e-4 per axis). The walk adds (1e-5)^2/100 * 100*201/606 =
    // 3e-12 (deg/s)^2 to the channel variance: negligible.
    CHECK(ci.low <= s.predicted_sigma_dps(i));
    CHECK(s.predicted_sigma_dps(i) <= ci.high);
  }
}
