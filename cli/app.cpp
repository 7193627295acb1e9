// The gyroarray command line: every subcommand on one CLI::App (cli/app.hpp).
#include "app.hpp"

#include <initializer_list>
#include <string>
#include <vector>

#include <gyroarray/core/version.hpp>

#include "commands.hpp"

namespace gyroarray::cli {

const char* program_description() {
  return "gyroarray - design and simulate redundant arrays of MEMS rate gyros.\n"
         "Rates are in deg/s, angles in deg, times in s unless an option says otherwise.\n"
         "Faces, sensors and mounting positions are numbered from 1 on the command line.\n"
         "Run 'gyroarray COMMAND --help' for the options of one command.";
}

namespace {

// Each registration function and the subcommands it adds, in `gyroarray --help` order.
struct CommandGroup {
  void (*add)(CLI::App&);
  std::initializer_list<const char*> names;
};
const CommandGroup kGroups[] = {
    {&add_run_command, {"run"}},
    {&add_geometry_command, {"geometry"}},
    {&add_simulate_command, {"simulate"}},
    {&add_allan_command, {"allan"}},
    {&add_search_command, {"search"}},
    {&add_optimize_command, {"optimize"}},
    {&add_recorded_commands, {"check", "characterize", "fuse"}},
    {&add_fdi_command, {"fdi"}},
};

}  // namespace

std::vector<std::string> command_names() {
  std::vector<std::string> v;
  for (const CommandGroup& g : kGroups)
    for (const char* n : g.names) v.emplace_back(n);
  return v;
}

void add_commands(CLI::App& app, const std::string& only) {
  app.set_version_flag("--version", std::string("gyroarray ") + gyroarray::version() +
                                        " (git " + gyroarray::git_revision() + ")");
  app.require_subcommand(1);
  app.fallthrough(false);
  // A command line naming a command needs only that command's options: defining all of
  // them took most of a short run's start (CLI11 allocates each option's strings).
  const CommandGroup* one = nullptr;
  for (const CommandGroup& g : kGroups)
    for (const char* n : g.names)
      if (only == n) one = &g;
  if (one) {
    one->add(app);
  } else {
    for (const CommandGroup& g : kGroups) g.add(app);
  }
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
