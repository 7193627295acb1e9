// Placeholder until the simulate command lands.
#include "studies/cli/commands.hpp"

namespace gyroarray::cli {
void add_simulate_command(CLI::App& /*app*/) {}
}  // namespace gyroarray::cli
