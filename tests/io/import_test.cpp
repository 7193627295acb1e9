#include <H5Cpp.h>
#include <fmt/format.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gyroarray/core/errors.hpp>
#include <gyroarray/core/units.hpp>
#include <gyroarray/io/import.hpp>
#include <gyroarray/io/text_columns.hpp>
#include <gyroarray/recorded/check.hpp>

#include "support/test_files.hpp"

using namespace gyroarray;
using namespace gyroarray::recorded;
using namespace gyroarray::io;
using gyroarray::recorded::testing::TempDir;

namespace {

/// Writes `rows` x `cols` matrix m (row-major here) as MATLAB v7.3 does: HDF5 sees the
/// dataset with the dimensions reversed, (cols, rows), data column-major.
void write_matlab_matrix(const std::string& path, const std::string& name,
                         const std::vector<std::vector<double>>& m, const std::string& cls) {
  const hsize_t rows = m.size(), cols = m[0].size();
  std::vector<double> buf(static_cast<std::size_t>(rows * cols));
  for (hsize_t c = 0; c < cols; ++c)
    for (hsize_t r = 0; r < rows; ++r) buf[c * rows + r] = m[r][c];
  H5::H5File file(path, H5F_ACC_TRUNC);
  const hsize_t dims[2] = {cols, rows};
  H5::DataSet ds = file.createDataSet(name, H5::PredType::IEEE_F64LE, H5::DataSpace(2, dims));
  ds.write(buf.data(), H5::PredType::NATIVE_DOUBLE);
  H5::StrType st(H5::PredType::C_S1, cls.size());
  H5::Attribute a = ds.createAttribute("MATLAB_class", st, H5::DataSpace(H5S_SCALAR));
  a.write(st, cls);
}

}  // namespace

namespace {
/// The findings of two imports of the same lines: the same ranges, counts and kinds (and
/// messages, when both name the same file).
void check_same_findings(const Imported& a, const Imported& b, bool same_messages) {
  REQUIRE(a.findings.size() == b.findings.size());
  for (std::size_t i = 0; i < a.findings.size(); ++i) {
    if (same_messages) CHECK(a.findings[i].message == b.findings[i].message);
    CHECK(a.findings[i].first_line == b.findings[i].first_line);
    CHECK(a.findings[i].last_line == b.findings[i].last_line);
    CHECK(a.findings[i].count == b.findings[i].count);
    CHECK(a.findings[i].kind == b.findings[i].kind);
  }
}
}  // namespace

TEST_CASE("import: CSV with a header maps columns by name, converts ms and rad/s, keeps lines",
          "[recorded][import]") {
  TempDir dir("csv");
  const std::string path = dir.write("a.csv",
                                     "# a comment line\n"
                                     "t_ms,wx,wy,temp\n"
                                     "0,0.01,-0.02,25\n"
                                     "\n"
                                     "10,0.02,0.00,25\n"
                                     "20,0.03,0.01,25\n");
  ImportOptions o;
  o.time_column_name = "t_ms";
  o.time_unit = TimeUnit::kMilliseconds;
  o.rate_column_names = {"wx", "wy"};
  o.rate_unit = RateUnit::kRadPerS;
  const Imported im = import_file(path, o);
  const Recording& r = im.recording;
  REQUIRE(im.findings.empty());
  REQUIRE(r.size() == 3);
  REQUIRE(r.channels.size() == 2);
  CHECK(r.channels[0].name == "wx");
  CHECK(r.line == std::vector<std::int64_t>{3, 5, 6});
  REQUIRE(r.time_s);
  CHECK((*r.time_s)[2] == Approx(0.020));
  CHECK(r.channels[0].rate_dps[1] == Approx(0.02 * 180.0 / kPi));
  CHECK(r.channels[1].rate_dps[0] == Approx(-0.02 * 180.0 / kPi));
  CHECK(r.sensor == "a");
}

TEST_CASE("import: whitespace text in memory without a header, raw counts become deg/s with step "
          "1/sensitivity",
          "[recorded][import]") {
  const std::string text = "0.00  131  -262   0\n0.01  0   1  -1\n";
  ImportOptions o;
  o.time_column = 0;
  o.rate_unit = RateUnit::kCounts;
  o.sensitivity_lsb_per_dps = 131.0;
  const Imported im = import_text(text, "mem", o);
  REQUIRE(im.recording.size() == 2);
  REQUIRE(im.recording.channels.size() == 3);
  CHECK(im.recording.channels[0].name == "col 2");
  CHECK(im.recording.channels[0].rate_dps[0] == Approx(1.0));
  CHECK(im.recording.channels[1].rate_dps[0] == Approx(-2.0));
  CHECK(im.recording.quant_step_dps == Approx(1.0 / 131.0));
}

TEST_CASE("import: counts without a sensitivity are refused naming the field", "[recorded][import]") {
  ImportOptions o;
  o.rate_unit = RateUnit::kCounts;
  CHECK_THROWS_WITH(o.validate(), Catch::Contains("sensitivity_lsb_per_dps"));
}

TEST_CASE("import: Razor round trip returns the written gyro values, times and lines",
          "[recorded][import][razor]") {
  TempDir dir("razor");
  // Known gyro values, multiples of the ITG-3200 LSB 1/14.375 deg/s printed with 6 decimals.
  const double q = 1.0 / 14.375;
  std::string text;
  std::vector<std::vector<double>> gyro;
  for (int k = 0; k < 50; ++k) {
    const std::vector<double> g = {q * (k % 5 - 2), q * ((3 * k) % 7 - 3), q * (k % 3)};
    gyro.push_back(g);
    text += fmt::format("{},{},{},{},{},{},{},{:.6f},{:.6f},{:.6f}\n", 20 * k, 1 + k % 2, -3, 250,
                        -120, 33, 410, g[0], g[1], g[2]);
  }
  const std::string path = dir.write("razor_1.txt", text);
  ImportOptions o;
  o.format = FileFormat::kRazor;
  const Imported im = import_file(path, o);
  const Recording& r = im.recording;
  REQUIRE(im.findings.empty());
  CHECK(im.format == "razor");
  REQUIRE(r.size() == 50);
  REQUIRE(r.channels.size() == 3);
  CHECK(r.channels[2].name == "gyro_z");
  for (std::size_t k = 0; k < 50; ++k) {
    CHECK((*r.time_s)[k] == Approx(0.020 * static_cast<double>(k)).margin(1e-12));
    CHECK(r.line[k] == static_cast<std::int64_t>(k + 1));
    for (std::size_t c = 0; c < 3; ++c) CHECK(r.channels[c].rate_dps[k] == Approx(gyro[k][c]).margin(5e-7));
  }
  // Many files at once.
  const std::string path2 = dir.write("razor_2.txt", text);
  const auto all = import_files({path, path2}, o);
  REQUIRE(all.size() == 2);
  CHECK(all[1].recording.sensor == "razor_2");
}

