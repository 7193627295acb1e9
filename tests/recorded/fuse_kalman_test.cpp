// fuse --method kalman (issue 14): the Kalman filter over the recorded rates of every k,
// beside WLS. Simulated triads with a bias walk: the measured 1-sigma of the filter's
// fused rate sits on the prediction (stationary Riccati value plus the common-mode drift
// about its mean). The real MPU6050 pieces (skipped, with a warning, when the data are
// absent; GYROARRAY_SHARED_DATA_DIR overrides ../shared/data): their noise is not white,
// so only what holds for any spectrum is asserted there, and the WLS limit to 1e-12.
//
// Intervals: the filter's output is correlated in time, so the chi-square interval of its
// std uses the effective number of samples n / (1 + 2 sum rho_l^2) from the predicted
// autocorrelation (Bartlett's approximation), combined with the common-mode drift's
// spread (one realisation of a walk, relative variance 0.8; recorded/fuse.hpp). At 99.9 %
// confidence over the 12 checks of the simulated case the nominal false-failure
// probability is at most 1.2 %. Measured on seeds 1-300 (2026-12-24): no case failed
// (of the 3600 checks at 90 % confidence, 5.4 % missed); with the stationary part's
// samples alone, as before, 13 of the 300 cases failed (4.3 %), nearly all with the
// prediction above the interval.
#include <fmt/format.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <gyroarray/geometry/platform.hpp>
#include <gyroarray/io/import.hpp>
#include <gyroarray/optim/search.hpp>
#include <gyroarray/recorded/characterize.hpp>
#include <gyroarray/recorded/fuse.hpp>
#include <gyroarray/sim/monte_carlo.hpp>

using namespace gyroarray;
using namespace gyroarray::recorded;

namespace {

constexpr double kKalmanRateHz = 50.0;

std::vector<Recording> simulated_triads(const geometry::Platform& p, const std::vector<int>& faces, double walk,
                                        double duration_s) {
  std::vector<geometry::SensorSpec> sensors;
  for (std::size_t i = 0; i < faces.size(); ++i)
    sensors.push_back({geometry::triad_on_face(p, faces[i], 0), Eigen::Vector3d::Constant(0.05 + 0.02 * static_cast<double>(i))});
  sim::SimOptions o;
  o.rate_hz = kKalmanRateHz;
  o.duration_s = duration_s;
  o.trials = 1;
  o.seed = 1414;
  o.threads = 1;
  o.quantization = sim::Quantization::kNone;
  o.record_trials = 1;
  o.errors.bias_walk_dps_rt_s = walk;
  o.errors.bias_dps = 0.3;
  const sim::SimSummary s = sim::simulate(geometry::SensorArray(sensors), o);
  std::vector<Recording> recs;
  for (std::size_t i = 0; i < faces.size(); ++i) {
    Recording r;
    r.source = fmt::format("sim_{}.txt", i + 1);
    r.sensor = fmt::format("gyro {}", i + 1);
    const char* names[3] = {"x", "y", "z"};
    for (int a = 0; a < 3; ++a) r.channels.push_back({names[a], s.series.at(0).channel_error_dps.at(3 * i + static_cast<std::size_t>(a))});
    for (std::size_t k = 0; k < r.channels[0].rate_dps.size(); ++k) r.line.push_back(static_cast<std::int64_t>(k + 1));
    recs.push_back(std::move(r));
  }
  return recs;
}

void check_filter(const FuseResult& res, double rate_hz, double wls_tolerance) {
  for (const FusedSize& f : res.by_size) {
    INFO("k = " << f.k);
    REQUIRE(f.filter);
    for (int a = 0; a < f.dimension; ++a) {
      INFO("axis " << a << ": predicted " << f.filter->predicted_sigma_dps(a) << ", measured "
                   << f.filter->measured_sigma_dps(a) << " [" << f.filter->measured_low_dps(a) << ", "
                   << f.filter->measured_high_dps(a) << "]");
      CHECK(f.filter->predicted_sigma_dps(a) >= f.filter->measured_low_dps(a));
      CHECK(f.filter->predicted_sigma_dps(a) <= f.filter->measured_high_dps(a));
      // Less per-sample noise than WLS, the same white-noise density.
      CHECK(f.filter->measured_sigma_dps(a) < f.measured_sigma_dps(a));
      const double wls_arw = f.predicted_sigma_dps(a) * std::sqrt(1.0 / rate_hz) * 60.0;
      CHECK(f.filter->arw_deg_rt_h(a) == Approx(wls_arw).epsilon(wls_tolerance));
    }
  }
}

}  // namespace

