#pragma once
// Subcommands of the gyroarray executable. Each add_* registers one subcommand (with its
// options and its callback) on the top-level app. Keep them thin: parse, call the
// libraries, print. Errors: throw gyroarray::InvalidInput (or CLI11 errors); main()
// turns them into a one-line message and exit code 2 (bad input) or 1 (failure).

#include <CLI/CLI.hpp>

namespace gyroarray::cli {

void add_geometry_command(CLI::App& app);   // cli/cmd_geometry.cpp
void add_simulate_command(CLI::App& app);   // cli/cmd_simulate.cpp
void add_allan_command(CLI::App& app);      // cli/cmd_allan.cpp
void add_search_command(CLI::App& app);     // cli/cmd_search.cpp
void add_optimize_command(CLI::App& app);   // cli/cmd_optimize.cpp
void add_run_command(CLI::App& app);        // cli/cmd_run.cpp
void add_recorded_commands(CLI::App& app);  // cli/cmd_recorded.cpp (check, characterize, fuse)
void add_fdi_command(CLI::App& app);        // cli/cmd_fdi.cpp (fault detection and isolation)

}  // namespace gyroarray::cli
