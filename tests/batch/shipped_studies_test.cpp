// Every shipped study (studies/*.yaml) runs here in its reduced form (`reduced:`
// overrides: fewer trials, shorter runs, coarser grids) and its key numbers are checked.
//
// Statistical checks compare a sampled 1-sigma s from n samples with its prediction p:
// for Gaussian samples s/p - 1 has standard deviation 1/sqrt(2(n-1)); each check allows
// z = 4 of them (false-failure probability 6e-5 per check; below 0.3 % for the ~40 checks
// here), plus, for quantized data, the 0.7 % bound on the q^2/12 model's own error at
// sigma/q >= 0.5 (Widrow and Kollar, Quantization Noise, 2008, ch. 5) where it applies.
// Rates of the fdi studies (false alarm, detection) must hold their closed form inside
// the exact Clopper-Pearson interval at 1 - 1e-6 of their counts: false-failure
// probability at most 1e-6 per check, 2e-5 for the 20 such checks.
#include <catch2/catch.hpp>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <gyroarray/batch/study.hpp>
#include <gyroarray/io/results.hpp>
#include <gyroarray/sim/detection.hpp>

#include "support/study_runs.hpp"

using namespace gyroarray::io;
using namespace gyroarray::batch;
namespace fs = std::filesystem;

namespace {

using gyroarray::batch::test::d0;
using gyroarray::batch::test::dv;
using gyroarray::batch::test::Ran;
using gyroarray::batch::test::run_shipped;

void check_sigma(double simulated, double predicted, double samples, double model_error_rel) {
  const double tol = 4.0 / std::sqrt(2.0 * (samples - 1.0)) + model_error_rel;
  CHECK(std::abs(simulated / predicted - 1.0) < tol);
}

}  // namespace

TEST_CASE("shipped study table3: every set ties and 1-sigma = 0.04/sqrt(k), Table 3",
          "[studies][shipped]") {
  const auto r = run_shipped("table3");
  const Group& b = r->run("0000_table3").groups.at("by_size");
  const auto& sigma = dv(b, "best_mean_sigma");
  const auto& im = dv(b, "best_improvement");
  REQUIRE(sigma.size() == 12);
  for (int k = 1; k <= 12; ++k) {
    CHECK(sigma[k - 1] == Approx(0.04 / std::sqrt(k)).epsilon(1e-12));
    CHECK(im[k - 1] == Approx((1 - 1 / std::sqrt(k)) * 100).margin(1e-9));
    CHECK(dv(b, "all_tie")[k - 1] == 1.0);
    CHECK(dv(b, "ties")[k - 1] == dv(b, "configurations")[k - 1]);
  }
  // Table 3 rounded to 4 digits, as the thesis printed it.
  const double table3[] = {0.0400, 0.0283, 0.0231, 0.0200, 0.0179, 0.0163,
                           0.0151, 0.0141, 0.0133, 0.0126, 0.0121, 0.0115};
  for (int k = 0; k < 12; ++k) CHECK(std::round(sigma[k] * 1e4) / 1e4 == Approx(table3[k]).margin(1e-12));
  CHECK_THAT(r->run("0000_table3").attributes.at("tie_report"), Catch::Contains("every configuration"));
}

