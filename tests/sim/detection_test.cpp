// Fault detection in the Monte-Carlo engine (sim/detection.hpp): simulated false-alarm and
// detection rates on their closed forms (chi-square, non-central chi-square), delays,
// isolation, reconfiguration, CUSUM run lengths, and that detection only observes.
//
// Statistical checks: a closed form must lie inside the Clopper-Pearson interval of the
// simulated rate at confidence 1 - 1e-6 (false-failure probability at most 1e-6 per
// check, exact for every sample size); means within 5 standard errors (6e-7 per check).
// About 40 checks here: below 5e-5 in all.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <vector>

#include <gyroarray/core/distributions.hpp>
#include <gyroarray/core/errors.hpp>
#include <gyroarray/fdi/cusum.hpp>
#include <gyroarray/fdi/detection_performance.hpp>
#include <gyroarray/geometry/platform.hpp>
#include <gyroarray/geometry/sensor.hpp>
#include <gyroarray/sim/monte_carlo.hpp>

using namespace gyroarray;
using namespace gyroarray::sim;

namespace {

constexpr double kConfidence = 1.0 - 1e-6;

geometry::SensorArray dodecahedral_six(double sigma) {
  const double p = 0.5 * (1.0 + std::sqrt(5.0));
  const Eigen::Vector3d v[6] = {{0, 1, p}, {0, -1, p}, {1, p, 0}, {-1, p, 0}, {p, 0, 1}, {-p, 0, 1}};
  std::vector<geometry::Sensor> s;
  for (const auto& d : v) s.push_back(geometry::single_axis_along(d));
  return geometry::SensorArray(s, sigma);
}

geometry::SensorArray cone_six(double sigma) {
  std::vector<geometry::Sensor> s;
  for (int i = 0; i < 6; ++i) s.push_back(geometry::single_axis_az_el(60.0 * i, 90.0 - 54.7356103172));
  return geometry::SensorArray(s, sigma);
}

geometry::SensorArray twin_triads(double sigma) {
  return geometry::SensorArray({geometry::triad_from_rotation(Eigen::Matrix3d::Identity()),
                                geometry::triad_from_rotation(Eigen::Matrix3d::Identity())},
                               sigma);
}

SimOptions white(double duration_s, std::int64_t trials, fdi::DetectionTest test, double pfa, int window = 10,
                 bool detect = true) {
  SimOptions o;
  o.duration_s = duration_s;
  o.trials = trials;
  o.quantization = Quantization::kNone;
  DetectionOptions d;
  d.detector.test = test;
  d.detector.false_alarm_probability = pfa;
  d.detector.window_samples = window;
  if (detect) o.detection = d;
  return o;
}

FaultSpec step(int sensor, int axis, double start_s, double magnitude) {
  FaultSpec f;
  f.kind = FaultKind::kStep;
  f.sensor = sensor;
  f.axis = axis;
  f.start_s = start_s;
  f.magnitude = magnitude;
  return f;
}

// The closed form lies in the Clopper-Pearson interval at kConfidence of the counts.
void check_rate(const Proportion& simulated, double closed_form) {
  const Proportion wide = clopper_pearson(simulated.successes, simulated.trials, kConfidence);
  INFO("simulated " << simulated.rate << " of " << simulated.trials << ", closed form " << closed_form
                    << ", interval [" << wide.low << ", " << wide.high << "]");
  CHECK(wide.low <= closed_form);
  CHECK(closed_form <= wide.high);
}

}  // namespace

TEST_CASE("detection: Clopper-Pearson intervals are exact binomial bounds", "[sim][detection]") {
  // k = 0 and k = n have the closed forms 1 - (alpha/2)^(1/n) and (alpha/2)^(1/n).
  const Proportion zero = clopper_pearson(0, 50, 0.95);
  CHECK(zero.low == 0.0);
  CHECK(zero.high == Approx(1.0 - std::pow(0.025, 1.0 / 50)).epsilon(1e-12));
  const Proportion all = clopper_pearson(50, 50, 0.95);
  CHECK(all.low == Approx(std::pow(0.025, 1.0 / 50)).epsilon(1e-12));
  CHECK(all.high == 1.0);
  // Interior: the bounds solve P(X >= k | low) = P(X <= k | high) = alpha / 2.
  const Proportion mid = clopper_pearson(7, 40, 0.9);
  CHECK(core::beta_inc(7, 34, mid.low) == Approx(0.05).epsilon(1e-10));
  CHECK(core::beta_inc(8, 33, mid.high) == Approx(0.95).epsilon(1e-10));
  CHECK(std::isnan(clopper_pearson(0, 0).rate));
}

