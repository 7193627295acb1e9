// libFuzzer target: the command-line option parsers. The input is a command line, one
// argument per line ('\n'-separated; at most 64). It goes
//   1. through the whole `gyroarray` command line (cli::add_commands: every subcommand,
//      option, validator and transform), stopped before any command's body runs: the
//      bodies read and write files and compute, which the CLI case tests cover;
//   2. through the simulation flags' one parser (cli::simulation_from: the flags of
//      `simulate` and `fdi` resolved into the simulation schema, every key checked),
//      for both roles;
//   3. argument by argument through the value parsers the commands call on option values
//      (number lists, 1-based face lists, Allan estimators, units, policies, formats).
// Refusals (CLI::ParseError, gyroarray::InvalidInput) are fine; any other exception, a crash or
// a sanitizer report is a finding.
#include <CLI/CLI.hpp>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <gyroarray/core/errors.hpp>
#include <gyroarray/core/index_list.hpp>
#include <gyroarray/io/import.hpp>
#include <gyroarray/io/raw_output.hpp>
#include <gyroarray/io/recorded_files.hpp>
#include <gyroarray/recorded/characterize.hpp>
#include <gyroarray/recorded/check.hpp>
#include <gyroarray/recorded/fuse.hpp>
#include <gyroarray/recorded/sync.hpp>

#include "app.hpp"
#include "cli_util.hpp"
#include "recorded_args.hpp"
#include "sim_flags.hpp"

using namespace gyroarray;

namespace {

std::vector<std::string> arguments(const std::uint8_t* data, std::size_t size) {
  std::vector<std::string> args;
  std::string cur;
  for (std::size_t i = 0; i < size && args.size() < 64; ++i) {
    if (data[i] == '\n') {
      args.push_back(cur);
      cur.clear();
    } else {
      cur.push_back(static_cast<char>(data[i]));
    }
  }
  if (args.size() < 64) args.push_back(cur);
  return args;
}

template <class F>
void refused_or_parsed(F&& f) {
  try {
    f();
  } catch (const CLI::ParseError&) {
  } catch (const InvalidInput&) {
  }
}

// CLI11's parse(std::vector<std::string>&) takes the arguments last first.
void parse(CLI::App& app, const std::vector<std::string>& args) {
  std::vector<std::string> reversed(args.rbegin(), args.rend());
  refused_or_parsed([&] { app.parse(reversed); });
}

// Thrown by the top-level parse-complete callback: CLI11 runs it after every option,
// validator and requirement was processed and before any subcommand's callback.
struct ParsedOnly {};

void whole_command_line(const std::vector<std::string>& args) {
  CLI::App app{cli::program_description(), "gyroarray"};
  cli::add_commands(app);
  // The commands' callbacks stay in place (they own the parsed values' storage); they
  // are never reached.
  app.parse_complete_callback([] { throw ParsedOnly{}; });
  try {
    parse(app, args);
  } catch (const ParsedOnly&) {
  }
}

void simulation_flags(const std::vector<std::string>& args) {
  for (io::SimulationRole role : {io::SimulationRole::kMonteCarlo, io::SimulationRole::kFaultDetection}) {
    CLI::App cmd{"simulation flags", "simulate"};
    cli::SimulationFlags flags;
    cli::add_simulation_flags(cmd, flags, role == io::SimulationRole::kMonteCarlo);
    bool parsed = false;
    cmd.callback([&] { parsed = true; });
    parse(cmd, args);
    if (parsed && flags.config_file.empty())  // a --config file is the study loader's target
      refused_or_parsed([&] { (void)cli::simulation_from(flags, cmd, role); });
  }
}

void value_parsers(const std::string& t) {
  refused_or_parsed([&] { (void)cli::parse_number_list(t, "--x"); });
  refused_or_parsed([&] { (void)cli::parse_allan_estimator(t, "--estimator"); });
  refused_or_parsed([&] { (void)core::parse_one_based_list(t, 20, "--faces"); });
  refused_or_parsed([&] { (void)core::parse_one_based_list(t, 60, "--mapping", true); });
  refused_or_parsed([&] { (void)io::parse_time_unit(t); });
  refused_or_parsed([&] { (void)io::parse_rate_unit(t); });
  refused_or_parsed([&] { (void)io::parse_file_format(t); });
  refused_or_parsed([&] { (void)io::parse_raw_format(t); });
  refused_or_parsed([&] { (void)io::parse_known_bias_match(t); });
  refused_or_parsed([&] { (void)recorded::parse_time_base(t); });
  refused_or_parsed([&] { (void)recorded::parse_sync_mode(t); });
  refused_or_parsed([&] { (void)recorded::parse_policy(t); });
  refused_or_parsed([&] { (void)recorded::parse_noise_sigma(t); });
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 4096) return 0;  // a command line, not a file
  const std::vector<std::string> args = arguments(data, size);
  whole_command_line(args);
  simulation_flags(args);
  for (const std::string& t : args) value_parsers(t);
  return 0;
}