TEST_CASE("shipped study planar_pair: PI minimum 8 at 90 deg separation; MC matches (2.8)",
          "[studies][shipped]") {
  const auto r = run_shipped("planar_pair");
  double best = 1e300, sep = 0;
  int infinite = 0;
  for (const auto& [id, g] : r->root.groups.at("runs").groups) {
    if (g.attributes.at("name") != "pi_grid") continue;
    const double pi = d0(g, "trace_P");
    const double e1 = std::stod(g.attributes.at("sweep.array.sensors[0].elevation_deg"));
    const double e2 = std::stod(g.attributes.at("sweep.array.sensors[1].elevation_deg"));
    const double s = std::sin((e1 - e2) * M_PI / 180.0);
    if (std::isinf(pi)) {
      ++infinite;
      CHECK(std::abs(s) < 1e-12);
      continue;
    }
    CHECK(pi == Approx(8.0 / (s * s)).epsilon(1e-10));  // (2.14)
    if (pi < best) {
      best = pi;
      sep = std::abs(e1 - e2);
    }
  }
  CHECK(infinite > 0);
  CHECK(best == Approx(8.0).epsilon(1e-12));
  CHECK((sep == 90.0 || sep == 270.0));
  // The bad pair is worse than either sensor alone.
  const Group* bad = nullptr;
  const Group* bad_mc = nullptr;
  const Group* good_mc = nullptr;
  for (const auto& [id, g] : r->root.groups.at("runs").groups) {
    if (g.attributes.at("name") == "bad_pair_80_45") bad = &g;
    if (g.attributes.at("name") == "bad_pair_80_45_mc") bad_mc = &g;
    if (g.attributes.at("name") == "good_pair_30_120_mc") good_mc = &g;
  }
  REQUIRE(bad);
  REQUIRE(bad_mc);
  REQUIRE(good_mc);
  CHECK(dv(*bad, "sigma_axis")[0] > 2.0);
  CHECK(dv(*bad, "sigma_axis")[1] > 2.0);
  for (const Group* g : {bad_mc, good_mc}) {
    for (int a = 0; a < 2; ++a) check_sigma(dv(*g, "simulated_sigma")[a], dv(*g, "white_only_sigma")[a], 10000, 0.0);
  }
}

TEST_CASE("shipped study three_gyro_sine: fused errors under the maneuver match the prediction",
          "[studies][shipped]") {
  const auto r = run_shipped("three_gyro_sine");
  const Group& g = r->run("0001_sine_maneuver");
  const double n = d0(g, "samples_per_channel");
  for (int a = 0; a < 2; ++a) {
    check_sigma(dv(g, "simulated_sigma")[a], dv(g, "predicted_sigma")[a], n, 0.007);
    // Unbiased fusion: the pooled mean error is within 4 standard errors of zero. Its
    // variance is sigma^2/n from the samples plus sigma_w^2/(Nc T) from the calibration
    // means (Nc = 1000 samples in 10 s, common to each of the T trials); sigma stands in
    // for sigma_w (conservative, as quantization adds to it).
    const double trials = d0(g, "trials");
    const double se = dv(g, "predicted_sigma")[a] * std::sqrt(1.0 / n + 1.0 / (1000.0 * trials));
    CHECK(std::abs(dv(g.groups.at("fused"), "mean")[a]) < 4.0 * se);
  }
}

TEST_CASE("shipped study table3_mc: simulated 1-sigma follows the prediction for k = 1..12",
          "[studies][shipped]") {
  const auto r = run_shipped("table3_mc");
  int k = 0;
  for (const auto& [id, g] : r->root.groups.at("runs").groups) {
    ++k;
    CHECK(dv(g, "white_only_sigma")[0] == Approx(0.04 / std::sqrt(k)).epsilon(1e-12));
    const double n = d0(g, "samples_per_channel");
    for (int a = 0; a < 3; ++a) check_sigma(dv(g, "simulated_sigma")[a], dv(g, "predicted_sigma")[a], n, 0.007);
  }
  CHECK(k == 12);
}

