// Selection and fusion of recorded data: simulate four static triads on test-bed faces,
// characterise them, pick the best k with the optimizer and fuse; the measured 1-sigma
// of the fused rate must match the prediction. Bias removal goes through the sim module
// (record mean, calibration, moving average, known biases from a characterisation
// YAML); a motion-table reference turns a maneuver recording back into the static case.
#include <fmt/format.h>

#include <H5Cpp.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gyroarray/geometry/platform.hpp>
#include <gyroarray/io/import.hpp>
#include <gyroarray/io/recorded_files.hpp>
#include <gyroarray/optim/search.hpp>
#include <gyroarray/recorded/characterize.hpp>
#include <gyroarray/recorded/fuse.hpp>
#include <gyroarray/sim/monte_carlo.hpp>

#include "support/test_files.hpp"

using namespace gyroarray;
using namespace gyroarray::recorded;
using namespace gyroarray::io;

namespace {

constexpr double kFuseRateHz = 50.0;
constexpr double kFuseQ = 1.0 / 14.375;

struct Bed {
  geometry::Platform platform = geometry::icosahedron();
  std::vector<int> faces;                    // 0-based
  std::vector<Eigen::Vector3d> sigma_dps = {
      {0.08, 0.08, 0.10}, {0.12, 0.11, 0.12}, {0.09, 0.10, 0.09}, {0.20, 0.18, 0.22}};
  std::vector<geometry::Sensor> sensors;     // as simulated (body frame of face 1), geometry only
  std::vector<Recording> recordings;
  sim::SimSummary summary;
};

Bed simulate_bed(double duration_s) {
  Bed b;
  const std::vector<int> table2 = geometry::testbed_table2_faces();
  std::vector<geometry::Sensor> sensors;
  for (int i = 0; i < 4; ++i) {
    b.faces.push_back(table2[static_cast<std::size_t>(i)] - 1);
    sensors.push_back(geometry::triad_on_face(b.platform, b.faces.back(), 0, 0, 0,
                                              fmt::format("gyro {}", i + 1)));
  }
  sim::SimOptions o;
  o.rate_hz = kFuseRateHz;
  o.duration_s = duration_s;
  o.trials = 1;
  o.seed = 77;
  o.threads = 1;
  o.quant_step_dps = kFuseQ;
  o.record_trials = 1;
  o.errors.bias_dps = 0.4;
  b.summary = sim::simulate(geometry::SensorArray(sensors, geometry::axis_sigmas(sensors, b.sigma_dps)), o);
  b.sensors = sensors;
  const sim::TimeSeries& ts = b.summary.series.at(0);
  for (int i = 0; i < 4; ++i) {
    Recording r;
    r.source = fmt::format("gyro_{}.txt", i + 1);
    r.sensor = fmt::format("gyro {}", i + 1);
    r.quant_step_dps = kFuseQ;
    const char* names[3] = {"gyro_x", "gyro_y", "gyro_z"};
    for (int a = 0; a < 3; ++a)
      r.channels.push_back({names[a], ts.channel_error_dps[static_cast<std::size_t>(3 * i + a)]});
    for (std::size_t k = 0; k < r.channels[0].rate_dps.size(); ++k)
      r.line.push_back(static_cast<std::int64_t>(k + 1));
    b.recordings.push_back(std::move(r));
  }
  return b;
}

// The search problem of the bed's triads with each axis's noise measured (its std), by
// hand: characterize, then optim::mapped_triads.
optim::SearchProblem measured_problem(const Bed& bed) {
  CharacterizeOptions co;
  co.rate_hz = kFuseRateHz;
  std::vector<Eigen::Vector3d> measured;
  for (const auto& c : characterize(bed.recordings, co))
    measured.emplace_back(c.axes[0].moments.std, c.axes[1].moments.std, c.axes[2].moments.std);
  return optim::mapped_triads(bed.platform, bed.faces, {0}, measured);
}

}  // namespace