TEST_CASE("import: non-numeric fields and wrong field counts become findings with their lines",
          "[recorded][import][findings]") {
  const std::string text =
      "0,1,2,3,4,5,6,0.1,0.2,0.3\n"      // 1
      "20,1,2,3,4,5,6,0.1,abc,0.3\n"     // 2 malformed
      "40,1,2,3,4,5,6,0.1,,0.3\n"        // 3 malformed (empty)
      "60,1,2,3,4,5,6,0.1,0.2,0.3\n"     // 4
      "80,1,2,3,4,5,6,0.1,0.2\n"         // 5 nine fields
      "100,1,2,3,4,5,6,0.1,0.2,0.3,7\n"  // 6 eleven fields
      "120,1,2,3,4,5,6,0.1,0.2,0.3\n";   // 7
  TempDir dir("bad");
  const std::string path = dir.write("bad.txt", text);
  ImportOptions o;
  o.format = FileFormat::kRazor;
  const Imported im = import_file(path, o);
  CHECK(im.recording.size() == 3);
  CHECK(im.recording.line == std::vector<std::int64_t>{1, 4, 7});
  REQUIRE(im.findings.size() == 2);
  const Finding& m = im.findings[0];
  CHECK(m.kind == FindingKind::kMalformedLine);
  CHECK(m.severity == Severity::kError);
  CHECK(m.file == path);
  CHECK(m.first_line == 2);
  CHECK(m.last_line == 3);
  CHECK(m.count == 2);
  CHECK_THAT(m.message, Catch::Contains("abc"));
  const Finding& w = im.findings[1];
  CHECK(w.kind == FindingKind::kFieldCount);
  CHECK(w.first_line == 5);
  CHECK(w.last_line == 6);
  CHECK_THAT(w.message, Catch::Contains("expected 10"));
}

TEST_CASE("import: a MATLAB v7.3 matrix is read with its dimensions reversed",
          "[recorded][import][mat]") {
  TempDir dir("mat");
  const std::string path = dir.file("small.mat");
  std::vector<std::vector<double>> m;
  for (int r = 0; r < 7; ++r) m.push_back({0.01 * r, 1.0 + r, -2.0 * r, 100.0 + r});
  write_matlab_matrix(path, "gyroBuffer", m, "double");
  ImportOptions o;
  o.time_column = 0;
  o.channel_names = {"x", "y", "z"};
  const Imported im = import_file(path, o);
  CHECK(im.format == "mat");
  const Recording& r = im.recording;
  REQUIRE(r.size() == 7);
  REQUIRE(r.channels.size() == 3);
  for (std::size_t k = 0; k < 7; ++k) {
    CHECK((*r.time_s)[k] == Approx(m[k][0]));
    CHECK(r.channels[0].rate_dps[k] == m[k][1]);
    CHECK(r.channels[1].rate_dps[k] == m[k][2]);
    CHECK(r.channels[2].rate_dps[k] == m[k][3]);
    CHECK(r.line[k] == static_cast<std::int64_t>(k + 1));
  }
}

TEST_CASE("import: a .mat variable that is missing or not numeric is refused with its name",
          "[recorded][import][mat]") {
  TempDir dir("matbad");
  const std::string path = dir.file("cell.mat");
  write_matlab_matrix(path, "notes", {{1.0, 2.0}}, "cell");
  ImportOptions o;
  CHECK_THROWS_WITH(import_file(path, o), Catch::Contains("not found") && Catch::Contains("notes"));
  o.dataset = "notes";
  CHECK_THROWS_WITH(import_file(path, o), Catch::Contains("MATLAB_class 'cell'"));
  const std::string text_mat = dir.write("v5.mat", "MATLAB 5.0 MAT-file, not HDF5");
  CHECK_THROWS_WITH(import_file(text_mat, o), Catch::Contains("-v7.3"));
}

TEST_CASE("import: a plain HDF5 dataset at a path is read as rows = samples, or transposed",
          "[recorded][import][hdf5]") {
  TempDir dir("h5");
  const std::string path = dir.file("plain.h5");
  {
    H5::H5File file(path, H5F_ACC_TRUNC);
    H5::Group g = file.createGroup("/imu");
    const hsize_t dims[2] = {5, 3};  // 5 samples x 3 channels
    const double data[15] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};
    H5::DataSet ds = file.createDataSet("/imu/gyro", H5::PredType::IEEE_F64LE, H5::DataSpace(2, dims));
    ds.write(data, H5::PredType::NATIVE_DOUBLE);
    const hsize_t tdims[2] = {3, 5};  // the same, stored (channels, samples)
    const double tdata[15] = {1, 4, 7, 10, 13, 2, 5, 8, 11, 14, 3, 6, 9, 12, 15};
    H5::DataSet ts = file.createDataSet("/imu/gyro_t", H5::PredType::IEEE_F64LE, H5::DataSpace(2, tdims));
    ts.write(tdata, H5::PredType::NATIVE_DOUBLE);
  }
  ImportOptions o;
  o.dataset = "/imu/gyro";
  const Imported im = import_file(path, o);
  REQUIRE(im.recording.size() == 5);
  REQUIRE(im.recording.channels.size() == 3);
  CHECK(im.recording.channels[1].rate_dps == std::vector<double>{2, 5, 8, 11, 14});
  CHECK_FALSE(im.recording.time_s);
  o.dataset = "/imu/gyro_t";
  o.transpose = true;
  const Imported tr = import_file(path, o);
  REQUIRE(tr.recording.size() == 5);
  REQUIRE(tr.recording.channels.size() == 3);
  CHECK(tr.recording.channels[1].rate_dps == std::vector<double>{2, 5, 8, 11, 14});
}