TEST_CASE("shipped study free_geometry: NLopt reaches 9 sigma^2/N; icosahedron normals do not always",
          "[studies][shipped]") {
  const auto r = run_shipped("free_geometry");
  for (const auto& [id, g] : r->root.groups.at("runs").groups) {
    const double bound = d0(g, "bound");
    CHECK(std::abs(d0(g, "gap_rel")) < 1e-9);
    CHECK(d0(g, "platform_best_value") >= bound * (1 - 1e-12));
  }
  // N = 3 on icosahedron normals misses the bound, N = 4 and 6 reach it.
  CHECK(d0(r->run("0000_single_axis"), "platform_best_value") > d0(r->run("0000_single_axis"), "bound") * 1.1);
  CHECK(d0(r->run("0001_single_axis"), "platform_best_value") == Approx(d0(r->run("0001_single_axis"), "bound")).epsilon(1e-12));
  CHECK(d0(r->run("0003_single_axis"), "platform_best_value") == Approx(d0(r->run("0003_single_axis"), "bound")).epsilon(1e-12));
}

TEST_CASE("shipped study anisotropic_triads: positions matter, free optimum is no worse",
          "[studies][shipped]") {
  const auto r = run_shipped("anisotropic_triads");
  const Group& one = r->run("0000_position_1_only").groups.at("by_size");
  const Group& all = r->run("0001_all_positions").groups.at("by_size");
  bool differs = false;
  for (std::size_t k = 0; k < dv(one, "size").size(); ++k) {
    CHECK(dv(all, "best_value")[k] <= dv(one, "best_value")[k] * (1 + 1e-12));
    differs |= dv(all, "median")[k] != dv(one, "median")[k] || dv(all, "worst_value")[k] != dv(one, "worst_value")[k];
  }
  CHECK(differs);
  for (const auto& [id, g] : r->root.groups.at("runs").groups) {
    if (g.attributes.at("kind") != "optimize") continue;
    CHECK(d0(g, "value") <= d0(g, "platform_best_value") * (1 + 1e-9));
  }
}

TEST_CASE("shipped study ma_window: a long window leaves a strong bias walk in",
          "[studies][shipped]") {
  const auto r = run_shipped("ma_window");
  // Points: walk K in {0, 3e-4, 3e-3} (slowest) x window {11, 101, 1001, 10001}.
  const auto& runs = r->root.groups.at("runs").groups;
  std::vector<const Group*> p;
  for (const auto& [id, g] : runs) p.push_back(&g);
  REQUIRE(p.size() == 12);
  for (int i = 0; i < 4; ++i) {  // no walk: simulated follows the white-noise prediction
    const Group& g = *p[static_cast<std::size_t>(i)];
    for (int a = 0; a < 3; ++a)
      check_sigma(dv(g, "simulated_sigma")[a], dv(g, "predicted_sigma")[a], d0(g, "samples_per_channel"), 0.007);
  }
  // With a walk the samples are dependent: the interval is between trials (T = 8 in the
  // reduced form). The prediction includes the walk's residual after the M-point
  // average, so the simulated sigma^2 must sit on it within 7.9 of its between-trial
  // standard errors (two-sided P(|t_7| > 7.9) = 1e-4 per check; 24 checks).
  for (int i = 4; i < 12; ++i) {
    const Group& g = *p[static_cast<std::size_t>(i)];
    CHECK_THAT(g.attributes.at("interval_method"), Catch::StartsWith("between-trial, Satterthwaite chi-square (8 trials)"));
    for (int a = 0; a < 3; ++a) {
      const double se = dv(g, "simulated_variance_se")[a];
      const double sim = dv(g, "simulated_sigma")[a], pred = dv(g, "predicted_sigma")[a];
      CHECK(std::abs(sim * sim - pred * pred) < 7.9 * se);
    }
  }
  // The walk term is in the prediction: at K = 3e-3 and M = 10001 the predicted 1-sigma
  // exceeds the white-noise one of the same window (point 3) by the closed form
  // K^2 dt (M-1)(2M-1)/(6M) through the fusion (docs/sim.md): about 7 %.
  const double ratio = dv(*p[11], "predicted_sigma")[0] / dv(*p[3], "predicted_sigma")[0];
  CHECK(ratio > 1.05);
  CHECK(ratio < 1.10);
}

