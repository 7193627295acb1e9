#include <fmt/format.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gyroarray/io/import.hpp>
#include <gyroarray/recorded/check.hpp>

#include "support/test_files.hpp"

using namespace gyroarray::recorded;
using namespace gyroarray::io;

namespace {

constexpr double kCheckQ = 1.0 / 14.375;  // ITG-3200 LSB [deg/s]

/// One Razor sample: time [ms] and gyro xyz [deg/s]; accel and mag are fixed.
struct Sample {
  double t_ms;
  double gx, gy, gz;
};

std::string razor_text(const std::vector<Sample>& s) {
  std::string text;
  for (const Sample& x : s)
    text += fmt::format("{:.3f},12,-7,260,250,-120,33,{:.6f},{:.6f},{:.6f}\n", x.t_ms, x.gx, x.gy,
                        x.gz);
  return text;
}

/// n quantized samples at 50 Hz around the given biases, white noise 1-sigma 0.1 deg/s.
std::vector<Sample> clean_samples(int n, unsigned seed, double bx = 0.3, double by = -0.5,
                                  double bz = 1.1) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.1);
  auto quant = [](double v) { return kCheckQ * std::round(v / kCheckQ); };
  std::vector<Sample> s;
  for (int k = 0; k < n; ++k)
    s.push_back({20.0 * k, quant(bx + noise(rng)), quant(by + noise(rng)), quant(bz + noise(rng))});
  return s;
}

/// The crafted files live in one temporary directory, removed when the tests end.
testing::TempDir& scratch() {
  static testing::TempDir dir("check");
  return dir;
}

/// Writes `text` to the file `name` and imports it.
Imported text_file(const std::string& text, const std::string& name, const ImportOptions& o) {
  return import_file(scratch().write(name, text), o);
}

Imported razor(const std::vector<Sample>& s, const std::string& name) {
  ImportOptions o;
  o.format = FileFormat::kRazor;
  return text_file(razor_text(s), name, o);
}

std::vector<Finding> of_kind(const CheckReport& rep, FindingKind kind) {
  std::vector<Finding> out;
  for (const Finding& f : rep.findings)
    if (f.kind == kind) out.push_back(f);
  return out;
}

}  // namespace

TEST_CASE("check: a clean quantized 50 Hz file gives no warnings or errors", "[recorded][check]") {
  const auto s = clean_samples(200, 1);
  CheckOptions o;
  o.quant_step_dps = kCheckQ;
  o.full_scale_dps = 2000.0;
  const CheckReport rep = check_recordings({razor(s, "clean.txt")}, o);
  CHECK(rep.count(Severity::kError) == 0);
  CHECK(rep.count(Severity::kWarning) == 0);
  REQUIRE(rep.files.size() == 1);
  CHECK(rep.files[0].rate_median_hz == Approx(50.0));
  CHECK(rep.files[0].jitter_ratio == Approx(0.0).margin(1e-9));
  CHECK(rep.files[0].gaps == 0);
}

TEST_CASE("check: values beyond full scale are errors on their lines and channel",
          "[recorded][check]") {
  auto s = clean_samples(100, 2);
  s[39].gx = 2100.0;  // lines 40-41
  s[40].gx = 2200.0;
  s[69].gz = -2500.0;  // line 70
  CheckOptions o;
  o.full_scale_dps = 2000.0;
  const CheckReport rep = check_recordings({razor(s, "fs.txt")}, o);
  const auto f = of_kind(rep, FindingKind::kBeyondFullScale);
  REQUIRE(f.size() == 2);
  CHECK(f[0].channel == "gyro_x");
  CHECK(f[0].first_line == 40);
  CHECK(f[0].last_line == 41);
  CHECK(f[0].count == 2);
  CHECK(f[0].severity == Severity::kError);
  CHECK(f[1].channel == "gyro_z");
  CHECK(f[1].first_line == 70);
  CHECK(f[1].last_line == 70);
  CHECK(rep.open_errors() == 2);
  CHECK(rep.recordings[0].size() == 100);  // reject: unchanged
}