TEST_CASE("import: a contiguous float64 dataset (copied from the mapped file) reads as the chunked, "
          "compressed and float32 ones libhdf5 reads",
          "[recorded][import][hdf5]") {
  TempDir dir("h5copy");
  const std::string path = dir.file("layouts.h5");
  const hsize_t n = 5003;
  std::mt19937_64 rng(11);
  std::normal_distribution<double> noise(0.0, 0.5);
  std::vector<double> v(2 * n);
  for (double& x : v) x = noise(rng);
  v[2 * 4200 + 1] = std::nan("");  // row 4201 of the 2-column sets: a finding
  std::vector<float> f(n);
  for (hsize_t k = 0; k < n; ++k) f[k] = static_cast<float>(v[2 * k]);
  {
    H5::H5File file(path, H5F_ACC_TRUNC);
    const hsize_t d1[1] = {n}, d2[2] = {n, 2}, chunk2[2] = {1000, 2};
    file.createDataSet("/contiguous", H5::PredType::IEEE_F64LE, H5::DataSpace(2, d2)).write(v.data(), H5::PredType::NATIVE_DOUBLE);
    H5::DSetCreatPropList chunked;
    chunked.setChunk(2, chunk2);
    file.createDataSet("/chunked", H5::PredType::IEEE_F64LE, H5::DataSpace(2, d2), chunked).write(v.data(), H5::PredType::NATIVE_DOUBLE);
    H5::DSetCreatPropList deflated;
    deflated.setChunk(2, chunk2);
    deflated.setDeflate(6);
    file.createDataSet("/deflated", H5::PredType::IEEE_F64LE, H5::DataSpace(2, d2), deflated).write(v.data(), H5::PredType::NATIVE_DOUBLE);
    file.createDataSet("/big_endian", H5::PredType::IEEE_F64BE, H5::DataSpace(2, d2)).write(v.data(), H5::PredType::NATIVE_DOUBLE);
    file.createDataSet("/f32", H5::PredType::IEEE_F32LE, H5::DataSpace(1, d1)).write(f.data(), H5::PredType::NATIVE_FLOAT);
    std::vector<double> widened(f.begin(), f.end());
    file.createDataSet("/f32_as_f64", H5::PredType::IEEE_F64LE, H5::DataSpace(1, d1)).write(widened.data(), H5::PredType::NATIVE_DOUBLE);
    file.createDataSet("/unwritten", H5::PredType::IEEE_F64LE, H5::DataSpace(1, d1));
  }
  ImportOptions o;
  o.rate_unit = RateUnit::kRadPerS;
  auto read = [&](const std::string& name) {
    o.dataset = name;
    return import_file(path, o);
  };
  const Imported c = read("/contiguous");
  REQUIRE(c.recording.channels.size() == 2);
  CHECK(c.recording.size() == n - 1);
  REQUIRE(c.findings.size() == 1);
  CHECK(c.findings[0].first_line == 4201);
  for (const std::string name : {"/chunked", "/deflated", "/big_endian"}) {
    INFO(name);
    const Imported other = read(name);
    for (std::size_t ch = 0; ch < 2; ++ch) CHECK(other.recording.channels.at(ch).rate_dps == c.recording.channels[ch].rate_dps);
    REQUIRE(other.findings.size() == 1);
    CHECK(other.findings[0].first_line == 4201);
  }
  CHECK(read("/f32").recording.channels.at(0).rate_dps == read("/f32_as_f64").recording.channels.at(0).rate_dps);
  const Imported unwritten = read("/unwritten");  // no storage yet: libhdf5's fill values (0)
  CHECK(unwritten.recording.channels.at(0).rate_dps == std::vector<double>(n, 0.0));
}

TEST_CASE("import: in a file of more than 8 MB (its room prepared while the metadata are probed) every "
          "layout reads the values written",
          "[recorded][import][hdf5]") {
  // The parent faults in room for file size / 8 samples while the probe runs: used for a
  // contiguous float64 set that fits it, left for a float32 set with more samples than
  // that, and for a chunked one.
  TempDir dir("h5big");
  const std::string path = dir.file("big.h5");
  const hsize_t n = 1200000, n32 = 2600000;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 0.5);
  std::vector<double> v(n);
  for (double& x : v) x = noise(rng);
  std::vector<float> f(n32);
  for (float& x : f) x = static_cast<float>(noise(rng));
  {
    H5::H5File file(path, H5F_ACC_TRUNC);
    const hsize_t d[1] = {n}, d32[1] = {n32}, chunk[1] = {65536};
    file.createDataSet("/contiguous", H5::PredType::IEEE_F64LE, H5::DataSpace(1, d)).write(v.data(), H5::PredType::NATIVE_DOUBLE);
    H5::DSetCreatPropList chunked;
    chunked.setChunk(1, chunk);
    file.createDataSet("/chunked", H5::PredType::IEEE_F64LE, H5::DataSpace(1, d), chunked).write(v.data(), H5::PredType::NATIVE_DOUBLE);
    file.createDataSet("/f32", H5::PredType::IEEE_F32LE, H5::DataSpace(1, d32)).write(f.data(), H5::PredType::NATIVE_FLOAT);
  }
  REQUIRE(std::filesystem::file_size(path) > (std::uintmax_t{8} << 20));
  // A vector compared whole would be printed whole on a failure: the first difference.
  auto same = [](const std::vector<double>& got, const std::vector<double>& want) {
    if (got.size() != want.size()) {
      UNSCOPED_INFO("size " << got.size() << " against " << want.size());
      return false;
    }
    const auto d = std::mismatch(got.begin(), got.end(), want.begin());
    if (d.first == got.end()) return true;
    UNSCOPED_INFO("sample " << (d.first - got.begin()) << ": " << *d.first << " against " << *d.second);
    return false;
  };
  ImportOptions o;
  o.rate_unit = RateUnit::kDegPerS;  // the values as written
  o.dataset = "/contiguous";
  CHECK(same(import_file(path, o).recording.channels.at(0).rate_dps, v));
  o.dataset = "/chunked";
  CHECK(same(import_file(path, o).recording.channels.at(0).rate_dps, v));
  o.dataset = "/f32";
  const std::vector<double> widened(f.begin(), f.end());
  CHECK(same(import_file(path, o).recording.channels.at(0).rate_dps, widened));
}

TEST_CASE("import: a dataset that reads as more channels than samples is refused with the fix",
          "[io][import][hdf5][hostile]") {
  TempDir dir("h5wide");
  const std::string plain = dir.file("wide.h5");
  {
    H5::H5File file(plain, H5F_ACC_TRUNC);
    const hsize_t dims[2] = {4, 50};
    std::vector<double> data(200, 1.0);
    file.createDataSet("/d", H5::PredType::IEEE_F64LE, H5::DataSpace(2, dims))
        .write(data.data(), H5::PredType::NATIVE_DOUBLE);
  }
  ImportOptions o;
  o.dataset = "/d";
  CHECK_THROWS_WITH(import_file(plain, o),
                    Catch::Contains("reads as 50 channels of 4 samples") && Catch::Contains("give --transpose"));
  o.transpose = true;
  CHECK(import_file(plain, o).recording.size() == 50);
  // A MATLAB variable read as plain HDF5 (HDF5 sees it transposed): advice names --format mat.
  const std::string mat = dir.file("m.mat");
  std::vector<std::vector<double>> m(50, std::vector<double>(4, 0.5));
  write_matlab_matrix(mat, "gyroBuffer", m, "double");
  ImportOptions h;
  h.format = FileFormat::kHdf5;
  CHECK_THROWS_WITH(import_file(mat, h), Catch::Contains("--format mat"));
}

