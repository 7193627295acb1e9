// Placeholder until the recorded-data commands land.
#include "studies/cli/commands.hpp"

namespace gyroarray::cli {
void add_recorded_commands(CLI::App& /*app*/) {}
}  // namespace gyroarray::cli
