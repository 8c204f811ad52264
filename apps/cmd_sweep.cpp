// Placeholder registration until the sweep subcommand lands.
#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "hourglass/core/error.hpp"

namespace hourglass::cli {
void add_sweep_command(CLI::App& app) {
  auto* sub = app.add_subcommand("sweep", "(not yet available)");
  sub->callback([] { throw Error("the 'sweep' subcommand is not built yet"); });
}
}  // namespace hourglass::cli
