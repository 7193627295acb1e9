// The gyroarray command line: every subcommand on one CLI::App (cli/app.hpp).
#include "app.hpp"

#include <string>

#include <gyroarray/core/version.hpp>

#include "commands.hpp"

namespace gyroarray::cli {

const char* program_description() {
  return "gyroarray - design and simulate redundant arrays of MEMS rate gyros.\n"
         "Rates are in deg/s, angles in deg, times in s unless an option says otherwise.\n"
         "Faces, sensors and mounting positions are numbered from 1 on the command line.\n"
         "Run 'gyroarray COMMAND --help' for the options of one command.";
}

void add_commands(CLI::App& app) {
  app.set_version_flag("--version", std::string("gyroarray ") + gyroarray::version() +
                                        " (git " + gyroarray::git_revision() + ")");
  app.require_subcommand(1);
  app.fallthrough(false);
  add_run_command(app);
  add_geometry_command(app);
  add_simulate_command(app);
  add_allan_command(app);
  add_search_command(app);
  add_optimize_command(app);
  add_recorded_commands(app);
  add_fdi_command(app);
  // Keep `gyroarray --help` to one line per command: examples written into a
  // subcommand's description move to its own --help footer.
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
    const std::string d = sub->get_description();
    const auto at = d.find("\nExamples:");
    if (at == std::string::npos) continue;
    const std::string existing = sub->get_footer();
    sub->description(d.substr(0, at));
    sub->footer(d.substr(at + 1) + (existing.empty() ? "" : "\n" + existing));
  }
}

}  // namespace gyroarray::cli