TEST_CASE("read_csv_columns: motion files go through the one text reader (header, comments, "
          "chosen columns)",
          "[io][text_columns]") {
  TempDir dir("csvcols");
  const std::string path =
      dir.write("m.csv", "# motion table\ntime_s,wx,wy,wz\n0.0,1.5,2.5,-3\n\n0.01,1.25,0.1,4e-1\n");
  const CsvColumns c = read_csv_columns(path, {2, 4});
  CHECK(c.header == std::vector<std::string>{"time_s", "wx", "wy", "wz"});
  REQUIRE(c.columns.size() == 2);
  CHECK(c.columns[0] == std::vector<double>{1.5, 1.25});
  CHECK(c.columns[1] == std::vector<double>{-3.0, 0.4});
  CHECK(read_csv_column(dir.write("w.txt", "1 2\n3 4\n"), 2) == std::vector<double>{2.0, 4.0});
}

TEST_CASE("read_csv_columns: a bad field or a missing column names file:line", "[io][text_columns]") {
  TempDir dir("csvbad");
  const std::string bad = dir.write("b.csv", "1,2,3\n4,x,6\n");
  CHECK_THROWS_WITH(read_csv_columns(bad, {1, 2, 3}), Catch::Contains(bad + ":2:"));
  const std::string short_line = dir.write("s.csv", "1,2,3\n4,5\n");
  CHECK_THROWS_WITH(read_csv_columns(short_line, {1, 2, 3}), Catch::Contains(short_line + ":2:"));
  CHECK_THROWS_WITH(read_csv_columns(bad, {4}), Catch::Contains("column 4 does not exist"));
  CHECK_THROWS_WITH(read_csv_columns(bad, {0}), Catch::Contains("column numbers start at 1"));
}

// ---- hostile and unusual text (issue 16) -------------------------------------------

TEST_CASE("import: a UTF-8 byte-order mark does not hide the first header name",
          "[io][import][hostile]") {
  ImportOptions o;
  o.time_column_name = "t";
  const Imported im = import_text("\xEF\xBB\xBFt,gx\n0,1\n0.01,2\n", "bom.csv", o);
  REQUIRE(im.recording.time_s);
  CHECK(*im.recording.time_s == std::vector<double>{0.0, 0.01});
  CHECK(im.header == std::vector<std::string>{"t", "gx"});
}

TEST_CASE("import: fully quoted CSV fields are read, quotes and delimiters inside them too",
          "[io][import][hostile]") {
  ImportOptions o;
  o.time_column_name = "t";
  const Imported im = import_text(
      "\"t\",\"gx, deg/s\",\"gy \"\"raw\"\"\"\n\"0.00\",\"1.5\",\"2.5\"\n\"0.01\", \"1.6\" ,\"2.4\"\n",
      "q.csv", o);
  CHECK(im.findings.empty());
  CHECK(im.header == std::vector<std::string>{"t", "gx, deg/s", "gy \"raw\""});
  REQUIRE(im.recording.channels.size() == 2);
  CHECK(im.recording.channels[0].name == "gx, deg/s");
  CHECK(im.recording.channels[0].rate_dps == std::vector<double>{1.5, 1.6});
  CHECK(im.recording.channels[1].rate_dps == std::vector<double>{2.5, 2.4});
}

TEST_CASE("import: decimal commas are refused with advice, whatever separates the fields",
          "[io][import][hostile]") {
  const ImportOptions o;
  CHECK_THROWS_WITH(import_text("t;x\n0,00;1,5\n0,01;1,6\n", "dc.csv", o),
                    Catch::Contains("dc.csv:2: '0,00' looks like a number with a decimal comma") &&
                        Catch::Contains("'.' as the decimal separator"));
  CHECK_THROWS_WITH(import_text("0,5\t1,25\n", "tab.txt", o), Catch::Contains("tab.txt:1: '0,5'"));
  CHECK_THROWS_WITH(import_text("0,123 0,456\n0,124 0,457\n", "ws.txt", o),
                    Catch::Contains("ws.txt:1:") && Catch::Contains("decimal comma"));
}

TEST_CASE("import: one delimiter per file; tabs and blanks mixed are blank separated",
          "[io][import][hostile]") {
  const ImportOptions o;
  const Imported im = import_text("  0.00\t10   -3\n  0.01\t12   -4\n", "mixed.txt", o);
  REQUIRE(im.recording.channels.size() == 3);
  CHECK(im.recording.channels[1].rate_dps == std::vector<double>{10.0, 12.0});
  // A semicolon file whose header has a comma is split on ';' only.
  const Imported semi = import_text("t;gx, deg/s\n0;1.5\n", "semi.csv", o);
  CHECK(semi.header == std::vector<std::string>{"t", "gx, deg/s"});
}

TEST_CASE("import: devices, directories, endless lines, NUL bytes and too many fields are "
          "refused at once",
          "[io][import][hostile]") {
  const ImportOptions o;
  CHECK_THROWS_WITH(import_file("/dev/zero", o), Catch::Contains("/dev/zero: not a regular file"));
  TempDir dir("hostile");
  CHECK_THROWS_WITH(import_file(dir.file(""), o), Catch::Contains("not a regular file"));
  CHECK_THROWS_WITH(read_csv_columns("/dev/zero", {1, 2, 3}), Catch::Contains("not a regular file"));
  const std::string longline = dir.write("long.txt", "1,2\n" + std::string(3u << 20, '7') + "\n");
  CHECK_THROWS_WITH(import_file(longline, o), Catch::Contains("long.txt:2: a line longer than"));
  const std::string nul = dir.write("nul.txt", std::string("1,2\n3,\0\0\n", 9));
  CHECK_THROWS_WITH(import_file(nul, o), Catch::Contains("nul.txt:2: the line holds NUL bytes"));
  std::string wide;
  for (int i = 0; i < kMaxFields + 5; ++i) wide += i ? ",1" : "1";
  CHECK_THROWS_WITH(import_text(wide + "\n", "wide.csv", o), Catch::Contains("wide.csv:1: more than 4096 fields"));
  ImportOptions f;
  f.field_count = 2147483647;
  CHECK_THROWS_WITH(import_text("1,2\n", "f.csv", f), Catch::Contains("field_count: expected 0..4096"));
}