TEST_CASE("fuse: the best k of four simulated triads fuse to the predicted 1-sigma",
          "[recorded][fuse]") {
  const Bed bed = simulate_bed(400.0);  // 20 000 samples per axis
  const optim::SearchProblem problem = measured_problem(bed);

  FuseOptions fo;
  fo.confidence = 0.999;
  const FuseResult res = fuse_recordings(bed.recordings, problem, fo);
  REQUIRE(res.by_size.size() == 4);
  CHECK(res.samples == 20000);
  // k = 1 picks the quietest sensor (gyro 1), k = 3 leaves out the noisiest (gyro 4).
  CHECK(res.by_size[0].recordings == std::vector<int>{0});
  REQUIRE(res.by_size[2].recordings.size() == 3);
  for (int r : res.by_size[2].recordings) CHECK(r != 3);
  for (const FusedSize& f : res.by_size) {
    INFO("k = " << f.k);
    for (int a = 0; a < 3; ++a) {
      // The prediction from the measured sigmas lies inside the 99.9 % interval of the
      // measured fused std (20 000 samples: about +-2.3 %). False failure <= 1.2 % over
      // the 12 checks.
      CHECK(f.predicted_sigma_dps(a) >= f.measured_low_dps(a));
      CHECK(f.predicted_sigma_dps(a) <= f.measured_high_dps(a));
      CHECK(std::abs(f.fused_mean_dps(a)) < 1e-9);  // record mean removed
    }
  }
  // All four: the sim module's own prediction (white + q^2/12 through the fusion).
  const FusedSize& all = res.by_size[3];
  for (int a = 0; a < 3; ++a) {
    CHECK(bed.summary.predicted_sigma_dps(a) >= all.measured_low_dps(a));
    CHECK(bed.summary.predicted_sigma_dps(a) <= all.measured_high_dps(a));
  }
  CHECK(all.measured_improvement_percent > 0.0);
  CHECK(all.predicted_improvement_percent ==
        Approx(100.0 * (1.0 - all.predicted_mean_sigma_dps / res.by_size[0].predicted_mean_sigma_dps)));
  const std::string csv = fusion_csv(res);
  CHECK(std::count(csv.begin(), csv.end(), '\n') == 5);
  testing::TempDir dir("fuse");
  CHECK_NOTHROW(write_fusion_hdf5(dir.file("f.h5"), res));
  const std::string svg = fusion_svg(res, "four <simulated> triads");
  CHECK_THAT(svg, Catch::StartsWith("<svg") && Catch::EndsWith("</svg>\n"));
  std::size_t circles = 0;
  for (std::size_t at = svg.find("<circle"); at != std::string::npos; at = svg.find("<circle", at + 1))
    ++circles;
  CHECK(circles == 4);  // one measured point per k
  CHECK_THAT(svg, Catch::Contains("&lt;simulated"));
}

TEST_CASE("fuse: recordings of different lengths are refused until synchronised",
          "[recorded][fuse]") {
  Bed bed = simulate_bed(10.0);
  bed.recordings[1].line.pop_back();
  for (auto& ch : bed.recordings[1].channels) ch.rate_dps.pop_back();
  const optim::SearchProblem problem =
      optim::mapped_triads(bed.platform, bed.faces, {0}, {Eigen::Vector3d::Constant(0.1)});
  CHECK_THROWS_WITH(fuse_recordings(bed.recordings, problem), Catch::Contains("synchronise"));
}

TEST_CASE("fuse: a calibration window is subtracted and predicted with the 1 + 1/Nc factor",
          "[recorded][fuse]") {
  const Bed bed = simulate_bed(100.0);
  std::vector<geometry::SensorSpec> sensors;
  for (int i = 0; i < 2; ++i)
    sensors.push_back({geometry::triad_on_face(bed.platform, bed.faces[static_cast<std::size_t>(i)], 0),
                       bed.sigma_dps[static_cast<std::size_t>(i)]});
  FuseOptions fo;
  set_fusion_bias(fo, "calibration");
  fo.calibration_s = 10.0;
  fo.rate_hz = kFuseRateHz;
  const std::vector<Recording> two(bed.recordings.begin(), bed.recordings.begin() + 2);
  const FuseResult res = fuse_recordings(two, listed_sensors_problem(sensors), fo);
  CHECK(res.samples == 5000 - 500);
  REQUIRE(res.by_size.size() == 2);
  const geometry::Analysis an = geometry::analyze(geometry::SensorArray(sensors));
  CHECK(res.by_size[1].predicted_sigma_dps(0) == Approx(an.sigma_axis_dps(0) * std::sqrt(1.0 + 1.0 / 500.0)));
  CHECK_THAT(res.bias_note, Catch::Contains("first 500 samples"));
}

