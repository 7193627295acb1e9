// One model, one schema (issue 11, Found 1, 2, 3, 7; issue 16's silent acceptances):
// sweep keys are validated against what the run reads, the three spellings of one
// simulation are gone, the noise has one source of truth, and the resolved
// configuration (overrides included) is what is stored and hashed.
#include <catch2/catch.hpp>

#include <fmt/format.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include <gyroarray/batch/study.hpp>
#include <gyroarray/io/simulation.hpp>
#include <gyroarray/io/study_array.hpp>

#include "support/study_runs.hpp"
#include "support/test_files.hpp"

using namespace gyroarray;
using namespace gyroarray::io;
using namespace gyroarray::batch;

namespace {

using gyroarray::batch::test::message_of;

// A monte_carlo study with one swept key.
std::string mc_study(const std::string& run_extra, const std::string& sweep) {
  return "study: x\narray: {platform: icosahedron, faces: table2, count: 2, sigma_dps: 0.04}\nruns:\n"
         "  - kind: monte_carlo\n    trials: 1\n    duration_s: 1\n" +
         run_extra + "    sweep: {" + sweep + "}\n";
}

Simulation parse_text(const std::string& text, SimulationSource source) {
  return parse_simulation(YNode::load_string(text, "c.yaml"), source);
}

}  // namespace

TEST_CASE("schema: a misspelt sweep key is an error at the sweep line, with a suggestion",
          "[batch][schema]") {
  // Found 1: these ran silently, every point giving the same result.
  CHECK_THAT(message_of(mc_study("", "noise.bias_walk: [0, 0.1]")),
             Catch::StartsWith("s.yaml:7:30: runs[0].noise.bias_walk: unknown key 'bias_walk'; did you "
                               "mean 'bias_walk_dps_rt_s'?"));
  CHECK_THAT(message_of(mc_study("", "windw: [11, 101]")),
             Catch::StartsWith("s.yaml:7:20: runs[0].windw: unknown key 'windw'; did you mean 'window'?"));
  CHECK_THAT(message_of(mc_study("", "trails: [1, 2, 3]")),
             Catch::Contains("unknown key 'trails'; did you mean 'trials'?"));
  // Keys that a sweep cannot change, and paths that name nothing the run reads.
  CHECK_THAT(message_of(mc_study("", "seed: [1, 2]")), Catch::Contains("cannot sweep 'seed'"));
  CHECK_THAT(message_of(mc_study("", "\"runs[1].name\": [1, 2]")), Catch::Contains("cannot sweep 'runs'"));
  CHECK_THAT(message_of(mc_study("", "name: [1, 2]")), Catch::Contains("cannot sweep 'name'"));
  const std::string planar =
      "study: x\narray:\n  dimension: planar\n  sensors:\n    - {type: planar, elevation_deg: 80, sigma_dps: 2}\n"
      "    - {type: planar, elevation_deg: 45, sigma_dps: 2}\nruns:\n  - kind: analytic\n"
      "    sweep: {\"array.sensors[5].elevation_deg\": [10, 20]}\n";
  CHECK_THAT(message_of(planar), Catch::Contains("sweep key 'array.sensors[5].elevation_deg' names no key"));
}

TEST_CASE("schema: sweeping a key that changes nothing is an error that says why", "[batch][schema]") {
  CHECK_THAT(message_of(mc_study("", "window: [11, 101]")),
             Catch::Contains("sweeping 'window' changes nothing: bias_method is none"));
  CHECK_THAT(message_of(mc_study("    noise: {gm_sigma_dps: 0}\n", "noise.gm_tau_s: [1, 10]")),
             Catch::Contains("changes nothing: noise.gm_sigma_dps is 0"));
  // The same key does change something with a moving average.
  CHECK(message_of(mc_study("    bias_method: moving-average\n", "window: [11, 51]")).empty());
}

TEST_CASE("schema: --dry-run shows the resolved value and unit of every swept key", "[batch][schema]") {
  const Study s = load_study_text(mc_study("    bias_method: moving-average\n", "window: [11, 51], noise.bias_walk_dps_rt_s: [1e-4]"), "s.yaml");
  REQUIRE(s.runs.size() == 2);
  REQUIRE(s.runs[1].sweep_resolved.size() == 2);
  CHECK(s.runs[1].sweep_resolved[0] == "window = 51 samples");
  CHECK(s.runs[1].sweep_resolved[1] == "noise.bias_walk_dps_rt_s = 0.0001 deg/s/sqrt(s)");
}