TEST_CASE("check: rates off the declared quantization step are found on their lines",
          "[recorded][check]") {
  auto s = clean_samples(100, 3);
  for (int k = 9; k < 12; ++k) s[static_cast<std::size_t>(k)].gy = 0.05;  // lines 10-12, 0.72 LSB
  CheckOptions o;
  o.quant_step_dps = kCheckQ;
  const CheckReport rep = check_recordings({razor(s, "q.txt")}, o);
  const auto f = of_kind(rep, FindingKind::kNotQuantized);
  REQUIRE(f.size() == 1);
  CHECK(f[0].channel == "gyro_y");
  CHECK(f[0].first_line == 10);
  CHECK(f[0].last_line == 12);
  CHECK(f[0].count == 3);
}

TEST_CASE("check: duplicate and backward timestamps name both lines", "[recorded][check]") {
  auto s = clean_samples(100, 4);
  s[19].t_ms = s[18].t_ms;         // line 20 repeats line 19
  s[49].t_ms = s[48].t_ms - 15.0;  // line 50 goes back
  const CheckReport rep = check_recordings({razor(s, "t.txt")}, CheckOptions{});
  const auto d = of_kind(rep, FindingKind::kDuplicateTime);
  REQUIRE(d.size() == 1);
  CHECK(d[0].first_line == 19);
  CHECK(d[0].last_line == 20);
  const auto b = of_kind(rep, FindingKind::kNonMonotonicTime);
  REQUIRE(b.size() == 1);
  CHECK(b[0].first_line == 49);
  CHECK(b[0].last_line == 50);
  CHECK(b[0].value == Approx(-0.015));
}

TEST_CASE("check: a gap is a warning between the two lines around it, with its length",
          "[recorded][check]") {
  auto s = clean_samples(100, 5);
  s.erase(s.begin() + 60, s.begin() + 70);  // line 60 (t = 1.18 s) then line 61 (t = 1.40 s)
  const CheckReport rep = check_recordings({razor(s, "gap.txt")}, CheckOptions{});
  const auto g = of_kind(rep, FindingKind::kGap);
  REQUIRE(g.size() == 1);
  CHECK(g[0].severity == Severity::kWarning);
  CHECK(g[0].first_line == 60);
  CHECK(g[0].last_line == 61);
  CHECK(g[0].value == Approx(0.22));
  CHECK(rep.files[0].largest_gap_s == Approx(0.22));
  CHECK(rep.open_errors() == 0);
}

TEST_CASE("check: sample-rate jitter is reported as std of the steps over the median step",
          "[recorded][check]") {
  auto s = clean_samples(400, 6);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> step(10.0, 30.0);  // std/median ~ 5.77/20 = 0.29
  for (std::size_t k = 1; k < s.size(); ++k) s[k].t_ms = s[k - 1].t_ms + step(rng);
  const CheckReport rep = check_recordings({razor(s, "jit.txt")}, CheckOptions{});
  const auto j = of_kind(rep, FindingKind::kJitter);
  REQUIRE(j.size() == 1);
  CHECK(j[0].first_line == 1);
  CHECK(j[0].last_line == 400);
  CHECK(j[0].value == Approx(0.29).margin(0.04));
  CHECK(rep.files[0].jitter_ratio == Approx(j[0].value));
}

TEST_CASE("check: magnetometer numbers in one sensor's gyro columns are out of family",
          "[recorded][check][family]") {
  const auto s1 = clean_samples(300, 11, 0.3, -0.5, 1.1);
  const auto s3 = clean_samples(300, 13, -0.8, 0.2, 0.4);
  // Sensor 2: the field mapping put the magnetometer (raw counts, ~ +-500) into the gyro
  // fields, as in the founding study's logs (REFERENCE.md section 6).
  auto s2 = clean_samples(300, 12);
  std::mt19937 rng(5);
  std::normal_distribution<double> mag_noise(0.0, 2.0);
  for (auto& x : s2) {
    x.gx = std::round(250.0 + mag_noise(rng));
    x.gy = std::round(-120.0 + mag_noise(rng));
    x.gz = std::round(433.0 + mag_noise(rng));
  }
  const CheckReport rep =
      check_recordings({razor(s1, "razor_1.txt"), razor(s2, "razor_2.txt"), razor(s3, "razor_3.txt")},
                       CheckOptions{});
  const auto f = of_kind(rep, FindingKind::kOutOfFamily);
  REQUIRE(f.size() == 3);
  for (std::size_t c = 0; c < 3; ++c) {
    CHECK_THAT(f[c].file, Catch::EndsWith("razor_2.txt"));
    CHECK(f[c].severity == Severity::kError);
    CHECK(f[c].first_line == 1);
    CHECK(f[c].last_line == 300);
    CHECK_THAT(f[c].message, Catch::Contains("magnetometer"));
  }
  CHECK(f[0].channel == "gyro_x");
  CHECK(f[2].channel == "gyro_z");
  CHECK(rep.files[0].errors == 0);
  CHECK(rep.files[2].errors == 0);
  CHECK(rep.files[1].channels[1].out_of_family);
}