TEST_CASE("import: numbers are the doubles strtod gives, to the last bit", "[io][import]") {
  std::mt19937_64 rng(20261215);
  std::uniform_real_distribution<double> mant(-1.0, 1.0);
  std::uniform_int_distribution<int> expo(-30, 30), digits(1, 17), form(0, 2);
  std::string text;
  std::vector<std::string> printed;
  for (int i = 0; i < 20000; ++i) {
    const double v = mant(rng) * std::pow(10.0, expo(rng));
    const int d = digits(rng);
    const int f = form(rng);
    std::string s = f == 0   ? fmt::format("{:.{}e}", v, d)
                    : f == 1 ? fmt::format("{:.{}f}", v, std::min(d, 12))
                             : fmt::format("{:.{}g}", v, d);
    if (i % 7 == 0 && s[0] != '-') s = "+" + s;
    printed.push_back(s);
    text += s + "\n";
  }
  ImportOptions o;
  o.header = HeaderMode::kAbsent;
  const Imported im = import_text(text, "numbers.txt", o);
  REQUIRE(im.findings.empty());
  const std::vector<double>& got = im.recording.channels.at(0).rate_dps;
  REQUIRE(got.size() == printed.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < got.size(); ++i) {
    const double want = std::strtod(printed[i].c_str(), nullptr);
    if (std::memcmp(&want, &got[i], sizeof want) != 0) ++differ;
  }
  CHECK(differ == 0);
}

namespace {

/// A chunked, deflated MATLAB v7.3-style variable of `samples` x 4 (HDF5 shape (4, samples),
/// chunks (4, chunk)), as the shared recording is stored.
void write_chunked_matlab(const std::string& path, hsize_t samples, hsize_t chunk) {
  H5::H5File file(path, H5F_ACC_TRUNC);
  const hsize_t dims[2] = {4, samples};
  const hsize_t cdims[2] = {4, chunk};
  H5::DSetCreatPropList plist;
  plist.setChunk(2, cdims);
  plist.setDeflate(6);
  std::vector<double> buf(4 * samples);
  for (hsize_t r = 0; r < samples; ++r) {
    buf[r] = 0.01 * static_cast<double>(r);
    for (hsize_t c = 1; c < 4; ++c) buf[c * samples + r] = std::sin(0.1 * static_cast<double>(r * c));
  }
  H5::DataSet ds = file.createDataSet("gyroBuffer", H5::PredType::IEEE_F64LE, H5::DataSpace(2, dims), plist);
  ds.write(buf.data(), H5::PredType::NATIVE_DOUBLE);
  H5::StrType st(H5::PredType::C_S1, 6);
  ds.createAttribute("MATLAB_class", st, H5::DataSpace(H5S_SCALAR)).write(st, std::string("double"));
}

/// Replaces every occurrence of `from` in the file's bytes by `to` (same length; the
/// dataspace holds the dims and the max dims).
void patch_bytes(const std::string& path, const std::string& from, const std::string& to) {
  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  REQUIRE(bytes.find(from) != std::string::npos);
  for (std::size_t at = bytes.find(from); at != std::string::npos; at = bytes.find(from, at + to.size()))
    bytes.replace(at, from.size(), to);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << bytes;
}

std::string le32(std::uint32_t v) {
  std::string s(4, '\0');
  for (int i = 0; i < 4; ++i) s[static_cast<std::size_t>(i)] = static_cast<char>((v >> (8 * i)) & 0xff);
  return s;
}
std::string le64(std::uint64_t v) {
  std::string s(8, '\0');
  for (int i = 0; i < 8; ++i) s[static_cast<std::size_t>(i)] = static_cast<char>((v >> (8 * i)) & 0xff);
  return s;
}

}  // namespace

TEST_CASE("import: a .mat whose chunk dimensions do not fit its dataset is refused before libhdf5 "
          "reads it",
          "[io][import][hdf5][hostile]") {
  TempDir dir("chunk");
  const std::string path = dir.file("c.mat");
  write_chunked_matlab(path, 6000, 500);
  ImportOptions o;
  o.time_column = 0;
  REQUIRE(import_file(path, o).recording.size() == 6000);
  // One flipped byte: chunk (4, 500) becomes (4, 16777716), as in issue 16 (SIGSEGV before).
  patch_bytes(path, le32(4) + le32(500) + le32(8), le32(4) + le32(500 + (1u << 24)) + le32(8));
  CHECK_THROWS_WITH(import_file(path, o),
                    Catch::Contains("chunk dimensions (4, 16777716) for a dataset of shape (4, 6000)"));
}

TEST_CASE("import: a .mat whose dataspace claims more data than the file holds is refused at once",
          "[io][import][hdf5][hostile]") {
  TempDir dir("space");
  ImportOptions o;
  o.time_column = 0;
  // (4, 1e8) in a small file: more than even deflate could have packed (62 s, 6.5 GB before).
  const std::string huge = dir.file("h.mat");
  write_chunked_matlab(huge, 6000, 500);
  patch_bytes(huge, le64(4) + le64(6000), le64(4) + le64(100000000));
  CHECK_THROWS_WITH(import_file(huge, o), Catch::Contains("claims shape (4, 100000000)"));
  // (4, 60000): plausible in size, but 108 of the 120 chunks are missing.
  const std::string missing = dir.file("m.mat");
  write_chunked_matlab(missing, 6000, 500);
  patch_bytes(missing, le64(4) + le64(6000), le64(4) + le64(60000));
  CHECK_THROWS_WITH(import_file(missing, o), Catch::Contains("needs 120 chunks of (4, 500) but the file holds 12"));
}

TEST_CASE("import: two channels with one name are refused naming the columns", "[io][import][hostile]") {
  ImportOptions o;
  o.time_column = 0;
  CHECK_THROWS_WITH(import_text("t,g,g\n0,1,2\n", "dup.csv", o),
                    Catch::Contains("dup.csv: columns 2 and 3 are both named 'g'") && Catch::Contains("--names"));
  o.channel_names = {"x", "x"};
  CHECK_THROWS_WITH(import_text("0,1,2\n", "dup2.csv", o), Catch::Contains("both named 'x'"));
  o.channel_names = {"x", "y"};
  CHECK(import_text("t,g,g\n0,1,2\n", "ok.csv", o).recording.channels[1].name == "y");
}

TEST_CASE("import: time stamps in ns and us (ROS exports) become seconds", "[io][import][time]") {
  ImportOptions o;
  o.time_column = 0;
  o.time_unit = TimeUnit::kNanoseconds;
  const Imported ns = import_text("1700000000000000000,1\n1700000000010000000,2\n1700000000020000000,3\n",
                                  "ros.csv", o);
  REQUIRE(ns.recording.time_s);
  CHECK((*ns.recording.time_s)[1] - (*ns.recording.time_s)[0] == Approx(0.01).epsilon(1e-4));
  o.time_unit = TimeUnit::kMicroseconds;
  const Imported us = import_text("0,1\n2500,2\n5000,3\n", "us.csv", o);
  CHECK(*us.recording.time_s == std::vector<double>{0.0, 2500 * 1e-6, 5000 * 1e-6});
  CHECK(parse_time_unit("ns") == TimeUnit::kNanoseconds);
  CHECK_THROWS_WITH(parse_time_unit("min"), Catch::Contains("expected s, ms, us or ns"));
}

