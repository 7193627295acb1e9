// White noise plus a rate random walk from one normal per sample (the innovations form,
// docs/sim.md section 1). Two kinds of check:
// - the recursion it documents, against an independent evaluation of the same formulas
//   from the white stream's normals (sim/random.hpp), with the Riccati recursion run to
//   the end instead of frozen where it converges (so the two agree to ~1e-11, not to the
//   bit); for one class (one value per epoch), several classes and a row without a walk
//   (a table per epoch and row), the epoch-major path (motion), and a run longer than the
//   precomputed table whose recursion has not converged (continued by the trial);
// - the covariance of the process: Var x_t = r + q (t + 1) and Cov(x_s, x_t) =
//   q (min(s, t) + 1), the model of section 1, within stated false-failure probabilities.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <vector>

#include <gyroarray/sim/monte_carlo.hpp>
#include <gyroarray/sim/random.hpp>

#include "support/sim_fixtures.hpp"

using namespace gyroarray;
using namespace gyroarray::sim;

namespace {

// x_t of one row from the documented formulas: P_0 = q; F = P + r, a = sqrt(F),
// k = P / a; x_t = m + a z_t, m <- m + k z_t; P <- P r / F + q (never frozen).
std::vector<double> innovations_oracle(const SimOptions& o, std::int64_t trial, int sensor, int axis,
                                       double sigma, double walk_dps_rt_s, std::size_t count) {
  std::vector<float> z(count);
  fill_normals({o.seed, static_cast<std::uint32_t>(trial), stream_id(StreamKind::kWhite, sensor, axis)}, 0, count,
               z.data());
  const double step = walk_dps_rt_s * std::sqrt(1.0 / o.rate_hz);
  const double q = step * step, r = sigma * sigma;
  double P = q, m = 0.0;
  std::vector<double> x(count);
  for (std::size_t t = 0; t < count; ++t) {
    const double F = P + r, a = std::sqrt(F), k = q > 0.0 ? P / a : 0.0;
    x[t] = m + a * static_cast<double>(z[t]);
    m += k * static_cast<double>(z[t]);
    P = q > 0.0 ? P * r / F + q : 0.0;
  }
  return x;
}

// Largest |simulated - oracle| over the rows of trial 0, relative to sigma.
double worst_relative(const SimOptions& o, const std::vector<double>& sigma, const std::vector<double>& walk) {
  const geometry::SensorArray array = test::triads(1, 1.0).with_white_sigmas(Eigen::Vector3d(sigma[0], sigma[1], sigma[2]));
  const SimSummary s = simulate(array, o);
  REQUIRE(s.series.size() == 1);
  REQUIRE(s.series[0].first_epoch == 0);
  double worst = 0.0;
  for (int r = 0; r < 3; ++r) {
    const std::vector<double>& sim = s.series[0].channel_error_dps[static_cast<std::size_t>(r)];
    const std::vector<double> want = innovations_oracle(o, 0, 0, r, sigma[static_cast<std::size_t>(r)],
                                                        walk[static_cast<std::size_t>(r)], sim.size());
    for (std::size_t t = 0; t < sim.size(); ++t)
      worst = std::max(worst, std::fabs(sim[t] - want[t]) / sigma[static_cast<std::size_t>(r)]);
  }
  return worst;
}

SimOptions raw_options(double rate_hz, double duration_s) {
  SimOptions o = test::unquantized(duration_s, 1);
  o.rate_hz = rate_hz;
  o.record_trials = 1;
  o.threads = 1;
  o.seed = 20261224;
  return o;
}

}  // namespace

TEST_CASE("walk innovations form: the documented recursion, for every way the coefficients are laid out",
          "[sim][monte_carlo][walk]") {
  SECTION("one class: one value per epoch, converged after 5989 epochs, then one per row") {
    SimOptions o = raw_options(100.0, 200.0);  // 20 000 epochs
    o.errors.bias_walk_dps_rt_s = 1e-3;        // step 1e-4, sigma 0.04: k / a -> 0.0025
    CHECK(worst_relative(o, {0.04, 0.04, 0.04}, {1e-3, 1e-3, 1e-3}) < 1e-9);
  }
  SECTION("two classes and a row without a walk: a table per epoch and row") {
    SimOptions o = raw_options(100.0, 100.0);
    o.axis_errors.assign(3, AxisErrors{});
    o.axis_errors[0].bias_walk_dps_rt_s = 2e-2;
    o.axis_errors[2].bias_walk_dps_rt_s = 3e-3;
    CHECK(worst_relative(o, {0.04, 0.05, 0.03}, {2e-2, 0.0, 3e-3}) < 1e-9);
  }
  SECTION("the epoch-major path (a constant body rate of zero) gives the same") {
    SimOptions o = raw_options(100.0, 100.0);
    o.axis_errors.assign(3, AxisErrors{});
    o.axis_errors[0].bias_walk_dps_rt_s = 2e-2;
    o.axis_errors[2].bias_walk_dps_rt_s = 3e-3;
    o.motion.kind = MotionKind::kConstant;
    CHECK(worst_relative(o, {0.04, 0.05, 0.03}, {2e-2, 0.0, 3e-3}) < 1e-9);
  }
  SECTION("past the precomputed table (2^18 epochs), a recursion not yet converged") {
    SimOptions o = raw_options(1000.0, 300.0);  // 300 000 epochs
    o.errors.bias_walk_dps_rt_s = 1e-5;         // k / a ~ 1.1e-5: converges after ~1.5 M epochs
    CHECK(worst_relative(o, {0.03, 0.03, 0.03}, {1e-5, 1e-5, 1e-5}) < 1e-9);
  }
}

TEST_CASE("walk innovations form: the covariance of white noise plus a walk from its start",
          "[sim][monte_carlo][walk][statistics]") {
  // 20 triads (60 rows) x 150 trials = 9000 independent series of 64 epochs; a strong
  // walk (q = r / 4) so that both terms matter. Each of the 6 checks is |z| < 4.5 for an
  // estimate with its normal-theory standard error (two-sided 6.8e-6 each, 4e-5 in all).
  SimOptions o = test::unquantized(0.64, 150);
  o.rate_hz = 100.0;
  o.record_trials = 150;
  const double sigma = 0.04, step = 0.02;
  o.errors.bias_walk_dps_rt_s = step / std::sqrt(0.01);
  const SimSummary s = simulate(test::triads(20, sigma), o);
  const double q = step * step, r = sigma * sigma;
  const auto cov = [&](std::size_t a, std::size_t b) {
    double sum = 0.0;
    double n = 0.0;
    for (const TimeSeries& ts : s.series)
      for (const std::vector<double>& x : ts.channel_error_dps) {
        sum += x[a] * x[b];
        n += 1.0;
      }
    return std::make_pair(sum / n, n);
  };
  const auto model = [&](std::size_t a, std::size_t b) { return q * static_cast<double>(std::min(a, b) + 1) + (a == b ? r : 0.0); };
  for (const auto& [a, b] : std::vector<std::pair<std::size_t, std::size_t>>{{0, 0}, {7, 7}, {63, 63}, {0, 63}, {31, 63}, {62, 63}}) {
    const auto [c, n] = cov(a, b);
    const double want = model(a, b);
    const double se = std::sqrt((model(a, a) * model(b, b) + want * want) / n);  // of a mean of x_a x_b
    INFO("epochs " << a << ", " << b << ": " << c << " against " << want << " (se " << se << ")");
    CHECK(std::fabs(c - want) < 4.5 * se);
  }
}
