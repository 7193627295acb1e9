// Raw simulated outputs (io/raw_output.hpp): what the engine produced, bit for bit, in
// HDF5 and CSV; nothing left behind on failure; the same bits for any thread count.
#include <catch2/catch.hpp>

#include <sys/stat.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gyroarray/core/stop.hpp>
#include <gyroarray/io/raw_output.hpp>
#include <gyroarray/io/results.hpp>
#include <gyroarray/io/simulation.hpp>
#include <gyroarray/io/yaml.hpp>
#include <gyroarray/sim/monte_carlo.hpp>

#include "support/test_files.hpp"

using namespace gyroarray;
using recorded::testing::TempDir;

namespace {

io::Simulation parse(const std::string& yaml) {
  return io::parse_simulation(io::YNode::load_string(yaml, "raw.yaml"), io::SimulationSource::kStandalone);
}

const char* kSine =
    "array: {platform: icosahedron, faces: 1-3}\n"
    "rate_hz: 50\nduration_s: 30\ntrials: 5\nseed: 7\n"
    "noise: {sigma_dps: 0.04, bias_walk_dps_rt_s: 0.001}\n"
    "bias_method: calibration\ncalibration_s: 2\n"
    "motion: {kind: sine, amplitude_deg: [30, 10, 0], frequency_hz: 0.2, phase_deg: 15}\n"
    "raw_output: {trials: '1,4'}\n";

std::vector<std::string> write_raw(const io::Simulation& s, const std::string& path, io::RawFormat f,
                                   int threads) {
  sim::SimOptions o = s.options;
  o.threads = threads;
  const sim::MonteCarlo mc(s.array, o);
  io::RawOutput sink(path, f, o.raw_trials, io::raw_output_info(s.array, o));
  mc.run_all({}, {}, &sink);
  return sink.commit();
}

std::vector<std::vector<double>> read_csv(const std::string& path, std::string* header = nullptr) {
  std::ifstream in(path);
  std::string line;
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (line[0] == 't') {
      if (header) *header = line;
      continue;
    }
    std::vector<double> r;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) r.push_back(std::strtod(cell.c_str(), nullptr));
    rows.push_back(r);
  }
  return rows;
}

}  // namespace

