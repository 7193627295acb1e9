// Round trip: simulate an array with known noise (sim module), write it in the Razor
// format, import, check, characterise, and recover the simulated parameters.
#include <array>
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gyroarray/geometry/sensor.hpp>
#include <gyroarray/io/import.hpp>
#include <gyroarray/io/recorded_files.hpp>
#include <gyroarray/recorded/characterize.hpp>
#include <gyroarray/recorded/check.hpp>
#include <gyroarray/sim/monte_carlo.hpp>

#include "support/test_files.hpp"

using namespace gyroarray;
using namespace gyroarray::recorded;
using namespace gyroarray::io;
using gyroarray::recorded::testing::TempDir;

namespace {

constexpr double kCharRateHz = 50.0;
constexpr double kCharQ = 1.0 / 14.375;  // ITG-3200 LSB [deg/s]

/// Two static triads with per-axis white noise and turn-on biases, one recorded trial.
struct Simulated {
  std::vector<Eigen::Vector3d> sigma_dps = {{0.08, 0.10, 0.12}, {0.09, 0.11, 0.13}};
  std::vector<Eigen::Vector3d> bias_dps = {{0.5, -0.3, 1.2}, {-0.7, 0.2, 0.9}};
  sim::TimeSeries series;
};

Simulated simulate_two_triads(double duration_s) {
  Simulated s;
  std::vector<geometry::Sensor> sensors;
  for (int i = 0; i < 2; ++i)
    sensors.push_back(geometry::triad_from_rotation(Eigen::Matrix3d::Identity(), fmt::format("gyro {}", i + 1)));
  sim::SimOptions o;
  o.rate_hz = kCharRateHz;
  o.duration_s = duration_s;
  o.trials = 1;
  o.seed = 20261212;
  o.threads = 1;
  o.quantization = sim::Quantization::kRound;
  o.quant_step_dps = kCharQ;
  o.record_trials = 1;
  for (int i = 0; i < 2; ++i)
    for (int a = 0; a < 3; ++a) {
      sim::AxisErrors e;
      e.bias_dps = s.bias_dps[static_cast<std::size_t>(i)](a);
      o.axis_errors.push_back(e);
    }
  const sim::SimSummary summary = sim::simulate(geometry::SensorArray(sensors, geometry::axis_sigmas(sensors, s.sigma_dps)), o);
  s.series = summary.series.at(0);
  return s;
}

/// Razor lines of sensor `i`: time [ms], accel, mag (fixed), gyro xyz.
std::string razor_text_of_series(const sim::TimeSeries& ts, int sensor) {
  std::string text;
  const auto& x = ts.channel_error_dps[static_cast<std::size_t>(3 * sensor)];
  const auto& y = ts.channel_error_dps[static_cast<std::size_t>(3 * sensor + 1)];
  const auto& z = ts.channel_error_dps[static_cast<std::size_t>(3 * sensor + 2)];
  for (std::size_t k = 0; k < x.size(); ++k)
    text += fmt::format("{:.1f},3,-5,256,210,-95,402,{:.6f},{:.6f},{:.6f}\n",
                        1000.0 * static_cast<double>(k) / kCharRateHz, x[k], y[k], z[k]);
  return text;
}

}  // namespace