TEST_CASE("import: a time unit that gives an implausible sample rate is refused naming one that fits",
          "[io][import][time]") {
  ImportOptions o;
  o.time_column = 0;  // ns stamps at 100 Hz read as seconds: 1e-7 Hz
  CHECK_THROWS_WITH(import_text("0,1\n10000000,2\n20000000,3\n", "ros.csv", o),
                    Catch::Contains("sample rate of 1e-07 Hz") && Catch::Contains("--time-unit ns it would be 100 Hz"));
  o.time_unit = TimeUnit::kNanoseconds;  // seconds read as ns: 1e11 Hz
  CHECK_THROWS_WITH(import_text("0,1\n0.01,2\n0.02,3\n", "s.csv", o),
                    Catch::Contains("is --time-unit right?") && Catch::Contains("--time-unit s it would be 100 Hz"));
}

namespace {

/// A .npy file as numpy.save writes it: magic, version, header dict padded to 64 bytes.
std::string npy_bytes(const std::string& descr, const std::string& shape, const std::string& data,
                      int major = 1, bool fortran = false) {
  std::string dict = "{'descr': '" + descr + "', 'fortran_order': " + (fortran ? "True" : "False") +
                     ", 'shape': " + shape + ", }";
  const std::size_t pre = major == 1 ? 10 : 12;
  while ((pre + dict.size() + 1) % 64 != 0) dict += ' ';
  dict += '\n';
  std::string out = "\x93NUMPY";
  out += static_cast<char>(major);
  out += '\0';
  const std::size_t len = dict.size();
  out += static_cast<char>(len & 0xff);
  out += static_cast<char>((len >> 8) & 0xff);
  if (major != 1) out += std::string(2, '\0');
  return out + dict + data;
}

template <class T>
std::string raw(const std::vector<T>& v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

}  // namespace

TEST_CASE("import: numpy .npy arrays (f8, f4, i4, i2; 1-D and 2-D; v1 and v2 headers) read as "
          "rows = samples",
          "[io][import][npy]") {
  TempDir dir("npy");
  ImportOptions o;
  const std::string f8 = dir.write("a.npy", npy_bytes("<f8", "(4, 2)", raw(std::vector<double>{0, 1.5, 0.01, 2.5, 0.02, 3.5, 0.03, 4.5})));
  o.time_column = 0;
  const Imported a = import_file(f8, o);
  CHECK(a.format == "npy");
  CHECK(*a.recording.time_s == std::vector<double>{0, 0.01, 0.02, 0.03});
  CHECK(a.recording.channels.at(0).rate_dps == std::vector<double>{1.5, 2.5, 3.5, 4.5});
  o.time_column = -1;
  const std::string f4 = dir.write("b.npy", npy_bytes("<f4", "(3,)", raw(std::vector<float>{0.1f, -2.0f, 3.25f}), 2));
  CHECK(import_file(f4, o).recording.channels.at(0).rate_dps ==
        std::vector<double>{static_cast<double>(0.1f), -2.0, 3.25});
  const std::string i2 = dir.write("c.npy", npy_bytes("<i2", "(3,)", raw(std::vector<std::int16_t>{-131, 0, 262})));
  o.rate_unit = RateUnit::kCounts;
  o.sensitivity_lsb_per_dps = 131.0;
  CHECK(import_file(i2, o).recording.channels.at(0).rate_dps == std::vector<double>{-1.0, 0.0, 2.0});
  o = ImportOptions{};
  const std::string i4 = dir.write("d.npy", npy_bytes("<i4", "(2, 5)", raw(std::vector<std::int32_t>{1, 2, 3, 4, 5, 6, 7, 8, 9, 10})));
  CHECK_THROWS_WITH(import_file(i4, o), Catch::Contains("reads as 5 channels of 2 samples") && Catch::Contains("--transpose"));
  o.transpose = true;
  const Imported t = import_file(i4, o);
  REQUIRE(t.recording.channels.size() == 2);
  CHECK(t.recording.channels[1].rate_dps == std::vector<double>{6, 7, 8, 9, 10});
}

TEST_CASE("import: a long .npy array reads as the text of the same numbers does, to the last bit, in "
          "every dtype, scaled or not, NaN rows found in any block",
          "[io][import][npy]") {
  // 5003 values: more than two of the reader's copy blocks, and a partial one at the end.
  TempDir dir("npylong");
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 0.3);
  const std::size_t n = 5003;
  std::vector<double> f8(n);
  std::vector<float> f4(n);
  std::vector<std::int32_t> i4(n);
  std::vector<std::int16_t> i2(n);
  for (std::size_t k = 0; k < n; ++k) {
    f8[k] = noise(rng);
    f4[k] = static_cast<float>(noise(rng));
    i4[k] = static_cast<std::int32_t>(std::lround(1000.0 * noise(rng)));
    i2[k] = static_cast<std::int16_t>(std::lround(100.0 * noise(rng)));
  }
  auto as_text = [](const auto& v) {
    std::string t;
    for (const auto& x : v) t += fmt::format("{:.17g}\n", static_cast<double>(x));
    return t;
  };
  for (const RateUnit unit : {RateUnit::kDegPerS, RateUnit::kRadPerS, RateUnit::kCounts}) {
    ImportOptions o;
    o.rate_unit = unit;
    if (unit == RateUnit::kCounts) o.sensitivity_lsb_per_dps = 131.0;
    INFO(to_string(unit));
    CHECK(import_file(dir.write("f8.npy", npy_bytes("<f8", fmt::format("({},)", n), raw(f8))), o).recording.channels.at(0).rate_dps ==
          import_text(as_text(f8), "f8.txt", o).recording.channels.at(0).rate_dps);
    CHECK(import_file(dir.write("f4.npy", npy_bytes("<f4", fmt::format("({},)", n), raw(f4))), o).recording.channels.at(0).rate_dps ==
          import_text(as_text(f4), "f4.txt", o).recording.channels.at(0).rate_dps);
    CHECK(import_file(dir.write("i4.npy", npy_bytes("<i4", fmt::format("({},)", n), raw(i4))), o).recording.channels.at(0).rate_dps ==
          import_text(as_text(i4), "i4.txt", o).recording.channels.at(0).rate_dps);
    CHECK(import_file(dir.write("i2.npy", npy_bytes("<i2", fmt::format("({},)", n), raw(i2))), o).recording.channels.at(0).rate_dps ==
          import_text(as_text(i2), "i2.txt", o).recording.channels.at(0).rate_dps);
  }
  // A NaN in the third block, an Inf in the last: those rows are findings, the rest samples.
  std::vector<double> bad = f8;
  bad[4500] = std::nan("");
  bad[5001] = std::numeric_limits<double>::infinity();
  std::vector<float> bad4 = f4;
  bad4[4100] = std::numeric_limits<float>::quiet_NaN();
  const ImportOptions o;
  const Imported b8 = import_file(dir.write("bad8.npy", npy_bytes("<f8", fmt::format("({},)", n), raw(bad))), o);
  const Imported b4 = import_file(dir.write("bad4.npy", npy_bytes("<f4", fmt::format("({},)", n), raw(bad4))), o);
  for (const auto& [im, rows] : {std::pair{&b8, std::vector<std::int64_t>{4501, 5002}}, std::pair{&b4, std::vector<std::int64_t>{4101}}}) {
    std::vector<std::int64_t> found;
    for (const Finding& f : im->findings) {
      CHECK(f.kind == FindingKind::kMalformedLine);
      found.push_back(f.first_line);
    }
    CHECK(found == rows);
    CHECK(im->recording.size() == n - rows.size());
  }
  // Two columns, with and without --transpose, as the text of the same table.
  std::vector<double> two(2 * n), two_t(2 * n);
  std::string text2;
  for (std::size_t k = 0; k < n; ++k) {
    two[2 * k] = f8[k];
    two[2 * k + 1] = -f8[n - 1 - k];
    two_t[k] = two[2 * k];
    two_t[n + k] = two[2 * k + 1];
    text2 += fmt::format("{:.17g},{:.17g}\n", two[2 * k], two[2 * k + 1]);
  }
  ImportOptions r;
  r.rate_unit = RateUnit::kRadPerS;
  const Imported from_text = import_text(text2, "two.csv", r);
  const Imported rows = import_file(dir.write("two.npy", npy_bytes("<f8", fmt::format("({}, 2)", n), raw(two))), r);
  r.transpose = true;
  const Imported cols = import_file(dir.write("two_t.npy", npy_bytes("<f8", fmt::format("(2, {})", n), raw(two_t))), r);
  for (std::size_t c = 0; c < 2; ++c) {
    CHECK(rows.recording.channels.at(c).rate_dps == from_text.recording.channels.at(c).rate_dps);
    CHECK(cols.recording.channels.at(c).rate_dps == from_text.recording.channels.at(c).rate_dps);
  }
}

