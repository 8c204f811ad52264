#pragma once
// `hourglass sweep --slurm FILE`: the sweep as a Slurm job array instead of local subprocesses.
// Task 0 is the fill, task k (1..K) the k-th outlet; the script's own range is the outlets, so the
// fill is submitted first with --array=0 and the outlets after it (--dependency=afterok).
#include <filesystem>
#include <string>
#include <vector>

#include "sweep_task.hpp"

namespace hourglass::cli {

struct SlurmSettings {
  std::string file;                // the script to write
  int ranks = 1;                   // MPI ranks per run (--ntasks)
  int threads = 1;                 // threads per rank (--cpus-per-task)
  std::string time;                // --time, empty: the partition's default
  std::string partition;           // --partition, empty: the cluster's default
  std::string launcher = "srun";   // template (sweep_launcher.hpp) before the executable
  int max_running = 0;             // array throttle (%N), 0: none
};

// The script: resources, then per task its run directory and overrides, then the resume logic
// (done: exit 0; checkpoint: --resume; a run without one: --overwrite; else fresh).
std::string slurm_script(const SlurmSettings& s, const std::string& exe, const std::string& config,
                         const std::filesystem::path& sweep_dir, const SweepTask& fill,
                         const std::vector<SweepTask>& outlets);

// Submits the written script with sbatch: the fill (unless finished), then the outlets after it.
// Throws a clear error when sbatch is not on PATH. Prints the job ids.
void submit_slurm(const SlurmSettings& s, bool fill_finished);

}  // namespace hourglass::cli
