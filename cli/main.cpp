// gyroarray: design and simulate redundant arrays of MEMS rate gyros.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include <gyroarray/core/errors.hpp>
#include <gyroarray/io/yaml.hpp>

#include "app.hpp"

int main(int argc, char** argv) {
  CLI::App app{gyroarray::cli::program_description(), "gyroarray"};
  // Only the named command's options when argv[1] names one (the same parse: no other
  // command could match after it); every command otherwise, for --help and errors.
  const std::string first = argc > 1 ? argv[1] : "";
  if (!first.empty() && first[0] != '-') {
    const std::vector<std::string> names = gyroarray::cli::command_names();
    if (std::find(names.begin(), names.end(), first) == names.end()) {
      const std::string guess = gyroarray::io::closest_match(first, names);
      std::string list;
      for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
      std::fprintf(stderr, "gyroarray: error: unknown command '%s'%s; the commands are %s (see 'gyroarray --help')\n",
                   first.c_str(), guess.empty() ? "" : (" (did you mean '" + guess + "'?)").c_str(), list.c_str());
      return 2;
    }
  }
  gyroarray::cli::add_commands(app, first);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "gyroarray: error: %s (see 'gyroarray --help')\n", e.what());
    return 2;
  } catch (const gyroarray::InvalidInput& e) {
    std::fprintf(stderr, "gyroarray: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gyroarray: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