TEST_CASE("fuse --method kalman: simulated triads with a bias walk, measured filter 1-sigma as predicted for every k",
          "[recorded][fuse][kalman]") {
  const geometry::Platform ico = geometry::icosahedron();
  const std::vector<int> table2 = geometry::testbed_table2_faces();
  const std::vector<int> faces = {table2[0] - 1, table2[1] - 1, table2[2] - 1, table2[3] - 1};
  const double walk = 5e-4;
  const std::vector<Recording> recs = simulated_triads(ico, faces, walk, 600.0);
  CharacterizeOptions co;
  co.rate_hz = kKalmanRateHz;
  const auto chars = characterize(recs, co);
  std::vector<Eigen::Vector3d> measured;
  for (const auto& c : chars) measured.emplace_back(c.axes[0].moments.std, c.axes[1].moments.std, c.axes[2].moments.std);
  const optim::SearchProblem problem = optim::mapped_triads(ico, faces, {0}, measured);
  FuseOptions fo;
  fo.rate_hz = kKalmanRateHz;
  fo.confidence = 0.999;
  sim::FilterFusionOptions f;
  f.q_rate_dps2_per_s = 0.5;
  fo.filter = f;
  fo.filter_noise.assign(4, std::vector<sim::AxisErrors>(3));
  for (auto& r : fo.filter_noise)
    for (auto& e : r) e.bias_walk_dps_rt_s = walk;  // the simulated truth
  const FuseResult res = fuse_recordings(recs, problem, fo);
  REQUIRE(res.by_size.size() == 4);
  REQUIRE(res.filter_rate_dps.size() == 4);
  CHECK_THAT(res.filter_description, Catch::Contains("random-walk rate"));
  // The WLS prediction uses the measured sigmas; the filter's ARW equals the WLS density
  // of the same R (the measured std includes the record-mean factor 1 - 1/N: 1e-4).
  check_filter(res, kKalmanRateHz, 1e-3);
  // A moving average before the filter is refused in the user's words.
  FuseOptions bad = fo;
  set_fusion_bias(bad, "moving-average");
  CHECK_THROWS_WITH(fuse_recordings(recs, problem, bad), Catch::Contains("method kalman: the filter needs"));
}

TEST_CASE("fuse --method kalman: an unconstrained rate without bias states is the per-sample WLS fusion "
          "(record mean and known biases), every sample of every k to 1e-12",
          "[recorded][fuse][kalman][wls-limit]") {
  const geometry::Platform ico = geometry::icosahedron();
  const std::vector<int> table2 = geometry::testbed_table2_faces();
  const std::vector<int> faces = {table2[0] - 1, table2[1] - 1, table2[2] - 1, table2[3] - 1};
  const std::vector<Recording> recs = simulated_triads(ico, faces, 0.0, 60.0);
  std::vector<Eigen::Vector3d> sig;
  for (std::size_t i = 0; i < faces.size(); ++i) sig.push_back(Eigen::Vector3d::Constant(0.05 + 0.02 * static_cast<double>(i)));
  const optim::SearchProblem problem = optim::mapped_triads(ico, faces, {0}, sig);
  for (const char* bias : {"mean", "known"}) {
    INFO("bias " << bias);
    FuseOptions fo;
    fo.rate_hz = kKalmanRateHz;
    set_fusion_bias(fo, bias);
    if (std::string(bias) == "known") fo.known_bias_dps.assign(4, std::vector<double>{0.25, -0.1, 0.05});
    sim::FilterFusionOptions f;
    f.rate_model = sim::FilterRateModel::kUnconstrained;
    f.bias_model = sim::FilterBiasModel::kNone;
    fo.filter = f;
    const FuseResult res = fuse_recordings(recs, problem, fo);
    REQUIRE(res.filter_rate_dps.size() == res.fused_rate_dps.size());
    REQUIRE(res.fused_rate_dps.size() == 4);
    double worst = 0.0, scale = 0.0;
    for (std::size_t i = 0; i < res.fused_rate_dps.size(); ++i)
      for (std::size_t a = 0; a < 3; ++a)
        for (std::size_t k = 0; k < res.fused_rate_dps[i][a].size(); ++k) {
          worst = std::max(worst, std::abs(res.filter_rate_dps[i][a][k] - res.fused_rate_dps[i][a][k]));
          scale = std::max(scale, std::abs(res.fused_rate_dps[i][a][k]));
        }
    CHECK(scale > 0.01);
    CHECK(worst <= 1e-12);
  }
}