namespace {

/// The problem over the bed's sensors as listed (body frame of face 1), with the
/// per-axis std measured on `recordings` (all static: the noise).
optim::SearchProblem listed_problem(const Bed& bed, const std::vector<Recording>& recordings) {
  CharacterizeOptions co;
  co.rate_hz = kFuseRateHz;
  const auto chars = characterize(recordings, co);
  std::vector<geometry::SensorSpec> sensors;
  for (std::size_t i = 0; i < bed.sensors.size(); ++i) {
    sensors.push_back({bed.sensors[i], Eigen::Vector3d::Zero()});
    for (std::size_t a = 0; a < 3; ++a)
      sensors.back().sigma_xyz_dps(static_cast<Eigen::Index>(a)) = chars[i].axes[a].moments.std;
  }
  return listed_sensors_problem(sensors);
}

/// Unbiased std (two-pass), independent of the sim module's accumulator.
double plain_std(const std::vector<double>& v) {
  double m = 0.0;
  for (double x : v) m += x;
  m /= static_cast<double>(v.size());
  double s = 0.0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}

constexpr double kTableAmplitudeDps = 30.0;  // rate amplitude of the motion table [deg/s]
constexpr double kTableFrequencyHz = 0.5;
double table_rate_dps(double t_s) { return kTableAmplitudeDps * std::sin(2.0 * kPi * kTableFrequencyHz * t_s); }

/// The static recordings on a time column starting at t0_s, plus the table motion about
/// body x seen by every axis: s_a . (w(t), 0, 0).
std::vector<Recording> on_motion_table(const Bed& bed, double t0_s, bool moving) {
  std::vector<Recording> out = bed.recordings;
  for (std::size_t i = 0; i < out.size(); ++i) {
    std::vector<double> t(out[i].size());
    for (std::size_t k = 0; k < t.size(); ++k) t[k] = t0_s + static_cast<double>(k) / kFuseRateHz;
    out[i].time_s = t;
    if (!moving) continue;
    out[i].quant_step_dps = 0.0;
    for (std::size_t a = 0; a < 3; ++a) {
      const double sx = bed.sensors[i].axes[a].direction_body(0);
      for (std::size_t k = 0; k < t.size(); ++k) out[i].channels[a].rate_dps[k] += sx * table_rate_dps(t[k]);
    }
  }
  return out;
}

/// A motion-table log: header "time_s,wx,wy,wz", `rate_hz` lines per second from t0_s to
/// t1_s, the body rate (w(t), 0, 0) in deg/s or rad/s, written with 17 digits.
std::string table_log(double t0_s, double t1_s, double rate_hz, bool rad) {
  std::string text = "time_s,wx,wy,wz\n";
  const double scale = rad ? kPi / 180.0 : 1.0;
  for (std::size_t j = 0;; ++j) {
    const double t = t0_s + static_cast<double>(j) / rate_hz;
    if (t > t1_s) break;
    text += fmt::format("{:.17g},{:.17g},0,0\n", t, scale * table_rate_dps(t));
  }
  return text;
}

ImportOptions table_log_options(bool rad = false) {
  ImportOptions io;
  io.format = FileFormat::kText;
  io.time_column = 0;
  io.rate_unit = rad ? RateUnit::kRadPerS : RateUnit::kDegPerS;
  return io;
}

}  // namespace

TEST_CASE("fuse: the record mean through sim equals the direct mean subtraction and (2.6) fusion",
          "[recorded][fuse]") {
  const Bed bed = simulate_bed(40.0);  // 2000 samples per axis
  const optim::SearchProblem problem = listed_problem(bed, bed.recordings);
  const FuseResult res = fuse_recordings(bed.recordings, problem);  // default: mean
  REQUIRE(res.by_size.size() == 4);
  const std::size_t n = 2000;
  CHECK(res.bias_method == "mean");
  CHECK(res.samples == n);
  CHECK(res.first_epoch == 0);
  CHECK(res.variance_factor == 1.0 - 1.0 / 2000.0);
  CHECK(std::isnan(res.first_time_s));  // no time column, no rate
  // The old implementation, written out: b = sum / N per channel, y = x - b, fused =
  // F y with F the fusion matrix of the chosen sensors (rows in recording order).
  std::vector<std::vector<std::vector<double>>> y(4);
  for (std::size_t i = 0; i < 4; ++i)
    for (const Channel& ch : bed.recordings[i].channels) {
      double b = 0.0;
      for (double v : ch.rate_dps) b += v;
      b /= static_cast<double>(n);
      std::vector<double> d = ch.rate_dps;
      for (double& v : d) v -= b;
      y[i].push_back(d);
    }
  for (std::size_t s = 0; s < res.by_size.size(); ++s) {
    const FusedSize& f = res.by_size[s];
    INFO("k = " << f.k);
    std::vector<geometry::SensorSpec> chosen;
    for (int r : f.recordings)
      chosen.push_back({problem.sites[static_cast<std::size_t>(r)].sensor_model,
                        problem.sites[static_cast<std::size_t>(r)].sigma_xyz_dps});
    const geometry::Analysis an = geometry::analyze(geometry::SensorArray(chosen));
    double worst = 0.0;
    for (int a = 0; a < 3; ++a) {
      std::vector<double> fused(n, 0.0);
      Eigen::Index row = 0;
      for (int r : f.recordings)
        for (std::size_t c = 0; c < 3; ++c, ++row)
          for (std::size_t k = 0; k < n; ++k)
            fused[k] += an.fusion(a, row) * y[static_cast<std::size_t>(r)][c][k];
      for (std::size_t k = 0; k < n; ++k)
        worst = std::max(worst, std::abs(fused[k] - res.fused_rate_dps[s][static_cast<std::size_t>(a)][k]));
      // Round-off level: the values are ~0.1 deg/s, the sums ~12 terms.
      CHECK(f.measured_sigma_dps(a) == Approx(plain_std(fused)).epsilon(1e-12));
      CHECK(f.predicted_sigma_dps(a) == Approx(an.sigma_axis_dps(a) * std::sqrt(1.0 - 1.0 / 2000.0)).epsilon(1e-12));
    }
    CHECK(worst < 1e-13);
  }
}

