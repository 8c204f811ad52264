// Placeholder registration until the analyze subcommand lands.
#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "hourglass/core/error.hpp"

namespace hourglass::cli {
void add_analyze_command(CLI::App& app) {
  auto* sub = app.add_subcommand("analyze", "(not yet available)");
  sub->callback([] { throw Error("the 'analyze' subcommand is not built yet"); });
}
}  // namespace hourglass::cli