TEST_CASE("import: .npy files numpy would not write, or that do not hold what they say, are refused",
          "[io][import][npy][hostile]") {
  TempDir dir("npybad");
  const ImportOptions o;
  const std::string data = raw(std::vector<double>{1, 2, 3});
  auto fails = [&](const std::string& name, const std::string& bytes, const std::string& why) {
    INFO(name);
    CHECK_THROWS_WITH(import_file(dir.write(name, bytes), o), Catch::Contains(why));
  };
  fails("be.npy", npy_bytes(">f8", "(3,)", data), "only little-endian");
  fails("c16.npy", npy_bytes("<c16", "(3,)", data), "only little-endian");
  fails("fortran.npy", npy_bytes("<f8", "(3,)", data, 1, true), "Fortran order");
  fails("3d.npy", npy_bytes("<f8", "(1, 1, 3)", data), "3 dimensions");
  fails("short.npy", npy_bytes("<f8", "(4,)", data), "truncated or damaged");
  fails("huge.npy", npy_bytes("<f8", "(100000000000,)", data), "truncated or damaged");
  fails("overflow.npy", npy_bytes("<f8", "(99999999999999999999,)", data), "a dimension too large");
  fails("magic.npy", "NUMPY" + std::string(100, ' '), "no \\x93NUMPY magic");
  fails("version.npy", std::string("\x93NUMPY\x09\x00\x10\x00", 10) + std::string(16, ' '), "version 9.0");
  std::string badkey = npy_bytes("<f8", "(3,)", data);
  badkey.replace(badkey.find("descr"), 5, "dtype");
  fails("key.npy", badkey, "unknown header key 'dtype'");
  std::string longhdr = npy_bytes("<f8", "(3,)", data);
  longhdr[8] = '\xff';
  longhdr[9] = '\xff';
  fails("len.npy", longhdr, "does not fit the file");
}

TEST_CASE("import: a column of numbers reads the same whether a line takes the one-number path or "
          "the general one",
          "[io][import][determinism]") {
  // A blank before each line end sends every line through the general path (the blank
  // is trimmed there); without it, lines that are one finite number take the short path.
  const std::vector<std::string> odd = {"1.5",     "-0.25",   ".5",       "5.",      "+1.5",      " 2.5",
                                        "1e-3",    "1E+3",    "1e",       "-",       "inf",       "-inf",
                                        "nan",     "1.5 2.5", "1.5,2.5",  "# note",  "",          "   ",
                                        "1.5\r",   "7\r\r",   "0x10",     "1.5x",    "00012",     "-0",
                                        "1e400",   "4.9e-324", "1.5\t",    "\"3\"",    std::string(5000, '1'),
                                        "0." + std::string(4100, '3')};
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<std::string> lines;
  for (int k = 0; k < 300000; ++k) {
    if (k % 997 == 5) lines.push_back(odd[static_cast<std::size_t>(k / 997) % odd.size()]);
    else lines.push_back(fmt::format("{:.17g}", noise(rng)));
  }
  std::string fast, general;
  for (std::size_t k = 0; k < lines.size(); ++k) {
    const bool last = k + 1 == lines.size();
    fast += lines[k] + (last ? "" : "\n");  // the last line without its line end
    general += lines[k] + (last ? " " : " \n");
  }
  for (const int threads : {1, 3}) {
    for (const std::string comment : {"#", "1"}) {
      ImportOptions o;
      o.threads = threads;
      o.header = HeaderMode::kAbsent;
      o.comment_prefix = comment;
      o.rate_unit = RateUnit::kRadPerS;
      INFO("threads " << threads << ", comment prefix " << comment);
      const Imported a = import_text(fast, "fast.txt", o);
      const Imported b = import_text(general, "general.txt", o);
      CHECK(a.recording.size() > 250000);  // fewer with "1" as the comment prefix
      CHECK(a.recording.channels.at(0).rate_dps == b.recording.channels.at(0).rate_dps);
      CHECK(a.recording.line == b.recording.line);
      CHECK(a.lines_read == b.lines_read);
      check_same_findings(a, b, /*same_messages=*/false);  // the messages name the file
    }
  }
  // A delimiter that can be part of a number splits the line as before: 1e5 is two fields.
  ImportOptions e;
  e.delimiter = 'e';
  e.header = HeaderMode::kAbsent;
  e.field_count = 1;
  const Imported split = import_text("2.5\n1e5\n3\n", "e.txt", e);
  CHECK(split.recording.channels.at(0).rate_dps == std::vector<double>{2.5, 3.0});
  REQUIRE(split.findings.size() == 1);
  CHECK(split.findings[0].kind == FindingKind::kFieldCount);
}

