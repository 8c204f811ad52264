// Placeholder registration until the cg subcommand lands.
#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "hourglass/core/error.hpp"

namespace hourglass::cli {
void add_cg_command(CLI::App& app) {
  auto* sub = app.add_subcommand("cg", "(not yet available)");
  sub->callback([] { throw Error("the 'cg' subcommand is not built yet"); });
}
}  // namespace hourglass::cli
