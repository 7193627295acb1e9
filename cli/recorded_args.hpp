#pragma once
// Flags shared by the commands that read recorded data (check, characterize, fuse,
// allan): the import flags with one spelling and one conversion into io::ImportOptions
// (docs/recorded.md section 1), and the one parser of Allan estimator names.

#include <CLI/CLI.hpp>

#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

#include <gyroarray/core/errors.hpp>

#include <gyroarray/io/import.hpp>

#include "cli_util.hpp"
#include <gyroarray/sim/allan.hpp>

namespace gyroarray::cli {

struct ImportArgs {
  std::string format = "auto";
  std::string dataset = "gyroBuffer";
  bool transpose = false;
  int time_col = 0;  ///< 1-based, 0 = none
  std::string time_name;
  std::string time_unit = "s";
  std::string rate_cols;
  std::string rate_names;
  std::string names;
  std::string unit = "deg/s";
  double sensitivity = 0.0;
  std::string delimiter;
  std::string header = "auto";
  int fields = 0;
  double quant_step = 0.0;  ///< declared quantization step [deg/s] (a check flag too)
};

/// Registers --format, --dataset, --transpose, --time-col, --time-name, --time-unit,
/// --rate-cols, --rate-names, --names, --unit, --sensitivity, --delimiter, --header and
/// --fields in option group `group`.
void add_import_options(CLI::App* cmd, ImportArgs& args, const std::string& group = "Import");

/// The library options; throws InvalidInput naming the flag as typed.
io::ImportOptions import_options(const ImportArgs& args);

/// "overlapping", "non-overlapping", "modified", "hadamard"; throws InvalidInput naming
/// `flag`.
sim::AllanEstimator parse_allan_estimator(const std::string& text, const std::string& flag);

/// "a,b,c" -> {"a", "b", "c"} (empty items dropped).
std::vector<std::string> split_names(const std::string& text);

/// Throws InvalidInput naming `flag` unless `value` is finite and in [lo, hi].
void require_in_range(double value, double lo, double hi, const std::string& flag,
                      const std::string& what);

/// --plot FILE: the figure's base path (FILE without a .png or .svg extension).
std::string plot_base(const std::string& file);

/// Writes `data_json` (io::allan_plot_data) beside `base`, runs scripts/plot_allan.py
/// through script_command (it writes base.png and base.svg), and removes the data file.
/// `to_stderr`: the script's "wrote" lines go to stderr (under --json). Throws
/// std::runtime_error naming the command when the script fails.
void plot_allan_figure(const std::string& base, const std::string& data_json, bool to_stderr);

/// A flag that no longer exists: using it fails with `advice` (conventions: old
/// spellings are rejected with the new one named, never silently aliased).
void retire_option(CLI::App* cmd, const std::string& flag, const std::string& advice);

}  // namespace gyroarray::cli