TEST_CASE("fuse: moving-average de-biasing (sim) gives the predicted 1-sigma x sqrt(1 - 1/M)",
          "[recorded][fuse]") {
  const Bed bed = simulate_bed(400.0);  // 20 000 samples per axis, turn-on bias 0.4 deg/s
  const optim::SearchProblem problem = listed_problem(bed, bed.recordings);
  constexpr int M = 51;
  FuseOptions fo;
  set_fusion_bias(fo, "moving-average");
  fo.bias.window = M;
  fo.confidence = 0.999;
  const FuseResult res = fuse_recordings(bed.recordings, problem, fo);
  FuseOptions none;
  set_fusion_bias(none, "none");
  const FuseResult raw = fuse_recordings(bed.recordings, problem, none);
  REQUIRE(res.by_size.size() == 4);
  REQUIRE(raw.by_size.size() == 4);
  CHECK(res.bias_method == "moving-average");
  CHECK(res.window == M);
  CHECK(res.first_epoch == M - 1);  // the causal average needs M points
  CHECK(res.samples == 20000 - (M - 1));
  CHECK(res.variance_factor == 1.0 - 1.0 / M);
  const double n = static_cast<double>(res.samples);
  for (std::size_t s = 0; s < 4; ++s) {
    const FusedSize& f = res.by_size[s];
    INFO("k = " << f.k);
    for (int a = 0; a < 3; ++a) {
      CHECK(f.predicted_sigma_dps(a) ==
            Approx(raw.by_size[s].predicted_sigma_dps(a) * std::sqrt(1.0 - 1.0 / M)).epsilon(1e-14));
      // Measured within the 99.9 % chi-square interval (20 000 samples: about +-2.3 %).
      // The interval assumes independent samples; after the average neighbouring
      // samples correlate by -l/M^2 (lag l < M), which widens the true spread of the
      // sample std by sqrt(1 + 2/(3M)) = 1.0065: false failure about 0.11 % per check,
      // <= 1.4 % over the 12.
      CHECK(f.predicted_sigma_dps(a) >= f.measured_low_dps(a));
      CHECK(f.predicted_sigma_dps(a) <= f.measured_high_dps(a));
      // The 0.4 deg/s turn-on bias is gone: the mean of the output is far below the
      // sigma of a mean of independent samples, sigma/sqrt(n) (5 of those: a bound with
      // false failure < 1e-6).
      CHECK(std::abs(f.fused_mean_dps(a)) < 5.0 * f.predicted_sigma_dps(a) / std::sqrt(n));
    }
  }
  // Without removal the bias stays: one triad has orthonormal axes, so its fused bias is
  // H^T (0.4, 0.4, 0.4) deg/s, of norm 0.4 sqrt(3), up to the noise of the mean (5 sigma
  // of a mean of n samples in norm: chi-square(3) > 25, false failure about 1e-5).
  const FusedSize& one = raw.by_size[0];
  CHECK(one.fused_mean_dps.norm() ==
        Approx(0.4 * std::sqrt(3.0)).margin(5.0 * one.predicted_sigma_dps.norm() / std::sqrt(20000.0)));
  // The sim module's own prediction (white + q^2/12), times sqrt(1 - 1/M), for all four:
  // 3 more checks at 99.9 %.
  const FusedSize& all = res.by_size[3];
  for (int a = 0; a < 3; ++a) {
    const double p = bed.summary.predicted_sigma_dps(a) * std::sqrt(1.0 - 1.0 / M);
    CHECK(p >= all.measured_low_dps(a));
    CHECK(p <= all.measured_high_dps(a));
  }
  CHECK_THAT(res.bias_note, Catch::Contains("M = 51"));
  CHECK_THAT(res.notes.at(0), Catch::Contains("static"));

  // The centred average: (M - 1) / 2 epochs at each end give no output.
  set_fusion_bias(fo, "moving-average-centred");
  const FuseResult centred = fuse_recordings(bed.recordings, problem, fo);
  CHECK(centred.first_epoch == (M - 1) / 2);
  CHECK(centred.samples == 20000 - (M - 1));
  CHECK(centred.variance_factor == 1.0 - 1.0 / M);
}

