// Placeholder until the allan command lands.
#include "studies/cli/commands.hpp"

namespace gyroarray::cli {
void add_allan_command(CLI::App& /*app*/) {}
}  // namespace gyroarray::cli
