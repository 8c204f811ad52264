// Placeholder registration until the run subcommand lands.
#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "hourglass/core/error.hpp"

namespace hourglass::cli {
void add_run_command(CLI::App& app) {
  auto* sub = app.add_subcommand("run", "(not yet available)");
  sub->callback([] { throw Error("the 'run' subcommand is not built yet"); });
}
}  // namespace hourglass::cli