TEST_CASE("fuse --method kalman: the data sheet of the recorded virtual gyro (one raw channel, WLS and the "
          "filter at the largest k), the filter's fit above 1 / f_3dB",
          "[recorded][fuse][kalman][datasheet]") {
  const geometry::Platform ico = geometry::icosahedron();
  const std::vector<int> table2 = geometry::testbed_table2_faces();
  const std::vector<Recording> recs =
      simulated_triads(ico, {table2[0] - 1, table2[1] - 1, table2[2] - 1}, 0.0, 200.0);
  FusionGeometry geometry;
  geometry.triads.faces = {table2[0] - 1, table2[1] - 1, table2[2] - 1};
  MeasuredFuseOptions mo;
  mo.rate_hz = kKalmanRateHz;
  const MeasuredFusion wls_only = fuse_measured(recs, geometry, mo);
  CHECK_FALSE(wls_only.datasheet);  // no filter, no data sheet
  sim::FilterFusionOptions f;
  f.q_rate_dps2_per_s = 0.5;
  mo.fuse.filter = f;
  const MeasuredFusion mf = fuse_measured(recs, geometry, mo);
  REQUIRE(mf.datasheet);
  REQUIRE(mf.datasheet->channels.size() == 3);
  CHECK_THAT(mf.datasheet->channels[0].channel, Catch::StartsWith("one gyro (gyro"));
  CHECK(mf.datasheet->channels[1].channel == "WLS k=3 x");
  CHECK(mf.datasheet->channels[2].channel == "Kalman k=3 x");
  const double f3 = mf.result.by_size.back().filter->f_3db_hz(0);
  REQUIRE(f3 > 0.0);
  CHECK(mf.datasheet->channels[1].allan.points.front().tau_s == Approx(1.0 / kKalmanRateHz));
  CHECK(mf.datasheet->channels[2].allan.points.front().tau_s >= 1.0 / f3);
  CHECK(mf.datasheet->channels[2].allan.points.front().tau_s < 2.0 / f3);
  for (const ChannelAllan& c : mf.datasheet->channels) {
    INFO(c.channel << ": " << c.note);
    CHECK(c.fit.has_value());
  }
}

