// Selection and fusion of recorded data: simulate four static triads on test-bed faces,
// characterise them, pick the best k with the optimizer and fuse; the measured 1-sigma
// of the fused rate must match the prediction.
#include <fmt/format.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "geometry/platform.hpp"
#include "optim/search.hpp"
#include "sim/monte_carlo.hpp"
#include "studies/recorded/characterize.hpp"
#include "studies/recorded/fuse.hpp"
#include "test_files.hpp"

using namespace gyroarray;
using namespace gyroarray::recorded;

namespace {

constexpr double kRateHz = 50.0;
constexpr double kQ = 1.0 / 14.375;

struct Bed {
  geometry::Platform platform = geometry::icosahedron();
  std::vector<int> faces;                    // 0-based
  std::vector<Eigen::Vector3d> sigma_dps = {
      {0.08, 0.08, 0.10}, {0.12, 0.11, 0.12}, {0.09, 0.10, 0.09}, {0.20, 0.18, 0.22}};
  std::vector<Recording> recordings;
  sim::SimSummary summary;
};

Bed simulate_bed(double duration_s) {
  Bed b;
  const std::vector<int> table2 = geometry::testbed_table2_faces();
  std::vector<geometry::Sensor> sensors;
  for (int i = 0; i < 4; ++i) {
    b.faces.push_back(table2[static_cast<std::size_t>(i)] - 1);
    sensors.push_back(geometry::triad_on_face(b.platform, b.faces.back(), 0,
                                              b.sigma_dps[static_cast<std::size_t>(i)], 0, 0,
                                              fmt::format("gyro {}", i + 1)));
  }
  sim::SimOptions o;
  o.rate_hz = kRateHz;
  o.duration_s = duration_s;
  o.trials = 1;
  o.seed = 77;
  o.threads = 1;
  o.quant_step_dps = kQ;
  o.record_trials = 1;
  o.errors.bias_dps = 0.4;
  b.summary = sim::simulate(geometry::SensorArray(sensors), o);
  const sim::TimeSeries& ts = b.summary.series.at(0);
  for (int i = 0; i < 4; ++i) {
    Recording r;
    r.source = fmt::format("gyro_{}.txt", i + 1);
    r.sensor = fmt::format("gyro {}", i + 1);
    r.quant_step_dps = kQ;
    const char* names[3] = {"gyro_x", "gyro_y", "gyro_z"};
    for (int a = 0; a < 3; ++a)
      r.channels.push_back({names[a], ts.channel_error_dps[static_cast<std::size_t>(3 * i + a)]});
    for (std::size_t k = 0; k < r.channels[0].rate_dps.size(); ++k)
      r.line.push_back(static_cast<std::int64_t>(k + 1));
    b.recordings.push_back(std::move(r));
  }
  return b;
}

}  // namespace

TEST_CASE("fuse: the best k of four simulated triads fuse to the predicted 1-sigma",
          "[recorded][fuse]") {
  const Bed bed = simulate_bed(400.0);  // 20 000 samples per axis
  CharacterizeOptions co;
  co.rate_hz = kRateHz;
  const auto chars = characterize(bed.recordings, co);
  std::vector<Eigen::Vector3d> measured;
  for (const auto& c : chars)
    measured.emplace_back(c.axes[0].moments.std, c.axes[1].moments.std, c.axes[2].moments.std);
  const optim::SearchProblem problem = optim::mapped_triads(bed.platform, bed.faces, {0}, measured);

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
  std::vector<geometry::Sensor> sensors;
  for (int i = 0; i < 2; ++i)
    sensors.push_back(geometry::triad_on_face(bed.platform, bed.faces[static_cast<std::size_t>(i)], 0,
                                              bed.sigma_dps[static_cast<std::size_t>(i)]));
  FuseOptions fo;
  fo.bias = FusionBias::kCalibrationWindow;
  fo.calibration_s = 10.0;
  fo.rate_hz = kRateHz;
  const std::vector<Recording> two(bed.recordings.begin(), bed.recordings.begin() + 2);
  const FuseResult res = fuse_recordings(two, listed_sensors_problem(sensors), fo);
  CHECK(res.samples == 5000 - 500);
  REQUIRE(res.by_size.size() == 2);
  const geometry::Analysis an = geometry::analyze(geometry::SensorArray(sensors));
  CHECK(res.by_size[1].predicted_sigma_dps(0) == Approx(an.sigma_axis_dps(0) * std::sqrt(1.0 + 1.0 / 500.0)));
  CHECK_THAT(res.bias_note, Catch::Contains("first 500 samples"));
}