TEST_CASE("fuse: on a 30 deg/s motion table the reference recovers the static 1-sigma; without "
          "it the measured 1-sigma is far above the prediction",
          "[recorded][fuse]") {
  const Bed bed = simulate_bed(100.0);  // 5000 samples per axis
  constexpr double kT0 = 3.0;           // the recordings' clock starts at 3 s
  const std::vector<Recording> still = on_motion_table(bed, kT0, false);
  const std::vector<Recording> moving = on_motion_table(bed, kT0, true);
  const optim::SearchProblem problem = listed_problem(bed, still);
  testing::TempDir dir("fuse_ref");
  // The table logs at 400 Hz on a grid that never meets the recordings' epochs.
  constexpr double kLogHz = 400.0;
  const std::string log_deg = dir.write("table.csv", table_log(kT0 - 0.1007, kT0 + 100.1, kLogHz, false));
  const std::string log_rad = dir.write("table_rad.csv", table_log(kT0 - 0.1007, kT0 + 100.1, kLogHz, true));
  const Recording ref = read_rate_reference(log_deg, table_log_options());
  const Recording ref_rad = read_rate_reference(log_rad, table_log_options(true));
  REQUIRE(ref.channels.size() == 3);

  FuseOptions fo;
  fo.confidence = 0.999;
  const FuseResult stat = fuse_recordings(still, problem, fo);
  const FuseResult with_ref = fuse_recordings(moving, problem, fo, &ref);
  const FuseResult with_rad = fuse_recordings(moving, problem, fo, &ref_rad);
  const FuseResult no_ref = fuse_recordings(moving, problem, fo);
  REQUIRE(stat.by_size.size() == 4);
  REQUIRE(with_ref.by_size.size() == 4);
  REQUIRE(no_ref.by_size.size() == 4);
  CHECK(with_ref.reference == log_deg);
  CHECK(with_ref.first_time_s == kT0);
  REQUIRE(with_ref.time_s.size() == 5000);
  REQUIRE(with_ref.reference_dps.size() == 3);
  CHECK_THAT(with_ref.notes.at(0), Catch::Contains("minus the reference"));
  CHECK_THAT(no_ref.notes.at(0), Catch::Contains("static"));

  // Linear interpolation of A sin(2 pi f t) on a grid of step h errs by at most
  // h^2 / 8 * A (2 pi f)^2 (2.3e-4 deg/s here). The fused error with the reference is the
  // static fused error minus a constant plus that interpolation error e (fusion is
  // linear and F H = I), so |std - std_static| <= std(e) <= max|e| sqrt(n / (n - 1)):
  // a deterministic bound on x; y and z carry no motion (round-off only).
  const double h = 1.0 / kLogHz, w = 2.0 * kPi * kTableFrequencyHz;
  const double interp_bound = h * h / 8.0 * kTableAmplitudeDps * w * w * std::sqrt(5000.0 / 4999.0);
  // std of the true x rate at the epochs, for the case without the reference.
  std::vector<double> wx(5000);
  for (std::size_t k = 0; k < wx.size(); ++k) wx[k] = table_rate_dps(kT0 + static_cast<double>(k) / kFuseRateHz);
  const double std_motion = plain_std(wx);
  CHECK(std_motion == Approx(kTableAmplitudeDps / std::sqrt(2.0)).epsilon(0.01));
  for (std::size_t s = 0; s < 4; ++s) {
    const FusedSize& st = stat.by_size[s];
    const FusedSize& f = with_ref.by_size[s];
    INFO("k = " << f.k);
    REQUIRE(f.recordings == st.recordings);  // same noise model, same selection
    CHECK(std::abs(f.measured_sigma_dps(0) - st.measured_sigma_dps(0)) <= interp_bound);
    CHECK(f.measured_sigma_dps(1) == Approx(st.measured_sigma_dps(1)).epsilon(1e-9));
    CHECK(f.measured_sigma_dps(2) == Approx(st.measured_sigma_dps(2)).epsilon(1e-9));
    for (int a = 0; a < 3; ++a) {
      // Statistical: the prediction inside the 99.9 % chi-square interval of the
      // measured sigma (5000 samples, +-4.6 %); false failure <= 1.2 % over the 12.
      CHECK(f.predicted_sigma_dps(a) >= f.measured_low_dps(a));
      CHECK(f.predicted_sigma_dps(a) <= f.measured_high_dps(a));
      // The same log in rad/s: the same numbers up to the unit conversion's round-off.
      CHECK(with_rad.by_size[s].measured_sigma_dps(a) == Approx(f.measured_sigma_dps(a)).epsilon(1e-9));
    }
    // Without the reference the motion counts as error: std(w + e) lies within std(e)
    // of std(w) (triangle inequality of the std), ~21 deg/s against a prediction of
    // ~0.05 deg/s.
    const FusedSize& nr = no_ref.by_size[s];
    CHECK(std::abs(nr.measured_sigma_dps(0) - std_motion) <= st.measured_sigma_dps(0) * (1.0 + 1e-9));
    CHECK(nr.measured_sigma_dps(0) > 100.0 * nr.predicted_sigma_dps(0));
    CHECK(nr.measured_low_dps(0) > nr.predicted_sigma_dps(0));
  }

  // The noise measured on the recording minus the reference motion is the static noise
  // (within |s_x| times the interpolation bound, |s_x| <= 1).
  CharacterizeOptions co;
  co.rate_hz = kFuseRateHz;
  const auto chars_still = characterize(still, co);
  const auto chars_sub = characterize(subtract_reference(moving, problem, ref, kFuseRateHz), co);
  for (std::size_t i = 0; i < 4; ++i)
    for (std::size_t a = 0; a < 3; ++a)
      CHECK(std::abs(chars_sub[i].axes[a].moments.std - chars_still[i].axes[a].moments.std) <= interp_bound);

  // A moving average with a moving table: warned, and the slow motion is removed with
  // the bias (the error then holds the average of the motion, ~19 deg/s amplitude).
  FuseOptions ma = fo;
  set_fusion_bias(ma, "moving-average");
  ma.bias.window = 51;
  const FuseResult ma_ref = fuse_recordings(moving, problem, ma, &ref);
  REQUIRE(ma_ref.notes.size() == 2);
  CHECK_THAT(ma_ref.notes[1], Catch::Contains("also removes the slow part of the motion"));
  CHECK(ma_ref.by_size.back().measured_sigma_dps(0) > 100.0 * ma_ref.by_size.back().predicted_sigma_dps(0));

  // HDF5 round trip of the new layout, and the PNG figure (skipped without matplotlib).
  const std::string h5 = dir.file("fuse.h5");
  write_fusion_hdf5(h5, with_ref);
  {
    H5::H5File file(h5, H5F_ACC_RDONLY);
    double first_time = 0.0, first_epoch = -1.0;
    file.openGroup("/").openAttribute("first_time_s").read(H5::PredType::NATIVE_DOUBLE, &first_time);
    file.openGroup("/").openAttribute("first_epoch").read(H5::PredType::NATIVE_DOUBLE, &first_epoch);
    CHECK(first_time == kT0);
    CHECK(first_epoch == 0.0);
    hsize_t dims[2] = {0, 0};
    file.openDataSet("/k4/fused_error_dps").getSpace().getSimpleExtentDims(dims);
    CHECK(dims[0] == 3);
    CHECK(dims[1] == 5000);
    CHECK(file.nameExists("/time_s"));
    CHECK(file.nameExists("/reference_rate_dps"));
    CHECK(file.nameExists("/by_size/measured_mean_low_dps"));
  }
  if (std::system("/usr/bin/python3 -c 'import numpy, h5py, matplotlib' > /dev/null 2>&1") != 0) {
    WARN("skipped: /usr/bin/python3 lacks numpy, h5py or matplotlib (scripts/plot_fusion.py)");
    return;
  }
  const std::string png = dir.file("fuse.png");
  const std::string cmd = fmt::format("/usr/bin/python3 \"{}/scripts/plot_fusion.py\" \"{}\" --out \"{}\" > /dev/null",
                                      GYROARRAY_SOURCE_DIR, h5, png);
  REQUIRE(std::system(cmd.c_str()) == 0);
  std::ifstream in(png, std::ios::binary);
  char magic[8] = {};
  in.read(magic, 8);
  CHECK(std::string(magic + 1, 3) == "PNG");
}

