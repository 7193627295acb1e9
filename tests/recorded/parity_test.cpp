// The parity test on recorded data (fuse --fdi-test; issue 13): four static triads on
// test-bed faces with white Gaussian noise and constant biases, written as recordings.
// Without a fault the alarm count is binomial at the design rate; a step on one channel
// of sensor 2 is detected from its onset on and blamed on sensor 2.
#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gyroarray/geometry/platform.hpp>
#include <gyroarray/io/recorded_files.hpp>
#include <gyroarray/optim/search.hpp>
#include <gyroarray/recorded/fuse.hpp>

using namespace gyroarray;
using namespace gyroarray::recorded;

namespace {

constexpr double kParityRateHz = 50.0;
constexpr int kSamples = 20000;
const std::vector<Eigen::Vector3d> kSigma = {{0.08, 0.08, 0.10}, {0.12, 0.11, 0.12}, {0.09, 0.10, 0.09}, {0.20, 0.18, 0.22}};

struct Bed {
  optim::SearchProblem problem;
  std::vector<Recording> recordings;
};

/// Static triads (body rate 0): each channel = bias + white noise of its sigma; a step of
/// `step_dps` on sensor 2's first channel from sample `onset` on.
Bed static_bed(unsigned seed, double step_dps = 0.0, int onset = 0) {
  const geometry::Platform platform = geometry::icosahedron();
  std::vector<int> faces;
  for (int i = 0; i < 4; ++i) faces.push_back(geometry::testbed_table2_faces()[static_cast<std::size_t>(i)] - 1);
  Bed b;
  b.problem = optim::mapped_triads(platform, faces, {0}, kSigma);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  for (int i = 0; i < 4; ++i) {
    Recording r;
    r.source = "gyro_" + std::to_string(i + 1) + ".csv";
    r.sensor = "gyro " + std::to_string(i + 1);
    for (int a = 0; a < 3; ++a) {
      Channel ch;
      ch.name = std::string("xyz").substr(static_cast<std::size_t>(a), 1);
      for (int t = 0; t < kSamples; ++t) {
        double v = 0.3 * (i + 1) - 0.2 * a + kSigma[static_cast<std::size_t>(i)](a) * n01(rng);
        if (i == 1 && a == 0 && t >= onset) v += step_dps;
        ch.rate_dps.push_back(v);
      }
      r.channels.push_back(std::move(ch));
    }
    for (int t = 0; t < kSamples; ++t) r.line.push_back(t + 1);
    b.recordings.push_back(std::move(r));
  }
  return b;
}

FuseOptions parity_options(fdi::DetectionTest test) {
  FuseOptions fo;
  fdi::DetectorOptions d;
  d.test = test;
  d.false_alarm_probability = 1e-3;
  fo.parity = d;
  fo.rate_hz = kParityRateHz;
  fo.max_size = 1;  // the selection is beside the point here
  return fo;
}

}  // namespace

TEST_CASE("recorded parity test: no fault, the per-sample alarm count is binomial at the design rate",
          "[recorded][parity]") {
  const Bed b = static_bed(5);
  const FuseResult res = fuse_recordings(b.recordings, b.problem, parity_options(fdi::DetectionTest::kPerSample));
  REQUIRE(res.parity);
  const ParityCheck& pc = *res.parity;
  CHECK(pc.sensors == 4);
  CHECK(pc.rows == 12);
  CHECK(pc.parity_dof == 9);
  CHECK(pc.decisions == static_cast<std::uint64_t>(kSamples));
  // Binomial(20000, 1e-3): mean 20, sd 4.5; P(X < 5) + P(X > 40) < 1e-4 (the false-failure
  // probability of this check; the record-mean removal changes the variance by 5e-5).
  CHECK(pc.alarms >= 5);
  CHECK(pc.alarms <= 40);
  CHECK(pc.alarm_rate.trials == pc.decisions);
  CHECK_THAT(pc.alarm_rate.method, Catch::Contains("valid only if the de-biased samples are white"));
  std::uint64_t blamed = 0;
  for (std::uint64_t c : pc.blamed_by_sensor) blamed += c;
  CHECK(blamed == pc.alarms);
  CHECK(pc.runs.size() == std::min<std::uint64_t>(pc.runs_total, 10));
  CHECK(std::isfinite(pc.runs.front().first_time_s));  // the time base comes from rate_hz
}

