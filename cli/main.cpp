// gyroarray: design and simulate redundant arrays of MEMS rate gyros.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include <gyroarray/core/errors.hpp>

#include "app.hpp"

int main(int argc, char** argv) {
  CLI::App app{gyroarray::cli::program_description(), "gyroarray"};
  gyroarray::cli::add_commands(app);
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
