// Placeholder registration until the figures subcommand lands.
#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "hourglass/core/error.hpp"

namespace hourglass::cli {
void add_figures_command(CLI::App& app) {
  auto* sub = app.add_subcommand("figures", "(not yet available)");
  sub->callback([] { throw Error("the 'figures' subcommand is not built yet"); });
}
}  // namespace hourglass::cli