TEST_CASE("detection: per-sample and window false alarms sit on the chi-square P_fa, at every "
          "operating-characteristic threshold", "[sim][detection]") {
  const geometry::SensorArray array = dodecahedral_six(0.04);
  SimOptions o = white(20.0, 100, fdi::DetectionTest::kPerSample, 0.01);  // 200 000 decisions
  const SimSummary s = MonteCarlo(array, o).run_all();
  REQUIRE(s.detection);
  const DetectionSummary& d = *s.detection;
  CHECK(d.decisions_independent);
  CHECK(d.false_alarm.simulated.trials == 200000u);
  CHECK(d.threshold == Approx(core::chi2_quantile(0.99, 3)).epsilon(1e-12));
  check_rate(d.false_alarm.simulated, 0.01);
  REQUIRE(d.roc.size() == 4);
  for (const RocPoint& p : d.roc) check_rate(p.false_alarm, p.false_alarm_design);
  CHECK(!d.has_fault);

  // Window test, W = 8: the Clopper-Pearson interval counts non-overlapping windows only.
  SimOptions w = white(20.0, 100, fdi::DetectionTest::kSlidingWindow, 0.01, 8);
  const DetectionSummary dw = *MonteCarlo(array, w).run_all().detection;
  CHECK(dw.false_alarm.simulated.trials == 100u * 250u);  // every 8th of the 1993 ready decisions
  CHECK(dw.threshold == Approx(core::chi2_quantile(0.99, 24)).epsilon(1e-12));
  check_rate(dw.false_alarm.simulated, 0.01);
  for (const RocPoint& p : dw.roc) check_rate(p.false_alarm, p.false_alarm_design);
}

TEST_CASE("detection: a step is detected per decision with the non-central chi-square probability",
          "[sim][detection]") {
  const geometry::SensorArray array = dodecahedral_six(0.04);
  // A step on sensor 4 sized for P_d = 0.5 per sample at P_fa = 1e-3: lambda solves
  // F_ncx2(T; 3, lambda) = 0.5 and f = sqrt(lambda) / ||s||, ||s|| = 1 / (sqrt 2 sigma).
  const double T = fdi::chi2_threshold(1e-3, 3);
  const double lambda = core::ncx2_noncentrality_for_cdf(T, 3, 0.5);
  const double f = std::sqrt(lambda) * std::sqrt(2.0) * 0.04;
  SimOptions o = white(11.0, 40, fdi::DetectionTest::kPerSample, 1e-3);
  o.faults = {step(3, 0, 1.0, f)};
  const DetectionSummary d = *MonteCarlo(array, o).run_all().detection;
  REQUIRE(d.has_fault);
  CHECK(d.noncentrality == Approx(lambda).epsilon(1e-9));
  CHECK(d.detection.closed_form == Approx(0.5).epsilon(1e-9));
  CHECK(d.detection.simulated.trials == 40u * 1000u);
  check_rate(d.detection.simulated, d.detection.closed_form);
  check_rate(d.missed_detection.simulated, d.missed_detection.closed_form);
  for (const RocPoint& p : d.roc) check_rate(p.detection, p.detection_closed_form);
  CHECK(d.fault_size_sigma == Approx(f / 0.04).epsilon(1e-12));

  // Window test, W = 5: lambda = 5 f^2 ||s||^2 with 15 degrees of freedom.
  SimOptions w = white(11.0, 40, fdi::DetectionTest::kSlidingWindow, 1e-3, 5);
  const double fw = 0.45 * f;
  w.faults = {step(3, 0, 1.0, fw)};
  const DetectionSummary dw = *MonteCarlo(array, w).run_all().detection;
  const double lw = 5.0 * fw * fw / (2.0 * 0.04 * 0.04);
  CHECK(dw.noncentrality == Approx(lw).epsilon(1e-9));
  CHECK(dw.detection.closed_form ==
        Approx(fdi::detection_probability(fdi::chi2_threshold(1e-3, 15), 15, lw)).epsilon(1e-12));
  CHECK(dw.detection.simulated.trials == 40u * 200u);  // full windows in the fault, every 5th
  check_rate(dw.detection.simulated, dw.detection.closed_form);
}