TEST_CASE("import: the shortest data lines fill each chunk's part exactly, in any thread count",
          "[io][import][determinism]") {
  // Each chunk's part of the recording holds at most min(its lines, half its bytes) + 1
  // samples; one-digit lines ("7\n") reach that bound, blank ones leave parts short.
  std::string text;
  std::vector<double> want;
  for (int k = 0; k < 3000000; ++k) {
    if (k % 100000 == 50) {
      text += "\n\n";
      continue;
    }
    const int digit = (k * 7) % 10;
    text += static_cast<char>('0' + digit);
    text += '\n';
    want.push_back(digit);
  }
  text += "3";  // the last line without its line end
  want.push_back(3);
  REQUIRE(text.size() > (std::size_t{4} << 20));  // above the parallel threshold
  for (int threads : {1, 2, 3, 8}) {
    INFO("threads " << threads);
    ImportOptions o;
    o.threads = threads;
    o.header = HeaderMode::kAbsent;
    const Imported got = import_text(text, "digits.txt", o);
    const std::vector<double>& v = got.recording.channels.at(0).rate_dps;
    REQUIRE(v.size() == want.size());
    CHECK(std::equal(v.begin(), v.end(), want.begin()));  // (a whole-vector CHECK would print 3e6 values)
    CHECK(got.findings.empty());
  }
}

TEST_CASE("import: text parsed in 1, 2, 3 or 8 threads gives the same recording and findings",
          "[io][import][determinism]") {
  // About 6 MB (above the parallel threshold), with bad lines of both kinds spread across
  // the file, runs of adjacent ones, and more ranges than are listed one by one.
  std::mt19937_64 rng(99);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::string text = "# header comment\ntime_s,gx,gy\n";
  for (int k = 0; k < 200000; ++k) {
    if (k % 20011 == 7 || (k > 150000 && k < 150004)) {
      text += fmt::format("{:.2f},x{},1\n", 0.01 * k, k);  // malformed
    } else if (k % 33331 == 5) {
      text += "1,2\n";  // wrong field count
    } else if (k % 50000 == 3) {
      text += "\n# a comment inside\n";
    } else {
      text += fmt::format("{:.2f},{:.15g},{:.15g}\n", 0.01 * k, noise(rng), noise(rng));
    }
  }
  ImportOptions o;
  o.time_column_name = "time_s";
  o.threads = 1;
  const Imported one = import_text(text, "big.csv", o);  // one thread: one sequential pass
  REQUIRE(one.findings.size() >= 3);
  CHECK(std::any_of(one.findings.begin(), one.findings.end(), [](const Finding& f) {
    return f.message.find("not listed one by one") != std::string::npos;
  }));
  for (int threads : {2, 3, 8}) {
    INFO("threads " << threads);
    o.threads = threads;
    const Imported many = import_text(text, "big.csv", o);
    CHECK(many.recording.line == one.recording.line);
    CHECK(*many.recording.time_s == *one.recording.time_s);
    CHECK(many.recording.channels[1].rate_dps == one.recording.channels[1].rate_dps);
    CHECK(many.lines_read == one.lines_read);
    check_same_findings(many, one, /*same_messages=*/true);
  }
}

namespace {

// A committed fuzz reproducer of fuzz_table_import (fuzz/regressions/table/NAME) without
// its selector byte: the file the fuzzer handed the reader.
std::string table_reproducer(const std::string& name) {
  std::ifstream in(std::string(GYROARRAY_SOURCE_DIR) + "/fuzz/regressions/table/" + name, std::ios::binary);
  REQUIRE(in);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  REQUIRE(bytes.size() > 1);
  return bytes.substr(1);
}

/// The error of importing dataset `dataset` of the committed table reproducer `name`,
/// written as `file` (empty when the import does not refuse it).
std::string hdf5_reproducer_error(const std::string& name, const std::string& file, const std::string& dataset) {
  TempDir dir("reproducer");
  const std::string path = dir.write(file, table_reproducer(name));
  ImportOptions o;
  o.format = FileFormat::kHdf5;
  o.dataset = dataset;
  try {
    import_file(path, o);
  } catch (const InvalidInput& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("import: a file on which libhdf5 itself crashes is refused with a message (fuzzing "
          "reproducer)",
          "[io][import][hdf5][hostile]") {
  // fuzz/regressions/table/hdf5_btree_segv: a damaged group B-tree that makes libhdf5
  // 1.10.8 (and h5py) die by SIGSEGV in H5F__accum_read; byte 0 is the fuzzer's selector.
  CHECK_THAT(hdf5_reproducer_error("hdf5_btree_segv", "bad.h5", "/rate_dps"),
             Catch::Contains("bad.h5: libhdf5 crashed reading the file's metadata") && Catch::Contains("damaged"));
}

TEST_CASE("import: a compact dataset whose header stores less than its shape is refused (fuzzing "
          "reproducer)",
          "[io][import][hdf5][hostile]") {
  // fuzz/regressions/table/hdf5_compact_header_short: /data/imu (3 x 40 doubles) with a
  // compact layout that stores 0 bytes; libhdf5 1.10.8 copies from a null buffer
  // (SIGSEGV in H5D__select_read) unless the layout is compared with the shape first.
  CHECK_THAT(hdf5_reproducer_error("hdf5_compact_header_short", "short.h5", "/data/imu"),
             Catch::Contains("short.h5: '/data/imu' of shape (3, 40) needs 960 bytes "
                             "but its header stores 0: the file is damaged"));
}

TEST_CASE("import: without line numbers the values are the same, and checks refuse the recording",
          "[io][import]") {
  ImportOptions o;
  o.time_column = 0;
  const std::string text = "t,x\n0,1\n0.01,2\n# c\n0.02,x\n0.03,4\n";
  const Imported with = import_text(text, "n.csv", o);
  o.line_numbers = false;
  const Imported without = import_text(text, "n.csv", o);
  CHECK(without.recording.line.empty());
  CHECK(without.recording.size() == with.recording.size());
  CHECK_FALSE(without.recording.numbered());
  CHECK(without.recording.channels[0].rate_dps == with.recording.channels[0].rate_dps);
  REQUIRE(without.findings.size() == 1);
  CHECK(without.findings[0].first_line == 5);  // findings still name the line
  CHECK_NOTHROW(without.recording.validate());
  CHECK_THROWS_WITH(recorded::check_recordings({without}, recorded::CheckOptions{}),
                    Catch::Contains("need the samples' line numbers"));
}