TEST_CASE("check: one magnetometer column among gyro columns of a single file is out of family",
          "[recorded][check][family]") {
  std::string text = "t,gx,gy,gz,mx\n";
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int k = 0; k < 200; ++k)
    text += fmt::format("{:.2f},{:.4f},{:.4f},{:.4f},{:.0f}\n", 0.01 * k, 0.5 + 0.07 * n(rng),
                        -0.3 + 0.07 * n(rng), 1.0 + 0.07 * n(rng), 300.0 + 2.0 * n(rng));
  ImportOptions io;
  io.time_column = 0;
  const CheckReport rep = check_recordings({text_file(text, "one.csv", io)}, CheckOptions{});
  const auto f = of_kind(rep, FindingKind::kOutOfFamily);
  REQUIRE(f.size() == 1);
  CHECK(f[0].channel == "mx");
  CHECK(f[0].first_line == 2);
  CHECK(f[0].last_line == 201);
}

TEST_CASE("check: policy drop removes the offending samples and channels and says so",
          "[recorded][check][policy]") {
  auto s = clean_samples(100, 2);
  s[39].gx = 2100.0;
  s[40].gx = 2200.0;
  s[69].gz = -2500.0;
  CheckOptions o;
  o.full_scale_dps = 2000.0;
  o.policy = Policy::kDrop;
  const CheckReport rep = check_recordings({razor(s, "fs.txt")}, o);
  CHECK(rep.open_errors() == 0);
  CHECK(rep.count(Severity::kError) == 2);  // still reported
  for (const Finding& f : of_kind(rep, FindingKind::kBeyondFullScale)) CHECK(f.action == "samples dropped");
  REQUIRE(rep.recordings.size() == 1);
  const Recording& r = rep.recordings[0];
  CHECK(r.size() == 97);
  CHECK(std::find(r.line.begin(), r.line.end(), 40) == r.line.end());
  CHECK(std::find(r.line.begin(), r.line.end(), 70) == r.line.end());
  CHECK(rep.files[0].samples_dropped == 3);
  REQUIRE(!rep.actions.empty());
  CHECK_THAT(rep.actions[0], Catch::Contains("dropped 3 of 100 samples"));
}

TEST_CASE("check: policy interpolate fills short gaps and dropped samples, leaves long gaps",
          "[recorded][check][policy]") {
  auto s = clean_samples(200, 8);
  s[120].gy = 5000.0;                        // line 121: dropped, then re-filled
  s.erase(s.begin() + 150, s.begin() + 165); // 15 missing: too long for max_gap_samples 5
  s.erase(s.begin() + 50, s.begin() + 53);   // 3 missing between lines 50 and 51
  CheckOptions o;
  o.full_scale_dps = 2000.0;
  o.gap_factor = 3.0;
  o.max_gap_samples = 5;
  o.policy = Policy::kInterpolate;
  const CheckReport rep = check_recordings({razor(s, "interp.txt")}, o);
  const Recording& r = rep.recordings[0];
  CHECK(rep.files[0].samples_inserted == 4);
  CHECK(r.size() == s.size() - 1 + 4);
  // The three samples after line 50 are interpolated (line 0), evenly in time.
  const auto it = std::find(r.line.begin(), r.line.end(), 50);
  REQUIRE(it != r.line.end());
  const auto k = static_cast<std::size_t>(it - r.line.begin());
  CHECK(r.line[k + 1] == 0);
  CHECK(r.line[k + 3] == 0);
  CHECK(r.line[k + 4] == 51);
  CHECK((*r.time_s)[k + 1] - (*r.time_s)[k] == Approx(0.020));
  const double a = r.channels[0].rate_dps[k], b = r.channels[0].rate_dps[k + 4];
  CHECK(r.channels[0].rate_dps[k + 2] == Approx(0.5 * (a + b)));
  const auto g = of_kind(rep, FindingKind::kGap);
  REQUIRE(g.size() == 2);
  CHECK(g[0].first_line == 50);
  CHECK(g[0].action == "filled by interpolation");
  CHECK(g[1].action.empty());
  CHECK(rep.open_errors() == 0);
}

