#pragma once
// One run of `hourglass sweep` (the fill or one outlet) and the `hourglass run` arguments that start,
// restart or continue it: shared by the local runner (sweep_jobs) and the Slurm script (sweep_slurm).
#include <filesystem>
#include <string>
#include <vector>

namespace hourglass::cli {

struct SweepTask {
  std::string name;                    // "fill", "R04", ...
  std::filesystem::path dir;           // its run directory (absolute)
  std::vector<std::string> fresh;      // --set overrides of a new run
  std::vector<std::string> resume;     // --set overrides of a run continued from its checkpoint
};

// How a task's directory says it must go on.
enum class TaskStart { fresh, overwrite, resume };

// From the directory: a checkpoint continues; a run that died before its first checkpoint starts again.
TaskStart task_start(const SweepTask& task);

// The arguments after the program name: run CONFIG --out DIR --set ... [--resume CK | --overwrite] [--threads T].
std::vector<std::string> run_arguments(const std::string& config, const SweepTask& task, TaskStart start, int threads);

// `.sweep_done`: the marker of a run that finished (exit status 0).
inline bool task_finished(const std::filesystem::path& dir) { return std::filesystem::exists(dir / ".sweep_done"); }

}  // namespace hourglass::cli