TEST_CASE("schema: a study run and a stand-alone file with the same keys give the same simulation",
          "[batch][schema]") {
  // Found 2: one vocabulary; the stand-alone form adds only `seed`.
  const std::string keys =
      "array: {platform: icosahedron, faces: \"1-4\", sigma_dps: 0.05}\nrate_hz: 50\nduration_s: 20\n"
      "trials: 3\nnoise: {bias_walk_dps_rt_s: 1e-4, gm_sigma_dps: 0.01, gm_tau_s: 5}\n"
      "quant_step_dps: 0.01\nquantization: truncate\nbias_method: moving-average-centred\nwindow: 31\n"
      "motion: {kind: sine, amplitude_deg: [10, 0, 0], frequency_hz: 0.2}\n";
  const Simulation a = parse_text(keys + "seed: 9\n", SimulationSource::kStandalone);
  std::string run = "study: x\nseed: 9\nruns:\n  - kind: monte_carlo\n";
  std::istringstream in(keys);
  for (std::string line; std::getline(in, line);) run += "    " + line + "\n";
  const YNode root = YNode::load_string(run, "s.yaml");
  const Simulation b = parse_simulation(root["runs"].at(0), SimulationSource::kStudyRun, &root);
  CHECK(a.array.H() == b.array.H());
  CHECK(a.array.R() == b.array.R());
  CHECK(a.options.rate_hz == b.options.rate_hz);
  CHECK(a.options.window == b.options.window);
  CHECK(a.options.bias_method == b.options.bias_method);
  CHECK(a.options.quantization == b.options.quantization);
  CHECK(a.options.errors.gm_tau_s == b.options.errors.gm_tau_s);
  CHECK(a.options.motion.frequency_hz == b.options.motion.frequency_hz);
  // The old simulate --config spellings are rejected with where the key went.
  CHECK_THROWS_WITH(parse_text("errors: {bias_dps: 1}\n", SimulationSource::kStandalone),
                    Catch::Contains("the error terms are now under 'noise'"));
  CHECK_THROWS_WITH(parse_text("faces: \"1-3\"\n", SimulationSource::kStandalone),
                    Catch::Contains("faces now go under 'array'"));
  CHECK_THROWS_WITH(parse_text("motion: {kind: sinusoid}\n", SimulationSource::kStandalone),
                    Catch::Contains("'sinusoid' is now spelled 'sine'"));
  CHECK_THROWS_WITH(parse_text("bias_method: moving_average\n", SimulationSource::kStandalone),
                    Catch::Contains("'moving_average' is now spelled 'moving-average'"));
  CHECK_THROWS_WITH(parse_text("quantization: none\n", SimulationSource::kStandalone),
                    Catch::Contains("quant_step_dps: 0"));
  // A study run takes the study's seed.
  const YNode seeded = YNode::load_string("study: x\nruns:\n  - {kind: monte_carlo, seed: 3}\n", "s.yaml");
  CHECK_THROWS_WITH(parse_simulation(seeded["runs"].at(0), SimulationSource::kStudyRun, &seeded),
                    Catch::Contains("the seed is set once for the whole study"));
}