TEST_CASE("check: the default policy rejects: malformed lines stay open errors",
          "[recorded][check][policy]") {
  std::string text = razor_text(clean_samples(20, 9));
  text.insert(text.find('\n') + 1, "this is not data\n");  // line 2
  ImportOptions io;
  io.format = FileFormat::kRazor;
  const CheckReport rep = check_recordings({text_file(text, "m.txt", io)}, CheckOptions{});
  CHECK(rep.policy == Policy::kReject);
  CHECK(rep.open_errors() == 1);
  const auto f = of_kind(rep, FindingKind::kFieldCount);
  REQUIRE(f.size() == 1);
  CHECK(f[0].first_line == 2);
  CHECK_THAT(rep.actions[0], Catch::Contains("unchanged"));
}

TEST_CASE("check: beyond max_listed ranges the rest is one summary finding with its line span",
          "[recorded][check][findings]") {
  auto s = clean_samples(200, 14);
  for (std::size_t k = 10; k < 70; k += 2) s[k].gx = 0.05;  // lines 11, 13, ..., 69: 30 ranges
  CheckOptions o;
  o.quant_step_dps = kCheckQ;
  o.max_listed = 10;
  const CheckReport rep = check_recordings({razor(s, "many.txt")}, o);
  const auto f = of_kind(rep, FindingKind::kNotQuantized);
  REQUIRE(f.size() == 11);
  CHECK(f[0].first_line == 11);
  CHECK(f[9].first_line == 29);
  CHECK(f[10].first_line == 31);
  CHECK(f[10].last_line == 69);
  CHECK(f[10].count == 20);
  CHECK_THAT(f[10].message, Catch::Contains("30 in total"));
}

TEST_CASE("check: policy drop removes an out-of-family channel and keeps the others",
          "[recorded][check][policy][family]") {
  std::string text = "t,gx,gy,gz,mx\n";
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int k = 0; k < 200; ++k)
    text += fmt::format("{:.2f},{:.4f},{:.4f},{:.4f},{:.0f}\n", 0.01 * k, 0.5 + 0.07 * n(rng),
                        -0.3 + 0.07 * n(rng), 1.0 + 0.07 * n(rng), 300.0 + 2.0 * n(rng));
  ImportOptions io;
  io.time_column = 0;
  CheckOptions o;
  o.policy = Policy::kDrop;
  const CheckReport rep = check_recordings({text_file(text, "one.csv", io)}, o);
  REQUIRE(rep.recordings[0].channels.size() == 3);
  CHECK(rep.recordings[0].channel_index("mx") == -1);
  CHECK(rep.recordings[0].size() == 200);
  CHECK(rep.files[0].channels_dropped == std::vector<std::string>{"mx"});
  CHECK(rep.open_errors() == 0);
  CHECK_THAT(rep.actions[0], Catch::Contains("channel(s) mx"));
}

TEST_CASE("check: a maneuver axis with a large spread but an in-family level is only a warning",
          "[recorded][check][family]") {
  auto s1 = clean_samples(500, 21);
  auto s2 = clean_samples(500, 22);
  for (std::size_t k = 0; k < s1.size(); ++k) {  // 30 deg sine at 0.5 Hz about z
    const double w = 30.0 * 2.0 * 3.14159265358979 * 0.5 * std::cos(3.14159265358979 * 0.02 * static_cast<double>(k));
    s1[k].gz += w;
    s2[k].gz += w;
  }
  const CheckReport rep =
      check_recordings({razor(s1, "m1.txt"), razor(s2, "m2.txt")}, CheckOptions{});
  const auto f = of_kind(rep, FindingKind::kOutOfFamily);
  REQUIRE(f.size() == 2);
  for (const Finding& x : f) {
    CHECK(x.severity == Severity::kWarning);
    CHECK(x.channel == "gyro_z");
    CHECK_THAT(x.message, Catch::Contains("maneuver"));
  }
  CHECK(rep.open_errors() == 0);
}