TEST_CASE("raw output: the chosen trials' outputs and true rate, HDF5 and CSV alike, bit for bit",
          "[io][raw_output]") {
  const io::Simulation s = parse(kSine);
  REQUIRE(s.options.raw_trials == std::vector<std::int64_t>{0, 3});
  TempDir dir("raw");
  const auto h5 = write_raw(s, dir.file("raw.h5"), io::RawFormat::kHdf5, 2);
  REQUIRE(h5 == std::vector<std::string>{dir.file("raw.h5")});
  const io::Group g = io::read_hdf5(h5[0]);
  const std::int64_t Nc = 100, total = Nc + 1500;  // 2 s + 30 s at 50 Hz
  const int rows = s.array.rows();
  REQUIRE(g.groups.count("trial_000001") == 1);
  REQUIRE(g.groups.count("trial_000004") == 1);
  CHECK(g.groups.size() == 2);
  const io::Dataset& m = g.groups.at("trial_000001").datasets.at("measured_dps");
  const io::Dataset& w = g.groups.at("trial_000001").datasets.at("true_rate_dps");
  REQUIRE(m.shape == std::vector<std::uint64_t>{static_cast<std::uint64_t>(total), static_cast<std::uint64_t>(rows)});
  REQUIRE(w.shape == std::vector<std::uint64_t>{static_cast<std::uint64_t>(total), 3});
  CHECK(m.units == "deg/s");
  const io::Dataset& t = g.datasets.at("time_s");
  CHECK(t.data.front() == -2.0);
  CHECK(t.data[static_cast<std::size_t>(Nc)] == 0.0);
  CHECK(g.datasets.at("H").shape == std::vector<std::uint64_t>{static_cast<std::uint64_t>(rows), 3});
  CHECK(g.datasets.at("R_dps2").data[0] == Approx(0.0016).epsilon(1e-15));
  CHECK(g.numbers.at("rate_hz") == 50.0);
  // The true rate: static during the calibration, then 2 pi f A cos(2 pi f t + phase).
  for (std::int64_t e = 0; e < total; e += 37) {
    const double tt = t.data[static_cast<std::size_t>(e)];
    for (int c = 0; c < 3; ++c) {
      const double A = c == 0 ? 30.0 : c == 1 ? 10.0 : 0.0;
      const double expect = e < Nc ? 0.0 : 2 * kPi * 0.2 * A * std::cos(2 * kPi * 0.2 * tt + 15.0 * kPi / 180.0);
      CHECK(w.data[static_cast<std::size_t>(e * 3 + c)] == Approx(expect).margin(1e-12));
    }
  }
  // Quantized at the default 0.0697 deg/s: every output is an integer number of steps.
  for (double v : m.data) CHECK(std::abs(v / 0.0697 - std::round(v / 0.0697)) < 1e-9);
  // The measured minus the projected true rate is the noise: its spread is at least the
  // white 0.04 deg/s and, with the walk and quantization, below 0.3 (a loose physical bound).
  double ss = 0.0;
  for (std::int64_t e = 0; e < total; ++e)
    for (int r = 0; r < rows; ++r) {
      double proj = 0.0;
      for (int c = 0; c < 3; ++c) proj += g.datasets.at("H").data[static_cast<std::size_t>(r * 3 + c)] *
                                          w.data[static_cast<std::size_t>(e * 3 + c)];
      const double d = m.data[static_cast<std::size_t>(e * rows + r)] - proj;
      ss += d * d;
    }
  const double rms = std::sqrt(ss / static_cast<double>(total * rows));
  CHECK(rms > 0.04);
  CHECK(rms < 0.3);

  // CSV: one file per trial, the same numbers to the last bit (17 significant digits).
  const auto csv = write_raw(s, dir.file("raw.csv"), io::RawFormat::kCsv, 1);
  REQUIRE(csv == std::vector<std::string>{dir.file("raw_trial1.csv"), dir.file("raw_trial4.csv")});
  std::string header;
  const auto rowsv = read_csv(csv[0], &header);
  CHECK(header.rfind("t_s,true_x_dps,true_y_dps,true_z_dps,", 0) == 0);
  REQUIRE(rowsv.size() == static_cast<std::size_t>(total));
  for (std::size_t e = 0; e < rowsv.size(); ++e) {
    REQUIRE(rowsv[e].size() == static_cast<std::size_t>(4 + rows));
    CHECK(rowsv[e][0] == t.data[e]);
    for (int r = 0; r < rows; ++r)
      if (rowsv[e][static_cast<std::size_t>(4 + r)] != m.data[e * static_cast<std::size_t>(rows) + static_cast<std::size_t>(r)])
        FAIL("CSV and HDF5 differ at epoch " << e << " row " << r + 1);
  }
}

TEST_CASE("raw output: the same bits for 1 and 2 threads, and for one trial chosen or two",
          "[io][raw_output][determinism]") {
  const io::Simulation s = parse(kSine);
  io::Simulation one = s;
  one.options.raw_trials = {3};
  TempDir dir("rawdet");
  const io::Group a = io::read_hdf5(write_raw(s, dir.file("a.h5"), io::RawFormat::kHdf5, 1)[0]);
  const io::Group b = io::read_hdf5(write_raw(s, dir.file("b.h5"), io::RawFormat::kHdf5, 2)[0]);
  const io::Group c = io::read_hdf5(write_raw(one, dir.file("c.h5"), io::RawFormat::kHdf5, 2)[0]);
  CHECK(a == b);
  CHECK(c.groups.at("trial_000004") == a.groups.at("trial_000004"));
}