TEST_CASE("detection: the per-sample delay is geometric with mean (1 - P_d) / P_d samples",
          "[sim][detection]") {
  const geometry::SensorArray array = dodecahedral_six(0.04);
  const double T = fdi::chi2_threshold(1e-3, 3);
  const double f = std::sqrt(core::ncx2_noncentrality_for_cdf(T, 3, 0.75)) * std::sqrt(2.0) * 0.04;  // P_d = 0.25
  SimOptions o = white(1.5, 3000, fdi::DetectionTest::kPerSample, 1e-3);
  o.faults = {step(1, 0, 0.5, f)};
  const DetectionSummary d = *MonteCarlo(array, o).run_all().detection;
  const double p = 0.25;
  CHECK(d.delay_closed_form_s == Approx((1 - p) / p / 100.0).epsilon(1e-9));
  // Mean of a geometric delay censored at 100 samples: P(not detected) = 0.75^100 ~ 3e-13.
  CHECK(d.detected_trials.successes == 3000u);
  const double se = std::sqrt(1 - p) / p / 100.0 / std::sqrt(3000.0);
  CHECK(std::abs(d.delay_mean_s - d.delay_closed_form_s) < 5.0 * se);
}

TEST_CASE("detection: isolation and reconfiguration on the dodecahedral six; the fused error after "
          "removal meets the reduced array's covariance", "[sim][detection]") {
  const geometry::SensorArray array = dodecahedral_six(0.04);
  SimOptions o = white(5.0, 200, fdi::DetectionTest::kPerSample, 1e-3);
  o.faults = {step(2, 0, 1.0, 0.7)};
  const SimSummary s = MonteCarlo(array, o).run_all();
  const DetectionSummary& d = *s.detection;
  CHECK(d.detected_trials.successes == 200u);
  // 0.7 deg/s is 12.4 sigma of the normalised projection; the runner-up row differs by
  // (1 - 1/sqrt 5) of that: isolation fails with probability below 1e-6 per trial.
  CHECK(d.correct_isolation.successes == 200u);
  CHECK(d.ambiguous_isolations == 0u);
  REQUIRE(d.fused.size() == 5);
  const FusedErrorSet& full = d.fused[0];
  const FusedErrorSet& rec = d.fused[3];
  const Eigen::MatrixXd F = s.analysis.fusion;
  for (int i = 0; i < 3; ++i) {
    // The full array carries the fault through its fusion: mean F(i, 2) f.
    const Moments& m = full.axes[static_cast<std::size_t>(i)];
    CHECK(std::abs(m.mean - F(i, 2) * 0.7) < 5.0 * m.std / std::sqrt(static_cast<double>(m.count)));
    // Without sensor 3 the error is unbiased with the reduced covariance: the sample
    // variance over n independent samples has relative sd sqrt(2 / (n - 1)).
    const Moments& r = rec.axes[static_cast<std::size_t>(i)];
    const double sig = d.predicted_reconfigured_sigma_dps(i);
    CHECK(std::abs(r.mean) < 5.0 * sig / std::sqrt(static_cast<double>(r.count)));
    CHECK(std::abs(r.variance / (sig * sig) - 1.0) < 5.0 * std::sqrt(2.0 / static_cast<double>(r.count - 1)));
  }
  // Loss of one of the six: trace 2 sigma^2 (Sherman-Morrison on the tight frame).
  CHECK(d.predicted_reconfigured_sigma_dps.squaredNorm() == Approx(2.0 * 0.04 * 0.04).epsilon(1e-10));
  CHECK(d.predicted_reconfigured_trace_dps2 == Approx(2.0 * 0.04 * 0.04).epsilon(1e-10));
  CHECK(d.predicted_trace_dps2 == Approx(1.5 * 0.04 * 0.04).epsilon(1e-10));
  // Simulated trace from about 80 000 samples per axis: each variance within ~0.5 % (1 sd).
  CHECK(std::abs(d.simulated_reconfigured_trace_dps2 / d.predicted_reconfigured_trace_dps2 - 1.0) < 0.05);
  CHECK(d.isolation_possible);
}

