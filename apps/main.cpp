// `hourglass`: the command-line front end. Subcommands are registered from cmd_*.cpp.
#include <cstdio>
#include <exception>
#include <new>
#include <string>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "commands.hpp"
#include "mpi_launch.hpp"
#include "hourglass/core/build_info.hpp"
#include "hourglass/core/error.hpp"
#include "hourglass/io/hdf5_runtime.hpp"

int main(int argc, char** argv) {
  hourglass::skip_hdf5_exit_cleanup();
  hourglass::cli::mpi::init_if_launched(&argc, &argv);
  // Under mpirun the ranks but 0 are silent (rank 0 prints the same errors).
  const bool quiet = hourglass::cli::mpi::silent();
  CLI::App app{"hourglass: granular silo flow — DEM simulation, coarse-graining and analysis"};
  app.require_subcommand(1);
  app.set_version_flag("--version", fmt::format("hourglass {} (git {})", hourglass::build_info::version(),
                                                hourglass::build_info::git_commit()));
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
    if (!quiet) fmt::print(stderr, "hourglass: error: {}\n", e.what());
    return 2;
  } catch (const std::bad_alloc& e) {
    if (!quiet) fmt::print(stderr, "hourglass: error: out of memory ({}); use fewer particles, a coarser grid or a machine with "
               "more memory\n", e.what());
    return 3;
  } catch (const std::exception& e) {
    if (!quiet) fmt::print(stderr, "hourglass: internal error: {}\n", e.what());
    return 3;
  }
  return 0;
}
