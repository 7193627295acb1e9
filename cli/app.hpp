#pragma once
// The gyroarray command line as a CLI::App: every subcommand with its options and its
// callback (cli/main.cpp parses and runs it; fuzz/fuzz_cli.cpp parses only).

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace gyroarray::cli {

/// Registers the subcommands, the --version flag and the help layout on `app`: every
/// subcommand, or only the one named `only` (and those registered with it) when that is
/// one of command_names().
void add_commands(CLI::App& app, const std::string& only = {});

/// The names of every subcommand, in `gyroarray --help` order.
std::vector<std::string> command_names();

/// The top-level description (`gyroarray --help`).
const char* program_description();

}  // namespace gyroarray::cli