TEST_CASE("detection: a step of the predicted minimum detectable size is detected with probability "
          "1 - P_md (non-central chi-square)", "[sim][detection]") {
  // The dodecahedral six at P_fa = 1e-3 and P_md = 1e-2: the closed-form minimum
  // detectable step of a row is sqrt(lambda) / ||s_i|| with F_ncx2(T; 3, lambda) = P_md.
  const geometry::SensorArray array = dodecahedral_six(0.04);
  SimOptions probe = white(2.0, 1, fdi::DetectionTest::kPerSample, 1e-3);
  probe.detection->missed_detection_probability = 1e-2;
  const DetectionSummary p = *MonteCarlo(array, probe).run_all().detection;
  const double mdf = p.mdf_dps(4);
  CHECK(mdf == Approx(std::sqrt(core::ncx2_noncentrality_for_cdf(fdi::chi2_threshold(1e-3, 3), 3, 1e-2)) *
                      std::sqrt(2.0) * 0.04)
                   .epsilon(1e-9));
  SimOptions o = probe;
  o.duration_s = 11.0;
  o.trials = 40;
  o.faults = {step(4, 0, 1.0, mdf)};
  const DetectionSummary d = *MonteCarlo(array, o).run_all().detection;
  CHECK(d.detection.closed_form == Approx(0.99).epsilon(1e-9));
  CHECK(d.detection.simulated.trials == 40u * 1000u);
  check_rate(d.detection.simulated, 0.99);
  check_rate(d.missed_detection.simulated, 0.01);
}

TEST_CASE("detection: co-located triads detect a fault but every isolation is ambiguous",
          "[sim][detection]") {
  const geometry::SensorArray array = twin_triads(0.04);
  SimOptions o = white(2.0, 50, fdi::DetectionTest::kPerSample, 1e-3);
  o.faults = {step(1, -1, 0.5, 1.0)};
  const DetectionSummary d = *MonteCarlo(array, o).run_all().detection;
  CHECK(d.detected_trials.successes == 50u);
  CHECK(d.ambiguous_isolations == 50u);
  // Reported as impossible, not as a rate; no trial is reconfigured.
  CHECK(!d.isolation_possible);
  CHECK_THAT(d.isolation_impossible_reason, Catch::Contains("sensor 2") && Catch::Contains("parallel to sensor 1's"));
  REQUIRE(d.fused.size() == 5);
  CHECK(d.fused[3].axes[0].count == 0u);

  // A tetrahedron of four single-axis gyros has one parity dimension: every normalised
  // column is parallel to every other, so no fault is isolable either.
  std::vector<geometry::Sensor> tet;
  for (const Eigen::Vector3d& v : {Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(1, -1, -1), Eigen::Vector3d(-1, 1, -1),
                                   Eigen::Vector3d(-1, -1, 1)})
    tet.push_back(geometry::single_axis_along(v));
  SimOptions t = white(2.0, 30, fdi::DetectionTest::kPerSample, 1e-3);
  t.faults = {step(2, 0, 0.5, 1.0)};
  const DetectionSummary dt = *MonteCarlo(geometry::SensorArray(tet, 0.04), t).run_all().detection;
  CHECK(dt.parity_dof == 1);
  CHECK(dt.detected_trials.successes == 30u);
  CHECK(!dt.isolation_possible);
  CHECK(dt.ambiguous_isolations == 30u);
}