TEST_CASE("characterize: simulated Razor files give back sigma, bias and ARW within their "
          "confidence intervals",
          "[recorded][characterize][roundtrip]") {
  const double duration_s = 600.0;  // 30 000 samples per axis
  const Simulated sim = simulate_two_triads(duration_s);
  TempDir dir("roundtrip");
  std::vector<std::string> paths;
  for (int i = 0; i < 2; ++i)
    paths.push_back(dir.write(fmt::format("razor_{}.txt", i + 1), razor_text_of_series(sim.series, i)));

  ImportOptions io;
  io.format = FileFormat::kRazor;
  io.quant_step_dps = kCharQ;
  CheckOptions co;
  co.full_scale_dps = 2000.0;
  const CheckReport rep = check_recordings(import_files(paths, io), co);
  REQUIRE(rep.open_errors() == 0);
  CHECK(rep.count(Severity::kWarning) == 0);

  CharacterizeOptions opt;
  opt.sigma_confidence = 0.999;
  opt.allan.confidence = 0.999;
  const auto chars = characterize(rep.recordings, opt);
  REQUIRE(chars.size() == 2);
  for (std::size_t i = 0; i < 2; ++i) {
    REQUIRE(chars[i].axes.size() == 3);
    CHECK(chars[i].rate_hz == Approx(kCharRateHz).epsilon(1e-9));
    for (int a = 0; a < 3; ++a) {
      const AxisCharacterization& ax = chars[i].axes[static_cast<std::size_t>(a)];
      const double sigma = sim.sigma_dps[i](a), bias = sim.bias_dps[i](a);
      INFO("sensor " << i + 1 << " axis " << a << " sigma " << sigma);
      CHECK(ax.samples == 30000);
      REQUIRE(ax.sheppard);
      CHECK_FALSE(ax.sheppard->unreliable);
      // Sheppard-corrected std against the simulated white sigma: the 99.9 % interval of
      // a std from 30 000 samples is +-1.9 %, scaled here from the measured std.
      // False-failure probability 0.1 % per axis (0.6 % for the six).
      const double rel_low = ax.std_interval.low / ax.moments.std;
      const double rel_high = ax.std_interval.high / ax.moments.std;
      CHECK(ax.sigma_dps >= sigma * rel_low);
      CHECK(ax.sigma_dps <= sigma * rel_high);
      // Bias: the mean of white noise has std sigma / sqrt(n); 3.3 sigma is 99.9 %.
      CHECK(std::abs(ax.moments.mean - bias) < 3.3 * sigma / std::sqrt(30000.0));
      CHECK(ax.moments.kurtosis == Approx(3.0).margin(0.15));
      // White rate noise plus quantization noise (q^2/12): ADEV(tau) = sqrt(var tau0 / tau).
      // At tau = 1 s (m = 64 is the nearest octave: tau = 1.28 s) the 99.9 % interval of
      // the overlapping estimator must hold the model value.
      const double white_var = sigma * sigma + kCharQ * kCharQ / 12.0;
      bool checked = false;
      for (const auto& p : ax.allan.points) {
        if (p.m != 64) continue;
        const double model = std::sqrt(white_var / kCharRateHz / p.tau_s);
        CHECK(model >= p.deviation_low);
        CHECK(model <= p.deviation_high);
        checked = true;
      }
      CHECK(checked);
      REQUIRE(ax.fit);
      // ARW from the IEEE-952 fit: N = sqrt(var / rate) [deg/sqrt(s)]; the fit pools
      // all taus, so allow the 99.9 % interval of the tau = 1.28 s point (about +-5 %).
      CHECK(ax.fit->terms.N_deg_rt_s == Approx(std::sqrt(white_var / kCharRateHz)).epsilon(0.05));
    }
  }
}

TEST_CASE("characterize: YAML, CSV and HDF5 outputs carry every sensor axis",
          "[recorded][characterize][output]") {
  Recording r;
  r.source = "mem";
  r.sensor = "s1";
  r.quant_step_dps = 0.0;
  r.channels = {{"x", {}}, {"y", {}}};
  for (int k = 0; k < 2000; ++k) {
    r.channels[0].rate_dps.push_back(0.1 * std::sin(0.7 * k) + 0.3);
    r.channels[1].rate_dps.push_back(0.1 * std::cos(1.3 * k) - 0.2);
    r.line.push_back(k + 1);
  }
  CharacterizeOptions o;
  CHECK_THROWS_WITH(characterize(r, o), Catch::Contains("sample rate"));
  o.rate_hz = 100.0;
  const auto c = characterize(std::vector<Recording>{r}, o);
  const std::string yaml = noise_yaml(c);
  CHECK_THAT(yaml, Catch::Contains("measured_noise:"));
  CHECK_THAT(yaml, Catch::Contains("name: \"s1\""));
  CHECK_THAT(yaml, Catch::Contains("sigma_dps: ["));
  CHECK_THAT(yaml, Catch::Contains("arw_deg_rt_h: ["));
  CHECK_THAT(yaml, Catch::Contains("bias_dps: [0.3"));
  const std::string csv = characterization_csv(c);
  CHECK(std::count(csv.begin(), csv.end(), '\n') == 3);  // header + 2 axes
  CHECK_THAT(allan_csv(c), Catch::StartsWith("sensor,channel,estimator,tau_s"));
  TempDir dir("h5out");
  CHECK_NOTHROW(write_characterization_hdf5(dir.file("c.h5"), c));
}