TEST_CASE("raw output: a stopped run or an unwritable target leaves nothing behind", "[io][raw_output][hostile]") {
  const io::Simulation s = parse(kSine);
  TempDir dir("rawfail");
  std::atomic<bool> flag{true};
  {
    const sim::MonteCarlo mc(s.array, s.options);
    io::RawOutput sink(dir.file("stopped.h5"), io::RawFormat::kHdf5, s.options.raw_trials,
                       io::raw_output_info(s.array, s.options));
    CHECK_THROWS_AS(mc.run_all({}, core::StopToken(&flag), &sink), core::Interrupted);
    CHECK_THROWS_WITH(sink.commit(), Catch::Contains("not written completely"));
  }
  CHECK(std::filesystem::is_empty(dir.file("")));
  REQUIRE(::mkfifo(dir.file("fifo.h5").c_str(), 0600) == 0);
  CHECK_THROWS_WITH(io::RawOutput(dir.file("fifo.h5"), io::RawFormat::kHdf5, s.options.raw_trials,
                                  io::raw_output_info(s.array, s.options)),
                    Catch::Contains("not a regular file"));
  CHECK_THROWS_WITH(io::RawOutput(dir.file("no/raw.csv"), io::RawFormat::kCsv, s.options.raw_trials,
                                  io::raw_output_info(s.array, s.options)),
                    Catch::Contains("does not exist"));
}

TEST_CASE("raw output keys: validated in the user's words", "[io][raw_output][schema]") {
  const std::string base = "array: {platform: icosahedron, faces: 1-3}\ntrials: 5\n";
  CHECK_THROWS_WITH(parse(base + "raw_output: {trials: '6'}\n"), Catch::Contains("raw_output.trials") &&
                                                                      Catch::Contains("outside 1..5"));
  CHECK_THROWS_WITH(parse(base + "raw_output: {trails: 1}\n"), Catch::Contains("did you mean 'trials'"));
  CHECK_THROWS_WITH(parse(base + "raw_output: {trials: 1, format: xls}\n"), Catch::Contains("hdf5") &&
                                                                                Catch::Contains("csv"));
  CHECK(parse(base + "raw_output: {trials: [2, 5], format: csv}\n").options.raw_trials ==
        std::vector<std::int64_t>{1, 4});
}

TEST_CASE("raw output: what the sensors put out, output faults included", "[io][raw_output][faults]") {
  // Sensor 2 (rows 4-6) freezes at 1 s, sensor 3 (rows 7-9) drops out (reads 0) at 2 s:
  // the raw outputs show both, from their first faulty epoch on, and nothing before.
  const io::Simulation s = parse(
      "array: {platform: icosahedron, faces: 1-4}\n"
      "rate_hz: 50\nduration_s: 4\ntrials: 2\nseed: 5\n"
      "noise: {sigma_dps: 0.2}\n"
      "faults:\n"
      "  - {kind: stuck, sensor: 2, start_s: 1}\n"
      "  - {kind: dropout, sensor: 3, start_s: 2}\n"
      "raw_output: {trials: '1'}\n");
  TempDir dir("rawfault");
  const io::Group g = io::read_hdf5(write_raw(s, dir.file("f.h5"), io::RawFormat::kHdf5, 1)[0]);
  const io::Dataset& m = g.groups.at("trial_000001").datasets.at("measured_dps");
  const std::size_t rows = 12, total = 200;
  REQUIRE(m.shape == std::vector<std::uint64_t>{total, rows});
  auto at = [&](std::size_t e, std::size_t r) { return m.data[e * rows + r]; };
  std::size_t moved_before_stuck = 0, moved_after_stuck = 0, nonzero_before_dropout = 0, nonzero_after = 0;
  for (std::size_t e = 1; e < total; ++e)
    for (std::size_t r = 3; r < 6; ++r)  // frozen at its value of epoch 50 (t = 1 s)
      (e <= 50 ? moved_before_stuck : moved_after_stuck) += at(e, r) != at(e - 1, r);
  for (std::size_t e = 0; e < total; ++e)
    for (std::size_t r = 6; r < 9; ++r) (e < 100 ? nonzero_before_dropout : nonzero_after) += at(e, r) != 0.0;
  // sigma 0.2 against a 0.0697 step: consecutive samples differ most of the time.
  CHECK(moved_before_stuck > 60);
  CHECK(moved_after_stuck == 0);
  CHECK(nonzero_before_dropout > 150);
  CHECK(nonzero_after == 0);
}
