// `hourglass`: the command-line front end. Subcommands are registered from cmd_*.cpp.
#include <cstdio>
#include <exception>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "commands.hpp"
#include "hourglass/core/error.hpp"

int main(int argc, char** argv) {
  CLI::App app{"hourglass: granular silo flow — DEM simulation, coarse-graining and analysis"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "hourglass 0.1.0");
  hourglass::cli::add_run_command(app);
  hourglass::cli::add_cg_command(app);
  hourglass::cli::add_analyze_command(app);
  hourglass::cli::add_sweep_command(app);
  hourglass::cli::add_figures_command(app);
  hourglass::cli::add_export_vtk_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const hourglass::Error& e) {
    fmt::print(stderr, "hourglass: error: {}\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    fmt::print(stderr, "hourglass: internal error: {}\n", e.what());
    return 3;
  }
  return 0;
}
