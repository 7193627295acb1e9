#pragma once
// The gyroarray command line as a CLI::App: every subcommand with its options and its
// callback (cli/main.cpp parses and runs it; fuzz/fuzz_cli.cpp parses only).

#include <CLI/CLI.hpp>

namespace gyroarray::cli {

/// Registers every subcommand, the --version flag and the help layout on `app`.
void add_commands(CLI::App& app);

/// The top-level description (`gyroarray --help`).
const char* program_description();

}  // namespace gyroarray::cli