TEST_CASE("schema: every default in the table is the default the parser uses", "[batch][schema]") {
  const Simulation empty = parse_text("{}\n", SimulationSource::kStandalone);
  for (const SchemaKey& k : simulation_schema()) {
    if (k.default_value.empty() || k.path == "array.faces" || k.path == "array.positions" ||
        k.path == "array.platform" || k.path == "array.sensor" || k.path.rfind("motion.", 0) == 0 ||
        k.path.rfind("faults[].", 0) == 0)
      continue;  // checked through the array, motion and one fault below
    const std::string dot = k.path.find('.') == std::string::npos ? "" : k.path.substr(0, k.path.find('.'));
    const std::string leaf = dot.empty() ? k.path : k.path.substr(dot.size() + 1);
    const std::string text = dot.empty() ? leaf + ": " + k.default_value + "\n"
                                         : dot + ": {" + leaf + ": " + k.default_value + "}\n";
    INFO(k.path << " = " << k.default_value);
    const Simulation given = parse_text(text, SimulationSource::kStandalone);
    CHECK(given.options.rate_hz == empty.options.rate_hz);
    CHECK(given.options.duration_s == empty.options.duration_s);
    CHECK(given.options.trials == empty.options.trials);
    CHECK(given.options.seed == empty.options.seed);
    CHECK(given.options.quant_step_dps == empty.options.quant_step_dps);
    CHECK(given.options.quantization == empty.options.quantization);
    CHECK(given.options.full_scale_dps == empty.options.full_scale_dps);
    CHECK(given.options.window == empty.options.window);
    CHECK(given.options.calibration_s == empty.options.calibration_s);
    CHECK(given.options.bias_method == empty.options.bias_method);
    CHECK(given.options.errors.gm_tau_s == empty.options.errors.gm_tau_s);
    CHECK(given.options.errors.bias_walk_dps_rt_s == empty.options.errors.bias_walk_dps_rt_s);
    CHECK(given.options.common_mode_rho == empty.options.common_mode_rho);
    CHECK(given.options.histogram_bins == empty.options.histogram_bins);
    CHECK(given.options.trials_per_chunk == empty.options.trials_per_chunk);
    CHECK(given.array.R() == empty.array.R());
  }
  const Simulation arr = parse_text(
      "array: {platform: icosahedron, faces: all, positions: 1, sensor: triad, sigma_dps: 0.04, "
      "reference_face: 1, reference_position: 1}\nmotion: {kind: static}\n",
      SimulationSource::kStandalone);
  CHECK(arr.array.H() == empty.array.H());
  CHECK(arr.array.R() == empty.array.R());
  // The defaults of a fault's keys, against a fault that gives only the required ones.
  const Simulation bare = parse_text("faults: [{sensor: 2, kind: spikes, spike_dps: 1}]\n", SimulationSource::kStandalone);
  std::string given = "faults: [{sensor: 2, kind: spikes, spike_dps: 1";
  for (const SchemaKey& k : simulation_schema())
    if (k.path.rfind("faults[].", 0) == 0 && !k.default_value.empty()) given += ", " + k.path.substr(9) + ": " + k.default_value;
  const Simulation full = parse_text(given + "}]\n", SimulationSource::kStandalone);
  REQUIRE(bare.options.faults.size() == 1);
  REQUIRE(full.options.faults.size() == 1);
  CHECK(full.options.faults[0].axis == bare.options.faults[0].axis);
  CHECK(full.options.faults[0].start_s == bare.options.faults[0].start_s);
  CHECK(full.options.faults[0].probability == bare.options.faults[0].probability);
  CHECK(full.options.faults[0].duration_s == bare.options.faults[0].duration_s);
  const Simulation sine = parse_text("motion: {kind: sine}\n", SimulationSource::kStandalone);
  CHECK(sine.options.motion.amplitude_deg == Eigen::Vector3d(30, 0, 0));
  CHECK(sine.options.motion.frequency_hz == 0.1);
}

TEST_CASE("schema: docs/simulation.md lists every key and flag of the parser", "[batch][schema][docs]") {
  std::ifstream in(std::string(GYROARRAY_SOURCE_DIR) + "/docs/simulation.md");
  REQUIRE(in);
  std::stringstream text;
  text << in.rdbuf();
  const std::string doc = text.str();
  const std::string begin = "<!-- simulation keys: begin -->\n", end = "<!-- simulation keys: end -->";
  const auto a = doc.find(begin), b = doc.find(end);
  REQUIRE(a != std::string::npos);
  REQUIRE(b != std::string::npos);
  // Regenerate: GYROARRAY_WRITE_SCHEMA_DOC=1 build/release/bin/batch_tests "[docs]" (or
  // paste the table this prints on failure).
  if (std::getenv("GYROARRAY_WRITE_SCHEMA_DOC")) {
    std::ofstream(std::string(GYROARRAY_SOURCE_DIR) + "/docs/simulation.md")
        << doc.substr(0, a + begin.size()) + simulation_schema_markdown() + doc.substr(b);
    return;
  }
  CHECK(doc.substr(a + begin.size(), b - a - begin.size()) == simulation_schema_markdown());
}

