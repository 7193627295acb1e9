#include "recorded_args.hpp"

#include <fmt/format.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

#include <gyroarray/core/errors.hpp>
#include <gyroarray/core/index_list.hpp>
#include <gyroarray/io/results.hpp>

#include "cli_util.hpp"

namespace gyroarray::cli {

std::vector<std::string> split_names(const std::string& text) {
  std::vector<std::string> out;
  std::string item;
  for (char c : text + ",") {
    if (c == ',') {
      if (!item.empty()) out.push_back(item);
      item.clear();
    } else {
      item += c;
    }
  }
  return out;
}

sim::AllanEstimator parse_allan_estimator(const std::string& text, const std::string& flag) {
  if (text == "overlapping") return sim::AllanEstimator::kOverlapping;
  if (text == "non-overlapping") return sim::AllanEstimator::kNonOverlapping;
  if (text == "modified") return sim::AllanEstimator::kModified;
  if (text == "hadamard") return sim::AllanEstimator::kHadamard;
  throw InvalidInput(flag + " '" + text +
                     "': expected overlapping, non-overlapping, modified or hadamard");
}

io::ImportOptions import_options(const ImportArgs& a) {
  using namespace io;
  ImportOptions o;
  o.format = parse_file_format(a.format);
  o.dataset = a.dataset;
  o.transpose = a.transpose;
  if (a.time_col < 0 || a.time_col > io::kMaxFields)
    throw InvalidInput(fmt::format("--time-col: expected a column 1..{} (0 = none), got {}", io::kMaxFields, a.time_col));
  if (a.fields < 0 || a.fields > io::kMaxFields)
    throw InvalidInput(fmt::format("--fields: expected 0..{} fields per line (0 = the first line's), got {}",
                                   io::kMaxFields, a.fields));
  if (!(a.sensitivity >= 0.0) || !std::isfinite(a.sensitivity))
    throw InvalidInput(fmt::format("--sensitivity: expected a finite sensitivity > 0 LSB per deg/s, got {}",
                                   a.sensitivity));
  if (!(a.quant_step >= 0.0) || !std::isfinite(a.quant_step))
    throw InvalidInput(fmt::format("--quant-step: expected a finite step >= 0 deg/s, got {}", a.quant_step));
  o.time_column = a.time_col - 1;
  o.time_column_name = a.time_name;
  try {
    o.time_unit = parse_time_unit(a.time_unit);
  } catch (const InvalidInput&) {
    throw InvalidInput("--time-unit: expected s, ms, us or ns, got '" + a.time_unit + "'");
  }
  if (!a.rate_cols.empty())
    o.rate_columns = core::parse_one_based_list(a.rate_cols, io::kMaxFields, "--rate-cols");
  o.rate_column_names = split_names(a.rate_names);
  o.channel_names = split_names(a.names);
  o.rate_unit = parse_rate_unit(a.unit);
  o.sensitivity_lsb_per_dps = a.sensitivity;
  o.quant_step_dps = a.quant_step;
  o.field_count = a.fields;
  if (a.delimiter.empty() || a.delimiter == "auto") {
    o.delimiter = '\0';
  } else if (a.delimiter == "tab") {
    o.delimiter = '\t';
  } else if (a.delimiter == "space" || a.delimiter == "whitespace") {
    o.delimiter = '\0';
  } else if (a.delimiter.size() == 1) {
    o.delimiter = a.delimiter[0];
  } else {
    throw InvalidInput("--delimiter: expected one character, tab, space or auto");
  }
  if (a.header == "auto") o.header = HeaderMode::kAuto;
  else if (a.header == "yes") o.header = HeaderMode::kPresent;
  else if (a.header == "no") o.header = HeaderMode::kAbsent;
  else throw InvalidInput("--header: expected auto, yes or no");
  o.validate();
  return o;
}

void add_import_options(CLI::App* cmd, ImportArgs& a, const std::string& imp) {
  cmd->add_option("--format", a.format, "auto (by extension: .mat, .h5/.hdf5, .npy, else text), text, razor, mat, hdf5, npy")
      ->capture_default_str()->group(imp);
  cmd->add_option("--dataset", a.dataset, "MAT variable name or HDF5 dataset path")
      ->capture_default_str()->group(imp);
  cmd->add_flag("--transpose", a.transpose, "HDF5, .npy: the data are stored (channels, samples)")->group(imp);
  cmd->add_option("--time-col", a.time_col, "time column, 1-based (0 = no time column; razor: 1)")
      ->capture_default_str()->group(imp);
  cmd->add_option("--time-name", a.time_name, "time column by header name")->group(imp);
  cmd->add_option("--time-unit", a.time_unit,
                  "s, ms, us or ns (razor: ms); a rate outside 0.1 Hz..50 kHz is refused as a wrong unit")
      ->capture_default_str()->group(imp);
  cmd->add_option("--rate-cols", a.rate_cols,
                  "rate columns, 1-based, e.g. 2,3,4 (default: all but the time column; razor: 8,9,10)")
      ->group(imp);
  cmd->add_option("--rate-names", a.rate_names, "rate columns by header name, e.g. gx,gy,gz")->group(imp);
  cmd->add_option("--names", a.names, "channel labels, e.g. x,y,z")->group(imp);
  cmd->add_option("--unit", a.unit, "rate unit: deg/s, rad/s or counts")->capture_default_str()->group(imp);
  cmd->add_option("--sensitivity", a.sensitivity,
                  "counts: LSB per deg/s (ITG-3200 14.375, MPU6050 +-250 deg/s: 131)")
      ->group(imp);
  cmd->add_option("--delimiter", a.delimiter, "text: one character, tab, space (default: auto)")
      ->group(imp);
  cmd->add_option("--header", a.header, "text: auto, yes or no")->capture_default_str()->group(imp);
  cmd->add_option("--fields", a.fields, "text: expected fields per line (0 = the first line's)")
      ->group(imp);
}

void require_in_range(double value, double lo, double hi, const std::string& flag,
                      const std::string& what) {
  if (!(value >= lo && value <= hi))
    throw InvalidInput(fmt::format("{}: expected {}, got {}", flag, what, value));
}

std::string plot_base(const std::string& file) {
  for (const char* ext : {".png", ".svg", ".PNG", ".SVG"}) {
    const std::string e(ext);
    if (file.size() > e.size() && file.compare(file.size() - e.size(), e.size(), e) == 0)
      return file.substr(0, file.size() - e.size());
  }
  return file;
}

void plot_allan_figure(const std::string& base, const std::string& data_json, bool to_stderr) {
  const std::string data = base + ".plotdata." + std::to_string(::getpid()) + ".json";
  io::write_text_atomic(data, data_json);
  const std::string cmd = script_command(
      "plot_allan.py", "\"" + data + "\" --out \"" + base + "\"" + (to_stderr ? " 1>&2" : ""));
  const int rc = std::system(cmd.c_str());
  std::remove(data.c_str());
  if (rc != 0) throw std::runtime_error("--plot: the plotting script failed: " + cmd);
}

void retire_option(CLI::App* cmd, const std::string& flag, const std::string& advice) {
  cmd->add_option(flag, "")
      ->group("")  // hidden from --help
      ->each([flag, advice](const std::string&) {
        throw InvalidInput(flag + ": no longer an option; " + advice);
      });
}

}  // namespace gyroarray::cli