TEST_CASE("fuse --method kalman on the real MPU6050 pieces (skipped when ../shared/data is absent): "
          "measured against predicted for k = 1..4",
          "[recorded][fuse][kalman][real]") {
  // GYROARRAY_SHARED_DATA_DIR in the environment points elsewhere (a worktree whose
  // ../shared is not the data's folder).
  const char* env = std::getenv("GYROARRAY_SHARED_DATA_DIR");
  const std::string mat = std::string(env && *env ? env : GYROARRAY_SHARED_DATA_DIR) + "/mpu6050_static_10min.mat";
  if (!std::filesystem::exists(mat)) {
    WARN("skipped: " << mat << " not found");
    return;
  }
  io::ImportOptions o;
  o.format = io::FileFormat::kMat;
  o.dataset = "gyroBuffer";
  o.time_column = 0;
  o.channel_names = {"x", "y", "z"};
  o.quant_step_dps = 1.0 / 131.0;
  const Recording whole = io::import_file(mat, o).recording;
  // Four consecutive 16 000-sample pieces, as scripts/mpu6050_pieces.py cuts them; each
  // piece on its own uniform time base at the mean rate (the host clock is jittery).
  std::vector<Recording> pieces;
  for (int i = 0; i < 4; ++i) {
    Recording r;
    r.source = fmt::format("mpu_part{}", i + 1);
    r.sensor = r.source;
    r.quant_step_dps = whole.quant_step_dps;
    for (const Channel& ch : whole.channels)
      r.channels.push_back({ch.name, std::vector<double>(ch.rate_dps.begin() + i * 16000, ch.rate_dps.begin() + (i + 1) * 16000)});
    for (int k = 0; k < 16000; ++k) r.line.push_back(whole.line[static_cast<std::size_t>(i * 16000 + k)]);
    pieces.push_back(std::move(r));
  }
  const double rate = (static_cast<double>(whole.size()) - 1.0) / (whole.time_s->back() - whole.time_s->front());
  // The command's path (gyroarray fuse --testbed --method kalman): fuse_measured
  // characterises the pieces and gives the filter each axis' identified K.
  FusionGeometry geometry;
  geometry.triads.faces = geometry::testbed_table2_faces();
  geometry.triads.faces.resize(4);
  for (int& f : geometry.triads.faces) f -= 1;
  MeasuredFuseOptions mo;
  mo.rate_hz = rate;
  mo.fuse.confidence = 0.999;
  sim::FilterFusionOptions f;
  f.q_rate_dps2_per_s = 1.0;
  mo.fuse.filter = f;
  const MeasuredFusion mf = fuse_measured(pieces, geometry, mo);
  const FuseResult& res = mf.result;
  REQUIRE(res.by_size.size() == 4);
  // The real gyro's noise is not white (a sensor axis carries a periodic component: lag
  // 1..3 autocorrelations about -0.1, -0.18, +0.26), which the filter's low-pass removes
  // and the white-noise prediction does not know of: the measured filter 1-sigma sits up
  // to 5 % below the prediction on body x (docs/kalman.md). Checked here: what holds for
  // any noise spectrum.
  for (const FusedSize& fs : res.by_size) {
    INFO("k = " << fs.k);
    REQUIRE(fs.filter);
    for (int a = 0; a < fs.dimension; ++a) {
      CHECK(fs.filter->measured_sigma_dps(a) < fs.measured_sigma_dps(a));
      CHECK(fs.filter->predicted_sigma_dps(a) < fs.predicted_sigma_dps(a));
      const double wls_arw = fs.predicted_sigma_dps(a) * std::sqrt(1.0 / rate) * 60.0;
      CHECK(fs.filter->arw_deg_rt_h(a) == Approx(wls_arw).epsilon(1e-3));
    }
  }
  // The WLS limit on the real data: an unconstrained rate without bias states is the
  // per-sample WLS fusion of the same de-biased rates, to round-off.
  MeasuredFuseOptions wo = mo;
  sim::FilterFusionOptions u;
  u.rate_model = sim::FilterRateModel::kUnconstrained;
  u.bias_model = sim::FilterBiasModel::kNone;
  wo.fuse.filter = u;
  const FuseResult w = fuse_measured(pieces, geometry, wo).result;
  REQUIRE(w.filter_rate_dps.size() == w.fused_rate_dps.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < w.fused_rate_dps.size(); ++i)
    for (std::size_t a = 0; a < 3; ++a)
      for (std::size_t k = 0; k < w.fused_rate_dps[i][a].size(); ++k)
        worst = std::max(worst, std::abs(w.filter_rate_dps[i][a][k] - w.fused_rate_dps[i][a][k]));
  CHECK(worst <= 1e-12);
}