TEST_CASE("schema: the white-noise override keeps the array's correlations", "[batch][schema][noise]") {
  // Found 3: with rho = 0.9 between the x and y rows of each triad, sigma_y of the fused
  // rate must stay what the correlated R gives, not what independent rows would give.
  const std::string corr =
      "array:\n  sensors:\n    - {type: triad, rotation_vector_deg: [0, 0, 0], sigma_dps: 0.04}\n"
      "    - {type: triad, rotation_vector_deg: [0, 0, 90], sigma_dps: 0.04}\n"
      "  correlations:\n    - {rows: [1, 2], rho: 0.9}\n    - {rows: [4, 5], rho: 0.9}\n";
  const Simulation base = parse_text(corr, SimulationSource::kStandalone);
  const Simulation over = parse_text(corr + "noise: {sigma_dps: 0.1}\n", SimulationSource::kStandalone);
  REQUIRE_FALSE(over.array.diagonal_noise());
  CHECK(over.array.R()(0, 1) == Approx(0.9 * 0.01).epsilon(1e-14));
  CHECK(over.array.R() .isApprox(base.array.R() * (0.01 / 0.0016), 1e-14));
  // Sensors hold geometry only: every sigma comes from R, the one noise model.
  for (int r = 0; r < over.array.rows(); ++r) CHECK(over.array.sigma_row_dps()(r) == Approx(0.1).epsilon(1e-15));
  geometry::SensorArray a = base.array;
  Eigen::MatrixXd R = a.R();
  R(2, 2) = 0.01;
  a.set_noise_covariance(R);
  CHECK(a.axis_sigma_dps(0, 2) == Approx(0.1).epsilon(1e-15));
  CHECK(a.axis_sigma_dps(1, 0) == Approx(0.04).epsilon(1e-15));
  // A common mode on top of a full covariance is refused, not silently combined.
  CHECK_THROWS_WITH(parse_text(corr + "noise: {common_mode_rho: 0.3}\n", SimulationSource::kStandalone),
                    Catch::Contains("already has a full noise covariance"));
}

TEST_CASE("schema: --reduced is part of the stored and hashed configuration", "[batch][schema][provenance]") {
  // Found 7: the reduced run's partial was reused by the full run.
  const std::string text = mc_study("", "trials: [1, 2]") + "reduced:\n  runs[0].duration_s: 0.5\n";
  const Study full = load_study_text(text, "s.yaml");
  const Study red = load_study_text(text, "s.yaml", {}, true);
  CHECK(config_hash(full.resolved_yaml) != config_hash(red.resolved_yaml));
  CHECK_THAT(red.resolved_yaml, Catch::Contains("duration_s: 0.5"));
  CHECK_THAT(red.runs[0].resolved_yaml, Catch::Contains("duration_s: 0.5"));
  CHECK_THAT(full.runs[0].resolved_yaml, Catch::Contains("duration_s: 1"));
  // A reduced: path that names nothing is an error, not ignored.
  CHECK_THAT(message_of(text + "  runs[0].windw: 3\n", true), Catch::Contains("runs[0].windw: unknown key 'windw'; did you mean 'window'? (from the study's reduced: map)"));
}

TEST_CASE("schema: duplicate keys, empty values and huge integers are rejected", "[batch][schema][robust]") {
  // Issue 16: the first of two duplicate keys silently won; `trials:` with no value used
  // the default; 4294967297 was truncated to 1.
  CHECK_THAT(message_of("study: x\nruns:\n  - kind: monte_carlo\n    trials: 2\n    trials: 0\n"),
             Catch::Contains("s.yaml:5:5: trials: duplicate key 'trials'"));
  CHECK_THAT(message_of("study: x\nruns:\n  - kind: monte_carlo\n    kind: analytic\n"),
             Catch::Contains("duplicate key 'kind'"));
  CHECK_THAT(message_of("study: x\narray: {platform: icosahedron}\nruns:\n  - kind: monte_carlo\n    trials:\n"),
             Catch::Contains("runs[0].trials: expected an integer, got nothing"));
  CHECK_THROWS_WITH(parse_text("trials:\n", SimulationSource::kStandalone),
                    Catch::Contains("trials: expected an integer, got nothing"));
  CHECK_THROWS_WITH(parse_text("array: {faces: [1, 4294967297]}\n", SimulationSource::kStandalone),
                    Catch::Contains("'4294967297' is outside 1..20"));
  CHECK_THROWS_WITH(parse_text("array: {positions: 4294967297}\n", SimulationSource::kStandalone),
                    Catch::Contains("outside 1..3"));
  CHECK_THROWS_WITH(parse_text("array: {reference_face: -2147483648}\n", SimulationSource::kStandalone),
                    Catch::Contains("expected an integer in 1..20"));
  CHECK_THROWS_WITH(parse_text("trials: 4294967296\n", SimulationSource::kStandalone),
                    Catch::Contains("expected an integer in 1..4294967295"));
  CHECK_THROWS_WITH(parse_text("motion: {kind: sine, frequency_hz: 1e300}\n", SimulationSource::kStandalone),
                    Catch::Contains("below half the sample rate"));
  // A 30 000-character study name is refused cleanly (it crashed the regex name check).
  CHECK_THAT(message_of("study: " + std::string(30000, 'a') + "\nruns: [{kind: analytic}]\n"),
             Catch::Contains("at most 100 letters"));
}

