// Placeholder until the search command lands.
#include "studies/cli/commands.hpp"

namespace gyroarray::cli {
void add_search_command(CLI::App& /*app*/) {}
}  // namespace gyroarray::cli