TEST_CASE("fuse: known biases come from the characterisation YAML, matched by name or order",
          "[recorded][fuse]") {
  const Bed bed = simulate_bed(40.0);
  const optim::SearchProblem problem = listed_problem(bed, bed.recordings);
  CharacterizeOptions co;
  co.rate_hz = kFuseRateHz;
  testing::TempDir dir("fuse_known");
  const std::string yaml = dir.write("noise.yaml", noise_yaml(characterize(bed.recordings, co)));
  const auto biases = known_biases_from_noise_yaml(yaml, bed.recordings);
  REQUIRE(biases.size() == 4);
  FuseOptions fo;
  set_fusion_bias(fo, "known");
  fo.known_bias_dps = biases;
  const FuseResult known = fuse_recordings(bed.recordings, problem, fo);
  const FuseResult mean = fuse_recordings(bed.recordings, problem);
  CHECK(known.bias_method == "known");
  CHECK(known.variance_factor == 1.0);
  REQUIRE(known.by_size.size() == mean.by_size.size());
  // The YAML holds the record means to 9 significant digits (|bias| ~ 0.4 deg/s: <= 5e-10
  // deg/s each); through the fusion weights (sum |F| < 10 here) the difference stays
  // below 1e-8 deg/s.
  for (std::size_t s = 0; s < known.by_size.size(); ++s)
    for (int a = 0; a < 3; ++a) {
      CHECK(std::abs(known.by_size[s].fused_mean_dps(a)) < 1e-8);
      CHECK(known.by_size[s].predicted_sigma_dps(a) ==
            Approx(mean.by_size[s].predicted_sigma_dps(a) / std::sqrt(1.0 - 1.0 / 2000.0)).epsilon(1e-14));
    }
  // By order: a renamed recording still gets the biases of the file's i-th sensor.
  std::vector<Recording> renamed = bed.recordings;
  renamed[2].sensor = "another name";
  CHECK(known_biases_from_noise_yaml(yaml, renamed, KnownBiasMatch::kByOrder) == biases);
  CHECK_THROWS_WITH(known_biases_from_noise_yaml(yaml, renamed),
                    Catch::Contains(yaml) && Catch::Contains("no sensor named 'another name'") &&
                        Catch::Contains("'gyro 3'"));
}