TEST_CASE("allan_analysis: every channel's curve is sim's allan_deviation bit for bit, at the given "
          "or the mean rate, with the characterisation's fit",
          "[recorded][characterize][allan]") {
  Recording r;
  r.source = "mem";
  r.sensor = "s1";
  r.channels = {{"x", {}, 1}, {"y", {}, 2}};
  r.time_s.emplace();
  for (int k = 0; k < 4000; ++k) {
    r.channels[0].rate_dps.push_back(0.1 * std::sin(0.7 * k) + 0.3);
    r.channels[1].rate_dps.push_back(0.1 * std::cos(1.3 * k) - 0.2);
    r.time_s->push_back(0.02 * k);
    r.line.push_back(k + 1);
  }
  AllanAnalysisOptions o;
  const AllanAnalysis a = allan_analysis(r, o);
  CHECK(a.rate_hz == 3999.0 / (0.02 * 3999));
  CHECK_THAT(a.time_base_note, Catch::Contains("mean rate"));
  REQUIRE(a.channels.size() == 2);
  CHECK(a.channels[1].source_column == 2);
  const sim::AllanResult direct = sim::allan_deviation(r.channels[1].rate_dps, a.rate_hz);
  REQUIRE(a.channels[1].allan.points.size() == direct.points.size());
  for (std::size_t i = 0; i < direct.points.size(); ++i) {
    CHECK(a.channels[1].allan.points[i].deviation == direct.points[i].deviation);
    CHECK(a.channels[1].allan.points[i].deviation_low == direct.points[i].deviation_low);
  }
  const SensorCharacterization c = characterize(r, CharacterizeOptions{});
  REQUIRE(a.channels[0].fit);
  CHECK(a.channels[0].fit->terms.N_deg_rt_s == c.axes[0].fit->terms.N_deg_rt_s);
  o.rate_hz = 100.0;
  o.allan.estimator = sim::AllanEstimator::kModified;
  const AllanAnalysis m = allan_analysis(r, o);
  CHECK(m.rate_hz == 100.0);
  CHECK_FALSE(m.channels[0].fit);
  CHECK_THAT(m.channels[0].note, Catch::Contains("no IEEE-952 fit for the modified"));
  r.time_s.reset();
  CHECK_THROWS_WITH(allan_analysis(r, AllanAnalysisOptions{}), Catch::Contains("give the sample rate"));
}

TEST_CASE("characterize: one bad final timestamp does not set the rate (100 Hz, not 0.002 Hz)",
          "[recorded][characterize][hostile]") {
  Recording r;
  r.source = "mem";
  r.sensor = "s";
  r.channels = {{"x", {}}};
  r.time_s.emplace();
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (int k = 0; k < 20000; ++k) {
    r.channels[0].rate_dps.push_back(noise(rng));
    r.time_s->push_back(0.01 * k);
    r.line.push_back(k + 1);
  }
  r.time_s->back() = 1e6;
  const SensorCharacterization c = characterize(r, CharacterizeOptions{});
  CHECK(c.rate_hz == Approx(100.0).epsilon(1e-9));
  CHECK_THAT(c.time_base_note, Catch::Contains("leaving out 1 step(s)"));
  // ARW of unit white noise at 100 Hz: N = 1/sqrt(100) deg/sqrt(s) = 6 deg/sqrt(h) (1340
  // with the rate from the raw duration). The fitted N rests mostly on the tau0 point
  // (edf about 1.3e4: 1-sigma about 0.9 % in N); 5 % is over 5 sigma, false failure < 1e-6
  // at the fixed seed's repeatable draw.
  REQUIRE(c.axes[0].fit);
  CHECK(c.axes[0].fit->terms.N_deg_rt_h() == Approx(6.0).epsilon(0.05));
}

TEST_CASE("identified_term: a term the fit kept is its value, one it did not is empty",
          "[recorded][characterize][kalibr]") {
  sim::NoiseFit f;
  const std::array<bool, 5> kept = {true, true, false, true, false};
  for (std::size_t j = 0; j < 5; ++j) {
    f.estimate[j].identified = kept[j];
    f.estimate[j].value = kept[j] ? 1.0 + static_cast<double>(j) : 0.0;
  }
  CHECK(identified_term(f, NoiseTerm::kQ) == 1.0);
  CHECK(identified_term(f, NoiseTerm::kN) == 2.0);
  CHECK_FALSE(identified_term(f, NoiseTerm::kB));
  CHECK(identified_term(f, NoiseTerm::kK) == 4.0);
  CHECK_FALSE(identified_term(f, NoiseTerm::kR));
  CHECK(term_description(NoiseTerm::kK) == "K (rate random walk)");
}