TEST_CASE("shipped study fault_tolerant: optimum after one loss is no worse than the best cone",
          "[studies][shipped]") {
  const auto r = run_shipped("fault_tolerant");
  int n = 0;
  for (const auto& [id, g] : r->root.groups.at("runs").groups) {
    ++n;
    CHECK(d0(g, "success") == 1.0);
    CHECK(d0(g, "value") <= d0(g, "cone_best_value") * (1 + 1e-9));
  }
  CHECK(n == 5);
}

TEST_CASE("every shipped study (studies/*.yaml, YAML only) parses and validates in its full and reduced forms",
          "[studies][shipped][dry-run]") {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(std::string(GYROARRAY_SOURCE_DIR) + "/studies")) {
    if (!e.is_regular_file()) continue;
    INFO(e.path().string());
    CHECK(e.path().extension() == ".yaml");  // the folder holds study files only
    if (e.path().extension() == ".yaml") names.push_back(e.path().string());
  }
  std::sort(names.begin(), names.end());
  REQUIRE(names.size() >= 12);
  for (const std::string& file : names) {
    INFO(file);
    for (const bool reduced : {false, true}) {
      INFO("reduced " << reduced);
      Study s;
      REQUIRE_NOTHROW(s = load_study(file, {}, reduced));
      CHECK(!s.runs.empty());
      for (const PreparedRun& r : s.runs) CHECK(static_cast<bool>(r.execute));
    }
  }
}

namespace {

// A closed form inside the Clopper-Pearson interval at 1 - 1e-6 of the counts stored
// beside a rate (false-failure probability at most 1e-6 per check).
void check_on_closed_form(const Group& det, const std::string& rate, double closed_form) {
  const std::vector<double>& c = dv(det, rate + "_counts");
  const gyroarray::sim::Proportion p = gyroarray::sim::clopper_pearson(
      static_cast<std::uint64_t>(c[0]), static_cast<std::uint64_t>(c[1]), 1.0 - 1e-6);
  INFO(rate << ": " << c[0] << " of " << c[1] << ", closed form " << closed_form);
  CHECK(p.low <= closed_form);
  CHECK(closed_form <= p.high);
}

}  // namespace

TEST_CASE("shipped study isolability_design: isolability costs the test bed 0.44 % of trace; six free "
          "axes reach the Welch bound; the weighted sum is a tight frame that is also the most isolable",
          "[studies][shipped][isolability]") {
  const auto r = run_shipped("isolability_design");
  const double isolable = dv(r->run("0000_testbed_8_isolable").groups.at("by_size"), "best_value")[0];
  const double precise = dv(r->run("0001_testbed_8_precise").groups.at("by_size"), "best_value")[0];
  CHECK(isolable == Approx(5.638887527e-4).epsilon(1e-9));
  CHECK(precise == Approx(5.614081729e-4).epsilon(1e-9));
  CHECK(isolable > precise);
  // Icosahedron normals: no 5-7 axis set has max_cos <= 0.5; at k = 8 the best one is
  // 1.88e-3 (deg/s)^2, above the tight-frame 9 sigma^2 / 8 = 1.8e-3.
  const Group& normals = r->run("0002_normals_isolable").groups.at("by_size");
  for (std::size_t k = 0; k < 3; ++k) CHECK(std::isinf(dv(normals, "best_value")[k]));
  CHECK(dv(normals, "best_value")[3] == Approx(1.88e-3).epsilon(1e-9));
  CHECK(d0(r->run("0003_six_max_cos"), "value") == Approx(1.0 / std::sqrt(5.0)).epsilon(1e-6));
  CHECK(d0(r->run("0004_six_trace_and_cos"), "value") ==
        Approx(9 * 0.04 * 0.04 / 6 + 1e-3 / std::sqrt(5.0)).epsilon(1e-6));
}

