// The Kalman path of the Monte-Carlo engine (sim/filter_fusion.hpp): the WLS limit
// through the engine, the WLS path untouched, determinism, and predicted against
// simulated 1-sigma, lag and sine response, static and manoeuvring, correlated and
// uncorrelated noise, and the data sheet's Allan curves.
//
// Statistical checks: a between-trial comparison |s^2 - p^2| / se of T independent
// trials is about Student t with T - 1 degrees of freedom; with T = 40 the bound 4.6
// has a two-sided false-failure probability of 5e-5 per check (about 60 checks here:
// below 0.3 % for the file). Lags and sine ratios (means over T trials with their
// standard errors) use the same bound.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <vector>

#include <gyroarray/core/errors.hpp>
#include <gyroarray/geometry/platform.hpp>
#include <gyroarray/geometry/sensor.hpp>
#include <gyroarray/sim/monte_carlo.hpp>
#include <gyroarray/sim/serialize.hpp>

#include "support/sim_fixtures.hpp"

using namespace gyroarray;
using namespace gyroarray::sim;

namespace {
using gyroarray::sim::test::triads;

constexpr double kZ = 4.6;  // t_39, two-sided 5e-5

// Six single-axis gyros on a cone of half-angle 54.7356 deg (H^T H = 2 I) with sigmas
// 0.08 .. 0.13 deg/s.
geometry::SensorArray cone6() {
  std::vector<geometry::Sensor> s;
  Eigen::VectorXd sigma(6);
  for (int i = 0; i < 6; ++i) {
    const double az = 60.0 * i, el = 90.0 - 54.735610317245346;
    s.push_back(geometry::single_axis_az_el(az, el));
    sigma(i) = 0.08 + 0.01 * i;
  }
  return geometry::SensorArray(s, sigma);
}

SimOptions filter_base(double duration_s, std::int64_t trials) {
  SimOptions o = test::unquantized(duration_s, trials);
  o.seed = 14;
  return o;
}

FilterFusionOptions rw(double q) {
  FilterFusionOptions f;
  f.rate_model = FilterRateModel::kRandomWalk;
  f.q_rate_dps2_per_s = q;
  return f;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// The filter path's predicted sigma^2 sits on the simulated one within kZ standard errors.
void check_between(const PathSummary& p) {
  INFO(p.description << "; " << p.interval_method);
  REQUIRE(p.interval_method.find("between-trial") == 0);
  for (int a = 0; a < p.predicted_sigma_dps.size(); ++a) {
    const double s = p.simulated_sigma_dps(a), pr = p.predicted_sigma_dps(a), se = p.variance_se_dps2(a);
    INFO("axis " << a << ": simulated " << s << ", predicted " << pr << ", se(sigma^2) " << se);
    CHECK(std::abs(s * s - pr * pr) < kZ * se);
  }
}

}  // namespace

TEST_CASE("filter fusion: unconstrained rate without bias states is the WLS path to round-off, through the engine",
          "[sim][kalman][wls-limit]") {
  // No quantization: the filter's R carries q^2/12 I, the engine's WLS weights do not, so
  // with quantization and unequal R the two fusions weight differently by design.
  SimOptions o = filter_base(20.0, 6);
  o.common_mode_rho = 0.3;  // a full R through the filter's Cholesky too
  FilterFusionOptions f;
  f.rate_model = FilterRateModel::kUnconstrained;
  f.bias_model = FilterBiasModel::kNone;
  o.filter = f;
  const SimSummary s = MonteCarlo(triads(4, 0.04), o).run_all();
  REQUIRE(s.fusion);
  REQUIRE(s.fusion->filter);
  const PathSummary& k = *s.fusion->filter;
  CHECK(s.fusion->filter_states == 0);
  CHECK(k.interval_method == "chi-square (independent samples)");
  for (int a = 0; a < 3; ++a) {
    CHECK(k.simulated_sigma_dps(a) == Approx(s.simulated_sigma_dps(a)).epsilon(1e-12));
    CHECK(k.simulated_mean_dps(a) == Approx(s.fused[a].moments.mean).margin(1e-15));
    CHECK(k.predicted_sigma_dps(a) == Approx(s.predicted_sigma_dps(a)).epsilon(1e-12));
    CHECK(k.arw_deg_rt_h(a) == Approx(s.fusion->wls.arw_deg_rt_h(a)).epsilon(1e-12));
    CHECK(k.noise_bandwidth_hz(a) == Approx(50.0).epsilon(1e-9));
  }
}

TEST_CASE("filter fusion: the WLS path gives the same bits with and without the filter", "[sim][kalman]") {
  SimOptions o = filter_base(10.0, 5);
  o.errors.bias_walk_dps_rt_s = 1e-3;
  o.errors.gm_sigma_dps = 0.01;
  o.errors.gm_tau_s = 5.0;
  o.quantization = Quantization::kRound;
  o.bias_method = BiasMethod::kMovingAverageCausal;
  o.window = 51;
  o.motion.kind = MotionKind::kSinusoid;
  o.motion.amplitude_deg = Eigen::Vector3d(30.0, 10.0, 0.0);
  const geometry::SensorArray arr = triads(3, 0.04);
  const SimSummary plain = MonteCarlo(arr, o).run_all();
  o.filter = rw(2.0);
  o.datasheet = true;
  const SimSummary with = MonteCarlo(arr, o).run_all();
  REQUIRE(!plain.fusion);
  REQUIRE(with.fusion);
  for (int r = 0; r < plain.rows; ++r) {
    CHECK(same_bits(plain.channels[r].moments.variance, with.channels[r].moments.variance));
    CHECK(same_bits(plain.channels[r].moments.mean, with.channels[r].moments.mean));
  }
  for (int a = 0; a < 3; ++a) {
    CHECK(same_bits(plain.simulated_sigma_dps(a), with.simulated_sigma_dps(a)));
    CHECK(same_bits(plain.predicted_sigma_dps(a), with.predicted_sigma_dps(a)));
    CHECK(same_bits(plain.fused[a].moments.kurtosis, with.fused[a].moments.kurtosis));
    CHECK(same_bits(plain.arw_from_angle_deg_rt_h(a), with.arw_from_angle_deg_rt_h(a)));
  }
}

TEST_CASE("filter fusion: 1 and 2 threads and a split run give bit-identical filter results and data sheets",
          "[sim][kalman][determinism]") {
  SimOptions o = filter_base(8.0, 7);
  o.trials_per_chunk = 2;
  o.errors.bias_walk_dps_rt_s = 2e-3;
  o.common_mode_rho = 0.2;
  o.motion.kind = MotionKind::kSinusoid;
  o.motion.amplitude_deg = Eigen::Vector3d(20.0, 0.0, 5.0);
  o.motion.frequency_hz = 0.5;
  o.filter = rw(1.0);
  o.datasheet = true;
  const geometry::SensorArray arr = triads(3, 0.05);
  o.threads = 1;
  const MonteCarlo one(arr, o);
  const SimSummary a = one.run_all();
  o.threads = 2;
  const MonteCarlo two(arr, o);
  const SimSummary b = two.run_all();
  // A split run through the wire format (as MPI ranks and checkpoints do).
  TrialSet split = deserialize_trial_set(serialize_trial_set(two.run(0, 3)));
  split.merge(deserialize_trial_set(serialize_trial_set(two.run(3, 7))));
  const SimSummary c = two.summarize(split);
  for (const SimSummary* x : {&b, &c}) {
    const PathSummary &p = *a.fusion->filter, &q = *x->fusion->filter;
    for (int i = 0; i < 3; ++i) {
      CHECK(same_bits(p.simulated_sigma_dps(i), q.simulated_sigma_dps(i)));
      CHECK(same_bits(p.simulated_mean_dps(i), q.simulated_mean_dps(i)));
      CHECK(same_bits(p.lag_sim_s(i), q.lag_sim_s(i)));
      CHECK(same_bits(p.arw_from_angle_deg_rt_h(i), q.arw_from_angle_deg_rt_h(i)));
    }
    CHECK(same_bits(p.ratio_sim(0), q.ratio_sim(0)));
    const auto& da = p.datasheet->axes[0].simulated.points;
    const auto& db = q.datasheet->axes[0].simulated.points;
    REQUIRE(da.size() == db.size());
    for (std::size_t j = 0; j < da.size(); ++j) CHECK(same_bits(da[j].variance, db[j].variance));
    CHECK(same_bits(a.fusion->single->axes[0].simulated.points[3].variance,
                    x->fusion->single->axes[0].simulated.points[3].variance));
  }
}

TEST_CASE("filter fusion: static, uncorrelated white noise and bias walk: predicted 1-sigma over the run "
          "(common-mode drift included) matches the simulation",
          "[sim][kalman][statistics]") {
  SimOptions o = filter_base(30.0, 40);
  o.errors.bias_walk_dps_rt_s = 5e-3;
  o.filter = rw(0.5);
  const SimSummary s = MonteCarlo(cone6(), o).run_all();
  const PathSummary& k = *s.fusion->filter;
  check_between(k);
  // The unobservable common mode is a term of its own and grows like a random walk:
  // over T = 30 s its rms is about K_cm sqrt(T / 2).
  REQUIRE(k.common_mode_k_dps_rt_s.size() == 3);
  for (int a = 0; a < 3; ++a) {
    CHECK(k.common_mode_k_dps_rt_s(a) > 0.0);
    CHECK(k.common_mode_sigma_dps(a) == Approx(k.common_mode_k_dps_rt_s(a) * std::sqrt(15.0)).epsilon(0.01));
  }
  CHECK(s.fusion->undetectable == 3);
  // The filter narrows the bandwidth and lowers the per-sample 1-sigma, not the ARW.
  for (int a = 0; a < 3; ++a) {
    CHECK(k.noise_bandwidth_hz(a) < 50.0);
    CHECK(k.arw_deg_rt_h(a) == Approx(s.fusion->wls.arw_deg_rt_h(a)).epsilon(1e-6));
    CHECK(k.apparent_arw_deg_rt_h(a) < k.arw_deg_rt_h(a));
  }
}

TEST_CASE("filter fusion: static, correlated white noise (common mode) and Gauss-Markov biases, quantized",
          "[sim][kalman][statistics]") {
  SimOptions o = filter_base(20.0, 40);
  o.common_mode_rho = 0.4;
  o.errors.gm_sigma_dps = 0.02;
  o.errors.gm_tau_s = 2.0;
  o.quantization = Quantization::kRound;
  o.quant_step_dps = 0.01;
  o.filter = rw(1.0);
  const SimSummary s = MonteCarlo(triads(4, 0.05), o).run_all();
  check_between(*s.fusion->filter);
  CHECK(s.fusion->undetectable == 0);
}

TEST_CASE("filter fusion: sine manoeuvre, second-order rate model, bias walk and turn-on spread: "
          "1-sigma, lag and amplitude ratio as predicted",
          "[sim][kalman][statistics]") {
  SimOptions o = filter_base(20.0, 40);
  o.errors.bias_walk_dps_rt_s = 2e-3;
  o.errors.bias_sigma_dps = 0.05;  // not removed (bias none): a constant truth state
  o.motion.kind = MotionKind::kSinusoid;
  o.motion.amplitude_deg = Eigen::Vector3d(20.0, 0.0, 8.0);
  o.motion.frequency_hz = 1.0;
  FilterFusionOptions f;
  f.rate_model = FilterRateModel::kSecondOrder;
  f.q_acc_dpss2_per_s = 50.0;
  o.filter = f;
  const SimSummary s = MonteCarlo(triads(3, 0.04), o).run_all();
  const PathSummary& k = *s.fusion->filter;
  check_between(k);
  REQUIRE(k.tracking);
  REQUIRE(k.sine);
  for (int a : {0, 2}) {
    INFO("axis " << a);
    CHECK(std::abs(k.lag_sim_s(a) - k.lag_pred_s(a)) < kZ * k.lag_se_s(a));
    CHECK(std::abs(k.ratio_sim(a) - k.ratio_pred(a)) < kZ * k.ratio_se(a));
    CHECK(std::abs(k.phase_sim_deg(a) - k.phase_pred_deg(a)) < kZ * k.phase_se_deg(a));
    // Over the run the sine response is the steady-state G(f) (start-up aside).
    CHECK(k.ratio_pred(a) == Approx(k.steady_ratio(a)).epsilon(2e-3));
    CHECK(k.lag_pred_s(a) == Approx(k.steady_lag_s(a)).epsilon(0.02));
    CHECK(k.lag_pred_s(a) > 0.0);
  }
  // The WLS path has no lag (per-sample fusion, bias none).
  CHECK(std::abs(s.fusion->wls.lag_pred_s(0)) < 1e-12);
  CHECK(std::abs(s.fusion->wls.lag_sim_s(0)) < kZ * s.fusion->wls.lag_se_s(0));
}

TEST_CASE("filter fusion: file motion (a rate series), random-walk rate, known bias, correlated array: "
          "1-sigma and lag as predicted",
          "[sim][kalman][statistics]") {
  SimOptions o = filter_base(15.0, 40);
  o.errors.bias_walk_dps_rt_s = 1e-3;
  o.errors.bias_sigma_dps = 0.5;
  o.bias_method = BiasMethod::kKnown;
  o.motion.kind = MotionKind::kSeries;
  for (int k = 0; k < 1500; ++k) {
    const double t = k / 100.0;
    o.motion.series_dps.emplace_back(40.0 * std::sin(0.7 * t) + 10.0 * std::sin(3.1 * t), 15.0 * std::cos(1.3 * t), 0.0);
  }
  o.filter = rw(20.0);
  geometry::SensorArray arr = triads(3, 0.04);
  arr.set_correlation(0, 4, 0.5);
  arr.set_correlation(2, 7, -0.3);
  const SimSummary s = MonteCarlo(arr, o).run_all();
  const PathSummary& k = *s.fusion->filter;
  check_between(k);
  for (int a : {0, 1}) {
    INFO("axis " << a);
    CHECK(std::abs(k.lag_sim_s(a) - k.lag_pred_s(a)) < kZ * k.lag_se_s(a));
    CHECK(k.lag_pred_s(a) > 0.0);
  }
}

TEST_CASE("filter fusion: calibration window on the WLS path; the filter runs through it and reports the same epochs",
          "[sim][kalman][statistics]") {
  SimOptions o = filter_base(20.0, 40);
  o.bias_method = BiasMethod::kCalibrationWindow;
  o.calibration_s = 5.0;
  o.errors.bias_sigma_dps = 0.3;
  o.errors.gm_sigma_dps = 0.01;
  o.errors.gm_tau_s = 20.0;
  o.motion.kind = MotionKind::kSinusoid;
  o.motion.amplitude_deg = Eigen::Vector3d(30.0, 0.0, 0.0);
  o.motion.frequency_hz = 0.2;
  o.filter = rw(1.0);
  const SimSummary s = MonteCarlo(triads(4, 0.04), o).run_all();
  CHECK(s.fusion->filter->simulated_sigma_dps.size() == 3);
  check_between(*s.fusion->filter);
  CHECK(s.samples_per_channel == 2000u * 40u);
}

TEST_CASE("filter fusion: the time-varying filter converges to the steady-state prediction on long runs",
          "[sim][kalman][statistics]") {
  SimOptions o = filter_base(40.0, 40);
  o.errors.bias_walk_dps_rt_s = 3e-3;
  FilterFusionOptions f = rw(2.0);
  f.gain = FilterGain::kTimeVarying;
  o.filter = f;
  const SimSummary s = MonteCarlo(triads(2, 0.04), o).run_all();
  check_between(*s.fusion->filter);
  CHECK_THAT(s.fusion->filter->terms[0].assumption, Catch::Contains("time-varying"));
}

TEST_CASE("filter fusion: data sheet of a six-gyro axial array: predicted Allan curves of one gyro, WLS and "
          "the filter sit on the trial-averaged simulated ones",
          "[sim][kalman][datasheet]") {
  std::vector<geometry::Sensor> s;
  for (int i = 0; i < 6; ++i) s.push_back(geometry::single_axis_along(Eigen::Vector3d::UnitX()));
  const geometry::SensorArray arr(s, 0.5, geometry::Dimension::kAxial);
  SimOptions o = filter_base(60.0, 40);
  o.errors.bias_walk_dps_rt_s = 4e-3;
  o.errors.gm_sigma_dps = 0.03;
  o.errors.gm_tau_s = 3.0;
  o.filter = rw(0.2);
  o.datasheet = true;
  const SimSummary r = MonteCarlo(arr, o).run_all();
  REQUIRE(r.fusion->single);
  const Datasheet* sheets[3] = {&*r.fusion->single, &*r.fusion->wls.datasheet, &*r.fusion->filter->datasheet};
  for (const Datasheet* ds : sheets) {
    INFO(ds->label);
    const DatasheetAxis& ax = ds->axes[0];
    REQUIRE(ax.predicted_adev_dps.size() == ax.simulated.points.size());
    // Points up to tau = T/8 (the last ones rest on few terms and are far from Gaussian).
    for (std::size_t j = 0; j < ax.simulated.points.size(); ++j) {
      const AllanPoint& p = ax.simulated.points[j];
      if (p.tau_s > 60.0 / 8) break;
      INFO("tau " << p.tau_s << ": simulated " << p.deviation << " +- " << ax.simulated_adev_se_dps[j]
                  << ", predicted " << ax.predicted_adev_dps[j]);
      CHECK(std::abs(p.deviation - ax.predicted_adev_dps[j]) < kZ * ax.simulated_adev_se_dps[j]);
    }
    REQUIRE(ax.fit);
    // The raw gyro and the WLS output are white at short tau; the filter's output is
    // low-passed there, which the five-term model does not describe (its fit may not
    // identify N: the predicted white density is the data sheet's ARW).
    if (ds != &*r.fusion->filter->datasheet) CHECK(ax.fit->identified(NoiseTerm::kN));
  }
  // One gyro's ARW is sigma sqrt(dt) x 60; the array's is sqrt(6) lower for WLS and the filter.
  CHECK(r.fusion->single->axes[0].arw_deg_rt_h == Approx(0.5 * 0.1 * 60.0).epsilon(1e-12));
  CHECK(r.fusion->wls.datasheet->axes[0].arw_deg_rt_h == Approx(3.0 / std::sqrt(6.0)).epsilon(1e-12));
  CHECK(r.fusion->filter->datasheet->axes[0].arw_deg_rt_h >= r.fusion->wls.datasheet->axes[0].arw_deg_rt_h * (1 - 1e-9));
  CHECK(r.fusion->filter->datasheet->axes[0].f_3db_hz < 50.0);
}

TEST_CASE("filter fusion: bad filter settings are errors naming the key", "[sim][kalman][errors]") {
  SimOptions o = filter_base(1.0, 1);
  FilterFusionOptions f = rw(0.0);
  o.filter = f;
  CHECK_THROWS_WITH(MonteCarlo(triads(3, 0.04), o), Catch::StartsWith("fusion.q_rate_dps2_per_s: expected > 0"));
  f.rate_model = FilterRateModel::kSecondOrder;
  f.q_acc_dpss2_per_s = -1.0;
  o.filter = f;
  CHECK_THROWS_WITH(MonteCarlo(triads(3, 0.04), o), Catch::StartsWith("fusion.q_acc_dpss2_per_s"));
}