TEST_CASE("recorded parity test: a 2 deg/s step on sensor 2 is detected from its onset and blamed on sensor 2",
          "[recorded][parity]") {
  const int onset = 12000;
  const Bed b = static_bed(9, 2.0, onset);
  for (fdi::DetectionTest test : {fdi::DetectionTest::kPerSample, fdi::DetectionTest::kSlidingWindow,
                                  fdi::DetectionTest::kCusum}) {
    FuseOptions fo = parity_options(test);
    // The bias from the first 100 s (the record mean would spread the step over the
    // whole record).
    set_fusion_bias(fo, "calibration");
    fo.calibration_s = 100.0;
    const FuseResult res = fuse_recordings(b.recordings, b.problem, fo);
    REQUIRE(res.parity);
    const ParityCheck& pc = *res.parity;
    INFO("test " << pc.test);
    const std::int64_t onset_fused = onset - res.first_epoch;
    // The step is 17 sigma of its row: every decision after the onset alarms (the
    // per-sample detection probability there is 1 - 1e-30), blamed on sensor 2.
    const std::uint64_t after = static_cast<std::uint64_t>(static_cast<std::int64_t>(res.samples) - onset_fused);
    CHECK(pc.alarms >= after);
    CHECK(pc.blamed_by_sensor[1] >= after);
    CHECK(pc.blamed_by_sensor[1] >= 0.99 * static_cast<double>(pc.alarms));
    // The run that holds the onset: it starts there and runs to the end, sensor 2 blamed.
    bool found = false;
    for (const ParityAlarmRun& r : pc.runs) {
      if (r.last_sample < onset_fused) continue;
      found = true;
      CHECK(r.first_sample <= onset_fused + (test == fdi::DetectionTest::kCusum ? 3 : 0));
      CHECK(r.first_sample >= onset_fused - (test == fdi::DetectionTest::kSlidingWindow ? 10 : 0));
      CHECK(r.last_sample == static_cast<std::int64_t>(res.samples) - 1);
      CHECK(r.blamed_sensor == 1);
      break;
    }
    CHECK(found);
    if (test == fdi::DetectionTest::kCusum) CHECK(pc.alarm_rate.trials == 0);
    if (test == fdi::DetectionTest::kSlidingWindow)
      CHECK(pc.alarm_rate.trials == (pc.decisions + 9) / 10);  // every 10th decision
  }
}

TEST_CASE("recorded parity test: the report names the blamed file, in text, JSON and HDF5 form",
          "[recorded][parity]") {
  const Bed b = static_bed(9, 2.0, 15000);
  FuseOptions fo = parity_options(fdi::DetectionTest::kPerSample);
  set_fusion_bias(fo, "calibration");
  fo.calibration_s = 100.0;
  fo.parity_max_listed = 3;
  const FuseResult res = fuse_recordings(b.recordings, b.problem, fo);
  const std::vector<std::string> names = {"a.csv", "b.csv", "c.csv", "d.csv"};
  const std::string text = io::parity_table(*res.parity, names);
  CHECK_THAT(text, Catch::Contains("parity test on all 4 sensors (12 rows, 9 parity dof)"));
  CHECK_THAT(text, Catch::Contains(fmt::format("sensor 2 (b.csv): {};", res.parity->blamed_by_sensor[1])));
  REQUIRE(res.parity->runs_total > 3);  // false alarms before the onset, then the fault's run
  CHECK(res.parity->runs.size() == 3);
  CHECK_THAT(text, Catch::Contains(fmt::format("alarm runs: {} (the first 3 listed)", res.parity->runs_total)));
  const std::string json = io::parity_json_text(*res.parity, names);
  CHECK_THAT(json, Catch::Contains("\"blamed_name\":\"sensor 2 (b.csv)\""));
  const io::Group g = io::fusion_group(res);
  REQUIRE(g.groups.count("parity") == 1);
  CHECK(g.groups.at("parity").numbers.at("alarms") == static_cast<double>(res.parity->alarms));
}

TEST_CASE("recorded parity test: bad detector settings are refused naming the field", "[recorded][parity]") {
  const Bed b = static_bed(1);
  FuseOptions fo = parity_options(fdi::DetectionTest::kSlidingWindow);
  fo.parity->window_samples = 0;
  CHECK_THROWS_WITH(fuse_recordings(b.recordings, b.problem, fo), Catch::Contains("window_samples"));
}