TEST_CASE("check: policy interpolate fills the hole a malformed line leaves on a regular clock",
          "[recorded][check][policy]") {
  std::string text = razor_text(clean_samples(50, 23));
  std::size_t pos = 0;
  for (int l = 0; l < 19; ++l) pos = text.find('\n', pos) + 1;  // start of line 20
  text.replace(pos, text.find('\n', pos) - pos, "60x,garbage");
  ImportOptions io;
  io.format = FileFormat::kRazor;
  CheckOptions o;
  o.policy = Policy::kInterpolate;
  const CheckReport rep = check_recordings({text_file(text, "hole.txt", io)}, o);
  const Recording& r = rep.recordings[0];
  REQUIRE(r.size() == 50);
  CHECK(r.line[18] == 19);
  CHECK(r.line[19] == 0);  // interpolated in place of line 20
  CHECK(r.line[20] == 21);
  CHECK((*r.time_s)[19] == Approx(0.38));
  CHECK(rep.open_errors() == 0);
}

// ---- hostile clocks (issue 16) -----------------------------------------------------

TEST_CASE("check: one bad final timestamp (1e6 s in a 50 Hz file) is an outlier error, not a "
          "gap; drop removes that sample only",
          "[recorded][check][hostile]") {
  std::vector<Sample> s = clean_samples(3000, 41);
  s.back().t_ms = 1e9;  // 1e6 s
  const Imported im = razor(s, "final.txt");
  CheckOptions o;
  const CheckReport rep = check_recordings({im}, o);
  const auto out = of_kind(rep, FindingKind::kTimeOutlier);
  REQUIRE(out.size() == 1);
  CHECK(out[0].first_line == 3000);
  CHECK(out[0].severity == Severity::kError);
  CHECK_THAT(out[0].message, Catch::Contains("t = 1000000 s"));
  CHECK(of_kind(rep, FindingKind::kGap).empty());
  CHECK(rep.open_errors() == 1);
  o.policy = Policy::kDrop;
  const CheckReport dropped = check_recordings({im}, o);
  CHECK(dropped.open_errors() == 0);
  CHECK(dropped.recordings[0].size() == 2999);
}

TEST_CASE("check: an outlier timestamp inside the file is dropped alone, not everything after it",
          "[recorded][check][hostile]") {
  std::vector<Sample> s = clean_samples(3000, 42);
  s[1500].t_ms = 1e9;
  const Imported im = razor(s, "inner.txt");
  CheckOptions o;
  o.policy = Policy::kInterpolate;
  const CheckReport rep = check_recordings({im}, o);
  REQUIRE(of_kind(rep, FindingKind::kTimeOutlier).size() == 1);
  CHECK(of_kind(rep, FindingKind::kTimeOutlier)[0].first_line == 1501);
  CHECK(of_kind(rep, FindingKind::kNonMonotonicTime).empty());
  CHECK(rep.open_errors() == 0);
  // Dropped, then the hole of one sample filled: 3000 samples again.
  CHECK(rep.recordings[0].size() == 3000);
  CHECK(rep.recordings[0].line[1500] == 0);
}

TEST_CASE("check: a timestamp of 1e308 under policy interpolate is handled without overflow",
          "[recorded][check][hostile]") {
  std::vector<Sample> s = clean_samples(200, 43);
  s[199].t_ms = 1e308;
  s[100].t_ms = -1e308;
  ImportOptions io;
  io.format = FileFormat::kRazor;
  const Imported im = text_file(razor_text(s), "huge.txt", io);
  CheckOptions o;
  o.policy = Policy::kInterpolate;
  const CheckReport rep = check_recordings({im}, o);
  CHECK(of_kind(rep, FindingKind::kTimeOutlier).size() == 2);
  CHECK(rep.recordings[0].size() == 199);  // the final one dropped, the inner hole filled
}

TEST_CASE("check: two files with one sensor label are an error no policy resolves",
          "[recorded][check][hostile]") {
  ImportOptions o;
  o.format = FileFormat::kRazor;
  const std::string text = razor_text(clean_samples(100, 44));
  const Imported a = import_text(text, "run1/gyro.txt", o);
  const Imported b = import_text(text, "run2/gyro.txt", o);
  CheckOptions co;
  co.policy = Policy::kDrop;
  const CheckReport rep = check_recordings({a, b}, co);
  const auto dup = of_kind(rep, FindingKind::kDuplicateName);
  REQUIRE(dup.size() == 1);
  CHECK(dup[0].file == "run2/gyro.txt");
  CHECK_THAT(dup[0].message, Catch::Contains("sensor label 'gyro' is also that of run1/gyro.txt"));
  CHECK(rep.open_errors() == 1);
}
