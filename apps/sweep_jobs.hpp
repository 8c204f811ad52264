#pragma once
// The local side of `hourglass sweep`: each run as a subprocess (behind a launcher such as mpirun),
// at most N at once, its output in DIR/logs/<run>.log, a `.sweep_done` marker when it exits 0.
#include <filesystem>
#include <string>
#include <vector>

namespace hourglass::cli {

struct Job {
  std::string name;
  std::filesystem::path dir;
  std::vector<std::string> argv;  // the whole command: launcher words, the executable, its arguments
  std::string shown;              // the command as the progress line shows it
};

// SIGINT and SIGTERM set a flag instead of stopping the sweep, which forwards SIGTERM to its runs.
void install_sweep_signals();
bool sweep_interrupted();

// Runs the jobs, at most `parallel` at once. Returns the names of the failed ones.
std::vector<std::string> run_jobs(const std::vector<Job>& jobs, int parallel, const std::filesystem::path& logs);

}  // namespace hourglass::cli
