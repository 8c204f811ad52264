#pragma once
// Each subcommand of `hourglass` lives in its own cmd_<name>.cpp and registers itself here.
// A registration adds the subcommand and its options to the app and sets its callback; the
// callback throws hourglass::Error on bad input, which main() turns into a message and exit 2.
namespace CLI {
class App;
}

namespace hourglass::cli {
void add_run_command(CLI::App& app);       // cmd_run.cpp      (dem)
void add_cg_command(CLI::App& app);        // cmd_cg.cpp       (cg)
void add_analyze_command(CLI::App& app);   // cmd_analyze.cpp  (analysis)
void add_sweep_command(CLI::App& app);     // cmd_sweep.cpp    (analysis)
void add_figures_command(CLI::App& app);   // cmd_figures.cpp  (analysis)
void add_export_vtk_command(CLI::App& app);  // cmd_export_vtk.cpp (io, dem)
}  // namespace hourglass::cli