TEST_CASE("schema: array.measured_noise carries the K and B the fit identified, B as a Gauss-Markov bias",
          "[batch][schema][measured]") {
  gyroarray::recorded::testing::TempDir dir("measured_terms");
  // Sensor 1: K 20 deg/h/sqrt(h) on x and z, B 36 deg/h on y and z (floor at 40 s);
  // sensor 2: nothing identified (.nan), its rows keep the keys' terms.
  const std::string noise = dir.write(
      "noise.yaml",
      "measured_noise:\n  sensors:\n"
      "    - {name: g1, sigma_dps: [0.05, 0.05, 0.05], rate_random_walk_deg_h_rt_h: [20.0, .nan, 20.0],\n"
      "       bias_instability_deg_h: [.nan, 36.0, 36.0], tau_at_adev_min_s: [40.0, 40.0, 40.0]}\n"
      "    - {name: g2, sigma_dps: [0.04, 0.04, 0.04], rate_random_walk_deg_h_rt_h: [.nan, .nan, .nan],\n"
      "       bias_instability_deg_h: [.nan, .nan, .nan], tau_at_adev_min_s: [40.0, 40.0, 40.0]}\n");
  const Simulation t = parse_text("array: {platform: icosahedron, faces: table2, count: 2, measured_noise: " + noise +
                                      "}\nnoise: {bias_sigma_dps: 0.05}\n",
                                  SimulationSource::kStandalone);
  REQUIRE(t.options.axis_errors.size() == 6);
  const auto& e = t.options.axis_errors;
  CHECK(e[0].bias_walk_dps_rt_s == Approx(20.0 / 216000.0).epsilon(1e-15));  // deg/h/sqrt(h) -> deg/s/sqrt(s)
  CHECK(e[1].bias_walk_dps_rt_s == 0.0);
  CHECK(e[0].gm_sigma_dps == 0.0);
  // The Gauss-Markov bias whose Allan deviation peaks on the flicker floor 0.66428 B at 40 s.
  CHECK(e[1].gm_sigma_dps == Approx(1.0760 * 0.01).epsilon(1e-4));
  CHECK(e[1].gm_tau_s == Approx(40.0 / 1.89267).epsilon(1e-5));
  for (int r = 3; r < 6; ++r) {
    CHECK(e[static_cast<std::size_t>(r)].bias_walk_dps_rt_s == 0.0);
    CHECK(e[static_cast<std::size_t>(r)].gm_sigma_dps == 0.0);
  }
  for (const auto& x : e) CHECK(x.bias_sigma_dps == 0.05);  // the keys' terms stay on every row
  // Check the mapping itself: the Gauss-Markov Allan deviation at its peak equals 0.66428 B.
  const double s = e[1].gm_sigma_dps, T = e[1].gm_tau_s, tau = 40.0, x = tau / T;
  const double avar = 2 * s * s * T / tau * (1 - (3 - 4 * std::exp(-x) + std::exp(-2 * x)) / (2 * x));
  CHECK(std::sqrt(avar) == Approx(std::sqrt(2 * std::log(2.0) / 3.14159265358979323846) * 0.01).epsilon(1e-6));
  // One source per term: the file or the keys.
  std::string error = "no error";
  try {
    parse_text("array: {platform: icosahedron, faces: 1-2, measured_noise: " + noise +
                   "}\nnoise: {bias_walk_dps_rt_s: 1e-4}\n",
               SimulationSource::kStandalone);
  } catch (const InvalidInput& ex) {
    error = ex.what();
  }
  CHECK_THAT(error, Catch::Contains("give noise.bias_walk_dps_rt_s or the file, not both"));
}

