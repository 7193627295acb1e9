// Placeholder until the optimize command lands.
#include "studies/cli/commands.hpp"

namespace gyroarray::cli {
void add_optimize_command(CLI::App& /*app*/) {}
}  // namespace gyroarray::cli