TEST_CASE("detection: CUSUM run lengths are at least the target in control, and its delay is at most "
          "the integral-equation ARL of the faulty row's sum", "[sim][detection]") {
  const geometry::SensorArray array = cone_six(0.04);
  SimOptions o = white(30.0, 100, fdi::DetectionTest::kCusum, 1e-3);
  o.detection->detector.cusum_target_arl0_samples = 300.0;
  const SimSummary s = MonteCarlo(array, o).run_all();
  const DetectionSummary& d = *s.detection;
  CHECK(std::isnan(d.false_alarm.closed_form));
  CHECK(!d.decisions_independent);
  // The detector's ARL0 is at least the target by the union bound: the upper bound of a
  // chi-square interval at 1 - 1e-6 on the censored exponential estimate must reach it.
  REQUIRE(std::isfinite(d.arl0_samples));
  std::uint64_t alarms = 0;
  double total = 0.0;  // fault-free decisions up to each trial's first alarm (or its end)
  {
    const TrialStats st = MonteCarlo(array, o).run(0, o.trials).fold();
    for (std::size_t t = 0; t < st.detection.first_false_alarm.size(); ++t) {
      if (st.detection.first_false_alarm[t] >= 0) {
        ++alarms;
        total += static_cast<double>(st.detection.first_false_alarm[t] + 1);
      } else {
        total += static_cast<double>(st.detection.trial_clean_decisions[t]);
      }
    }
  }
  REQUIRE(alarms > 10u);
  CHECK(d.arl0_samples == Approx(total / static_cast<double>(alarms)).epsilon(1e-12));
  const double upper = 2.0 * total / core::chi2_quantile(0.5e-6, 2.0 * static_cast<double>(alarms));
  CHECK(upper >= 300.0);

  // A step of 1.5 sigma of z on row 2 from the start of a fresh sum: the detector alarms
  // no later than row 2's own two-sided sum, whose mean run length the integral equation
  // gives (the sums start from their in-control state, which only shortens the delay).
  SimOptions f = white(20.0, 400, fdi::DetectionTest::kCusum, 1e-3);
  f.detection->detector.cusum_target_arl0_samples = 1e4;
  const double shift = 1.5;  // in sigma of z = s^T p / ||s||, ||s|| = 1 / (sqrt 2 sigma)
  f.faults = {step(1, 0, 2.0, shift * std::sqrt(2.0) * 0.04)};
  const MonteCarlo mc(array, f);
  const DetectionSummary df = *mc.run_all().detection;
  const double h = df.threshold, k = df.cusum_k;
  const double arl1 = fdi::cusum_arl_integral_equation(k, h, shift);
  REQUIRE(df.detected_trials.successes == 400u);
  const double mean_samples = df.delay_mean_s * 100.0 + 1.0;  // run length counts the alarm sample
  const double se = df.delay_std_s * 100.0 / std::sqrt(400.0);
  CHECK(mean_samples <= arl1 + 5.0 * se);
}

TEST_CASE("detection only observes: the fused and channel statistics are bit-identical with it on",
          "[sim][detection]") {
  const geometry::SensorArray array = cone_six(0.04);
  auto options = [](bool detect) {
    SimOptions o = white(3.0, 8, fdi::DetectionTest::kSlidingWindow, 1e-2, 4, detect);
    o.quantization = Quantization::kRound;
    o.bias_method = BiasMethod::kMovingAverageCausal;
    o.window = 51;
    o.faults = {step(0, 0, 1.0, 0.3)};
    return o;
  };
  const SimOptions o = options(true), off = options(false);
  const SimSummary a = MonteCarlo(array, o).run_all();
  const SimSummary b = MonteCarlo(array, off).run_all();
  REQUIRE(a.detection);
  CHECK(!b.detection);
  for (std::size_t i = 0; i < 3; ++i) {
    CHECK(std::memcmp(&a.fused[i].moments.variance, &b.fused[i].moments.variance, sizeof(double)) == 0);
    CHECK(std::memcmp(&a.fused[i].moments.mean, &b.fused[i].moments.mean, sizeof(double)) == 0);
  }
  for (std::size_t r = 0; r < 6; ++r)
    CHECK(std::memcmp(&a.channels[r].moments.variance, &b.channels[r].moments.variance, sizeof(double)) == 0);
  // Moving-average samples are dependent: the rates get a between-trial interval.
  CHECK(!a.detection->decisions_independent);
  CHECK_THAT(a.detection->false_alarm.simulated.method, Catch::Contains("between trials"));
  CHECK(a.detection->roc.size() == 4);
  CHECK(std::isnan(a.detection->roc[0].false_alarm.rate));
}

TEST_CASE("detection: an array without redundancy and bad detector settings are rejected in words",
          "[sim][detection]") {
  const geometry::SensorArray three({geometry::single_axis_along({1, 0, 0}), geometry::single_axis_along({0, 1, 0}),
                                     geometry::single_axis_along({0, 0, 1})},
                                    0.04);
  SimOptions o = white(1.0, 1, fdi::DetectionTest::kPerSample, 1e-3);
  CHECK_THROWS_WITH(MonteCarlo(three, o), Catch::Contains("no redundancy"));
  o.detection->detector.false_alarm_probability = 1.5;
  CHECK_THROWS_WITH(MonteCarlo(dodecahedral_six(0.04), o), Catch::StartsWith("fdi.false_alarm_probability"));
  o.detection->detector.false_alarm_probability = 0.3;
  o.detection->missed_detection_probability = 0.8;
  CHECK_THROWS_WITH(MonteCarlo(dodecahedral_six(0.04), o), Catch::StartsWith("fdi.missed_detection_probability"));
}