TEST_CASE("schema: noise.kalibr_file puts one characterised gyro's noise on every sensor",
          "[batch][schema][kalibr]") {
  gyroarray::recorded::testing::TempDir dir("kalibr_noise");
  // Per-axis N 0.01, 0.02, 0.03 deg/sqrt(s) and K 1e-4, 2e-4, 3e-4 deg/s/sqrt(s), in the
  // file's units (x pi/180); the one Kalibr value is the largest axis.
  const double d2r = 3.14159265358979323846 / 180.0;
  const std::string imu = dir.write(
      "imu.yaml", fmt::format("gyroscope_noise_density: {:.17g}\ngyroscope_random_walk: {:.17g}\n"
                              "update_rate: 200.0\ngyroarray_axes: [x, y, z]\n"
                              "gyroarray_gyroscope_noise_density: [{:.17g}, {:.17g}, {:.17g}]\n"
                              "gyroarray_gyroscope_random_walk: [{:.17g}, {:.17g}, {:.17g}]\n",
                              0.03 * d2r, 3e-4 * d2r, 0.01 * d2r, 0.02 * d2r, 0.03 * d2r, 1e-4 * d2r,
                              2e-4 * d2r, 3e-4 * d2r));
  auto sim = [&](const std::string& extra) {
    return parse_text("array: {platform: icosahedron, faces: 1-2" + extra + "}\nrate_hz: 400\n"
                      "noise: {kalibr_file: " + imu + ", bias_sigma_dps: 0.05}\n",
                      SimulationSource::kStandalone);
  };
  const Simulation t = sim("");
  REQUIRE(t.array.rows() == 6);
  REQUIRE(t.options.axis_errors.size() == 6);
  for (int r = 0; r < 6; ++r) {
    const int axis = t.array.row_index()[static_cast<std::size_t>(r)].second;
    // White sigma per sample = N sqrt(rate): 0.01 sqrt(400) = 0.2 deg/s on x.
    CHECK(std::sqrt(t.array.R()(r, r)) == Approx(0.01 * (axis + 1) * 20.0).epsilon(1e-12));
    CHECK(t.options.axis_errors[static_cast<std::size_t>(r)].bias_walk_dps_rt_s ==
          Approx(1e-4 * (axis + 1)).epsilon(1e-12));
    // The other noise keys still apply to every axis.
    CHECK(t.options.axis_errors[static_cast<std::size_t>(r)].bias_sigma_dps == 0.05);
  }
  // Single-axis sensors take the largest axis (Kalibr's one value per IMU).
  const Simulation s1 = sim(", sensor: single-axis");
  REQUIRE(s1.array.rows() == 2);
  CHECK(std::sqrt(s1.array.R()(1, 1)) == Approx(0.03 * 20.0).epsilon(1e-12));
  CHECK(s1.options.axis_errors[1].bias_walk_dps_rt_s == Approx(3e-4).epsilon(1e-12));
  // One source of white noise and walk: the file or the keys, not both.
  auto message = [&](const std::string& noise) {
    try {
      parse_text("array: {platform: icosahedron, faces: 1}\nnoise: {" + noise + "}\n", SimulationSource::kStandalone);
    } catch (const InvalidInput& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CHECK_THAT(message("kalibr_file: " + imu + ", sigma_dps: 0.1"),
             Catch::Contains("give noise.kalibr_file or noise.sigma_dps, not both"));
  CHECK_THAT(message("kalibr_file: " + imu + ", bias_walk_dps_rt_s: 1e-4"),
             Catch::Contains("give noise.kalibr_file or noise.bias_walk_dps_rt_s, not both"));
  // A file that is not there: the key, at its line and column.
  CHECK_THAT(message("kalibr_file: " + dir.file("none.yaml")), Catch::StartsWith("c.yaml:2:22: noise.kalibr_file:"));
}