TEST_CASE("shipped study fdi_six_gyros: cone |cos| 2/3, dodecahedron 1/sqrt 5; simulated false alarms "
          "and detections on their chi-square closed forms; isolation at twice the MDF",
          "[studies][shipped][fdi]") {
  const auto r = run_shipped("fdi_six_gyros");
  const Group& cone = r->runs("cone_metrics").at(0)->groups.at("metrics");
  const Group& dodec = r->runs("dodecahedron_metrics").at(0)->groups.at("metrics");
  CHECK(d0(cone, "largest_abs_cos") == Approx(2.0 / 3.0).epsilon(1e-12));
  CHECK(d0(dodec, "largest_abs_cos") == Approx(1.0 / std::sqrt(5.0)).epsilon(1e-12));
  // Both tight frames: every signature has norm 1 / (sqrt 2 sigma), the same MDF.
  CHECK(d0(cone, "mdf_step_per_sample") == Approx(d0(dodec, "mdf_step_per_sample")).epsilon(1e-9));
  for (const char* name : {"cone_step_size", "dodecahedron_step_size"}) {
    const auto pts = r->runs(name);
    REQUIRE(pts.size() == 3);
    for (const Group* g : pts) {
      const Group& det = g->groups.at("simulation").groups.at("detection");
      check_on_closed_form(det, "false_alarm", 1e-3);
      check_on_closed_form(det, "detection", d0(det, "detection_closed_form"));
    }
  }
  for (const char* name : {"cone_isolation_2mdf", "dodecahedron_isolation_2mdf"}) {
    const Group& det = r->runs(name).at(0)->groups.at("simulation").groups.at("detection");
    INFO(name);
    CHECK(d0(det, "detected_trials") == 1.0);
    CHECK(d0(det, "correct_isolation") >= 0.99);
    // Without the faulty gyro: trace(P) = 2 sigma^2 for either frame.
    CHECK(dv(det, "trace_P_reconfigured")[0] == Approx(2.0 * 0.04 * 0.04).epsilon(1e-9));
    CHECK(std::abs(dv(det, "trace_P_reconfigured")[1] / dv(det, "trace_P_reconfigured")[0] - 1.0) < 0.05);
  }
}

TEST_CASE("shipped study fdi_testbed: |cos| 1/11, detection on the closed form, every fault kind found and "
          "its gyro isolated", "[studies][shipped][fdi]") {
  const auto r = run_shipped("fdi_testbed");
  const Group& m = r->runs("metrics").at(0)->groups.at("metrics");
  CHECK(d0(m, "largest_abs_cos") == Approx(1.0 / 11.0).epsilon(1e-12));
  CHECK(d0(m, "mdf_step_per_sample") == Approx(0.349263).epsilon(1e-5));
  const auto steps = r->runs("step_size");
  REQUIRE(steps.size() == 3);
  for (const Group* g : steps) {
    const Group& det = g->groups.at("simulation").groups.at("detection");
    check_on_closed_form(det, "false_alarm", 1e-3);
    check_on_closed_form(det, "detection", d0(det, "detection_closed_form"));
  }
  const Group& iso = r->runs("isolation_2mdf").at(0)->groups.at("simulation").groups.at("detection");
  CHECK(d0(iso, "correct_isolation") >= 0.99);
  // Gyro 5 failing in each way: detected in every trial. (Isolation is checked where the
  // full study's rates are near 1: step, stuck, dropout, CUSUM on the ramp.)
  for (const char* kind : {"step", "ramp", "ramp_cusum", "stuck", "noise", "dropout", "scale", "spikes"}) {
    INFO(kind);
    const Group& det = r->runs(kind).at(0)->groups.at("simulation").groups.at("detection");
    CHECK(d0(det, "detected_trials") == 1.0);
  }
  for (const char* kind : {"stuck", "dropout", "ramp_cusum"}) {
    INFO(kind);
    const Group& det = r->runs(kind).at(0)->groups.at("simulation").groups.at("detection");
    CHECK(d0(det, "correct_isolation") == 1.0);
  }
}
