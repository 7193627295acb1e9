#pragma once
// Small helpers shared by the command-line subcommands.

#include <CLI/CLI.hpp>

#include <chrono>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include <gyroarray/core/errors.hpp>
#include <gyroarray/core/stop.hpp>

namespace gyroarray::cli {

/// Parses "a,b,c" into finite numbers. Throws InvalidInput naming `what` and the item
/// ("is not a number", "is not a finite number": nan, inf, 1e999).
std::vector<double> parse_number_list(const std::string& text, const std::string& what);

/// Prints `text` to stdout and flushes.
void print(const std::string& text);

/// Shell command that runs one of the plotting scripts (scripts/NAME) with `args`
/// (already quoted): the interpreter is $GYROARRAY_PYTHON, else the Python 3 found when
/// gyroarray was configured; the scripts are in $GYROARRAY_SCRIPTS_DIR, else in
/// <directory of the executable>/../share/gyroarray/scripts (build and install trees).
std::string script_command(const std::string& name, const std::string& args);

/// While alive, SIGINT and SIGTERM request a stop (the token's flag is set; long work
/// stops within about a second and keeps what was finished); a second signal ends the
/// process at once with the conventional code. The previous handlers come back on
/// destruction. One per command; it is the program's, not a library's, business.
class StopOnSignals {
 public:
  StopOnSignals();
  ~StopOnSignals();
  StopOnSignals(const StopOnSignals&) = delete;
  StopOnSignals& operator=(const StopOnSignals&) = delete;
  core::StopToken token() const;
  bool stopped() const;
  int exit_code() const;  ///< 128 + the signal (130 SIGINT, 143 SIGTERM)
};

/// The one progress reporter of long commands: a bar on a terminal, otherwise a line
/// every `interval_s` seconds with the work done, the rate and the time left (so logs
/// of batch jobs show progress too). Thread-safe; `quiet` shows nothing.
class Progress {
 public:
  Progress(std::string what, bool quiet, double interval_s = 5.0);
  /// `done` of `total` units (`unit`: "trials", "run points", "configurations").
  void update(double done, double total, const std::string& unit, const std::string& label = {});
  void finish();

 private:
  std::string what_;
  bool quiet_, terminal_;
  double interval_s_;
  std::chrono::steady_clock::time_point start_, last_;
  bool shown_ = false;
  std::mutex mu_;
};

/// Half of this machine's physical memory [GB]: the default --memory-limit.
double default_memory_limit_gb();
/// OpenMP's default thread count.
int available_threads();
/// "1.2 GB", "340 kB"; "3.5 min", "2.1 h".
std::string format_bytes(double bytes);
std::string format_seconds(double seconds);

/// True when stderr is a terminal (progress bars are shown only then).
bool stderr_is_terminal();

/// A flag renamed by docs/conventions.md: the old spelling and the one to use.
struct RenamedFlag {
  std::string old_name;  ///< e.g. "--max-k"
  std::string new_name;  ///< e.g. "--max-size"
};

/// Registers every old spelling on `command`, hidden from --help: using one (with or
/// without a value) fails while parsing with "--max-k: renamed to --max-size
/// (docs/conventions.md); did you mean --max-size?" and exit code 2. Old spellings are
/// never aliases. Call once per command with its table, e.g.
///   reject_renamed_flags(*cmd, {{"--min-k", "--min-size"}, {"--max-k", "--max-size"}});
void reject_renamed_flags(CLI::App& command, const std::vector<RenamedFlag>& renamed);

/// How a command spells the libraries' settings: core::FieldError::field() (the YAML key
/// of docs/conventions.md) -> the flag, e.g. {"max_size", "--max-size"}.
using FlagNames = std::map<std::string, std::string>;

/// `message` with a leading "<field>: " (or "AllanOptions.<field>: ") replaced by the flag
/// that sets the field: library errors name fields, the command line names flags.
std::string with_flag_name(const std::string& message, const FlagNames& flags);

/// Runs `work` and returns its result; a core::FieldError about a setting in `flags`, or
/// an InvalidInput whose message starts with such a field, is rethrown as InvalidInput in
/// the user's words ("--max-size: 13 sensors, but only 3 ..."); anything else passes
/// through unchanged.
template <class F>
decltype(auto) naming_flags(const FlagNames& flags, F&& work) {
  try {
    return work();
  } catch (const FieldError& e) {
    const auto it = flags.find(e.field());
    if (it == flags.end()) throw;
    throw InvalidInput(it->second + ": " + e.reason());
  } catch (const InvalidInput& e) {
    const std::string m = with_flag_name(e.what(), flags);
    if (m == e.what()) throw;
    throw InvalidInput(m);
  }
}

/// naming_flags for work without a result.
void with_flag_names(const FlagNames& flags, const std::function<void()>& work);

}  // namespace gyroarray::cli