TEST_CASE("fuse: clear errors for a reference that does not cover the record, a known-bias "
          "file without an axis, and a window longer than the record",
          "[recorded][fuse]") {
  const Bed bed = simulate_bed(20.0);  // 1000 samples, 0 .. 19.98 s
  const optim::SearchProblem problem = listed_problem(bed, bed.recordings);
  testing::TempDir dir("fuse_err");
  const std::vector<Recording> timed = on_motion_table(bed, 0.0, true);

  // Reference ending at 10 s: the end of the record is missing.
  const Recording short_ref =
      read_rate_reference(dir.write("short.csv", table_log(-1.0, 10.0, 100.0, false)), table_log_options());
  CHECK_THROWS_WITH(fuse_recordings(timed, problem, {}, &short_ref),
                    Catch::Contains("short.csv covers [-1.000000, 10.000000] s") &&
                        Catch::Contains("missing (10.000000, 19.980000] s at the end"));
  // Reference starting at 5 s: the start is missing (also for the noise measurement).
  const Recording late_ref =
      read_rate_reference(dir.write("late.csv", table_log(5.0, 30.0, 100.0, false)), table_log_options());
  CHECK_THROWS_WITH(fuse_recordings(timed, problem, {}, &late_ref),
                    Catch::Contains("missing [0.000000, 5.000000) s at the start"));
  CHECK_THROWS_WITH(subtract_reference(timed, problem, late_ref, kFuseRateHz),
                    Catch::Contains("missing [0.000000, 5.000000) s at the start"));
  // Recordings without a time column: epoch k is at k / rate_hz, so the rate is needed.
  const Recording full_ref =
      read_rate_reference(dir.write("full.csv", table_log(0.0, 20.0, 100.0, false)), table_log_options());
  CHECK_THROWS_WITH(fuse_recordings(bed.recordings, problem, {}, &full_ref),
                    Catch::Contains("no time column") && Catch::Contains("rate_hz"));
  FuseOptions with_rate;
  with_rate.rate_hz = kFuseRateHz;
  CHECK_NOTHROW(fuse_recordings(bed.recordings, problem, with_rate, &full_ref));
  // A reference whose times go backwards names the line.
  CHECK_THROWS_WITH(read_rate_reference(dir.write("back.csv", "t,x,y,z\n0,0,0,0\n0.01,0,0,0\n0.005,0,0,0\n"),
                                        table_log_options()),
                    Catch::Contains("back.csv:4") && Catch::Contains("not after"));
  CHECK_THROWS_WITH(read_rate_reference(dir.write("two.csv", "t,x,y\n0,0,0\n0.01,0,0\n"), table_log_options()),
                    Catch::Contains("two.csv") && Catch::Contains("2 rate columns, expected 3"));

  // A known-bias file whose sensor lacks an axis: file, line and the missing axis.
  std::string y = "measured_noise:\n  sensors:\n";
  for (int i = 1; i <= 4; ++i)
    y += fmt::format("    - name: \"gyro {}\"\n      axes: [\"gyro_x\", \"gyro_y\"]\n"
                     "      bias_dps: [0.4, 0.4]\n", i);
  const std::string no_z = dir.write("no_z.yaml", y);
  CHECK_THROWS_WITH(known_biases_from_noise_yaml(no_z, bed.recordings),
                    Catch::Contains("no_z.yaml:4:") && Catch::Contains("no axis 'gyro_z'") &&
                        Catch::Contains("'gyro_x', 'gyro_y'"));
  const std::string bad_count = dir.write("count.yaml",
                                          "measured_noise:\n  sensors:\n    - name: \"gyro 1\"\n"
                                          "      axes: [\"gyro_x\", \"gyro_y\", \"gyro_z\"]\n"
                                          "      bias_dps: [0.4, 0.4]\n");
  CHECK_THROWS_WITH(known_biases_from_noise_yaml(bad_count, bed.recordings),
                    Catch::Contains("count.yaml:5:") && Catch::Contains("2 values for 3 axes"));
  CHECK_THROWS_WITH(known_biases_from_noise_yaml(bad_count, bed.recordings, KnownBiasMatch::kByOrder),
                    Catch::Contains("1 sensors for 4 recordings"));
  FuseOptions known;
  set_fusion_bias(known, "known");
  CHECK_THROWS_WITH(fuse_recordings(bed.recordings, problem, known), Catch::Contains("known_bias_dps"));

  // A moving-average window longer than the record (1000 samples).
  FuseOptions ma;
  set_fusion_bias(ma, "moving-average");
  ma.bias.window = 1001;
  CHECK_THROWS_WITH(fuse_recordings(bed.recordings, problem, ma),
                    Catch::Contains("moving-average") && Catch::Contains("1001 points is longer than the series (1000"));
  // An unknown method lists the choices; a calibration window in seconds needs the rate.
  FuseOptions bad;
  CHECK_THROWS_WITH(set_fusion_bias(bad, "median"),
                    Catch::Contains("mean, none, known, calibration, moving-average, moving-average-centred"));
  set_fusion_bias(bad, "calibration");
  bad.calibration_s = 30.0;  // 1500 samples of 1000
  CHECK_THROWS_WITH(fuse_recordings(bed.recordings, problem, bad), Catch::Contains("rate_hz"));
  bad.rate_hz = kFuseRateHz;
  CHECK_THROWS_WITH(fuse_recordings(bed.recordings, problem, bad),
                    Catch::Contains("1500 epochs leaves nothing of a series of 1000"));
}

