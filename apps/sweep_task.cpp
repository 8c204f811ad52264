#include "sweep_task.hpp"

namespace hourglass::cli {

namespace fs = std::filesystem;

TaskStart task_start(const SweepTask& task) {
  if (fs::exists(task.dir / "checkpoint.h5")) return TaskStart::resume;
  if (fs::exists(task.dir / "run_info.json") || fs::exists(task.dir / "discharge.csv")) return TaskStart::overwrite;
  return TaskStart::fresh;
}

std::vector<std::string> run_arguments(const std::string& config, const SweepTask& task, TaskStart start, int threads) {
  std::vector<std::string> a = {"run", config, "--out", task.dir.string()};
  for (const auto& o : start == TaskStart::resume ? task.resume : task.fresh) a.insert(a.end(), {"--set", o});
  if (start == TaskStart::resume) a.insert(a.end(), {"--resume", (task.dir / "checkpoint.h5").string()});
  if (start == TaskStart::overwrite) a.push_back("--overwrite");
  if (threads > 0) a.insert(a.end(), {"--threads", std::to_string(threads)});
  return a;
}

}  // namespace hourglass::cli