TEST_CASE("fuse_measured: measures the noise, builds the problem with it and fuses, equal to the "
          "steps done by hand",
          "[recorded][fuse]") {
  const Bed bed = simulate_bed(60.0);
  const optim::SearchProblem problem = measured_problem(bed);
  CharacterizeOptions co;
  co.rate_hz = kFuseRateHz;
  const auto chars = characterize(bed.recordings, co);  // what the problem was built from
  FuseOptions fo;
  fo.rate_hz = kFuseRateHz;
  const FuseResult by_hand = fuse_recordings(bed.recordings, problem, fo);

  FusionGeometry g;
  g.triads.faces = bed.faces;
  MeasuredFuseOptions mo;
  mo.rate_hz = kFuseRateHz;
  const MeasuredFusion mf = fuse_measured(bed.recordings, g, mo);
  REQUIRE(mf.result.by_size.size() == by_hand.by_size.size());
  for (std::size_t i = 0; i < by_hand.by_size.size(); ++i) {
    CHECK(mf.result.by_size[i].recordings == by_hand.by_size[i].recordings);
    for (int a = 0; a < 3; ++a) {
      CHECK(mf.result.by_size[i].measured_sigma_dps(a) == by_hand.by_size[i].measured_sigma_dps(a));
      CHECK(mf.result.by_size[i].predicted_sigma_dps(a) == by_hand.by_size[i].predicted_sigma_dps(a));
    }
  }
  CHECK(mf.noise[3].axes[2].moments.std == chars[3].axes[2].moments.std);

  // An explicit sensor list (geometry only) takes the measured sigmas.
  FusionGeometry listed;
  listed.sensors = bed.sensors;
  const MeasuredFusion ml = fuse_measured(bed.recordings, listed, mo);
  CHECK(ml.problem.sites[1].sigma_xyz_dps(2) == chars[1].axes[2].moments.std);
  listed.sensors.pop_back();
  CHECK_THROWS_WITH(fuse_measured(bed.recordings, listed, mo),
                    Catch::Contains("3 sensors for 4 files"));
  g.triads.faces.pop_back();
  CHECK_THROWS_WITH(fuse_measured(bed.recordings, g, mo), Catch::Contains("3 faces for 4 files"));
}
