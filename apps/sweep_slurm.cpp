#include "sweep_slurm.hpp"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <sstream>

#include <fmt/format.h>

#include "hourglass/core/error.hpp"
#include "sweep_launcher.hpp"

namespace hourglass::cli {
namespace {

namespace fs = std::filesystem;

std::string sh_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string sh_words(const std::vector<std::string>& words) {
  std::string s;
  for (const auto& w : words) {
    if (!s.empty()) s += ' ';
    s += sh_quote(w);
  }
  return s;
}

std::string set_words(const std::vector<std::string>& overrides) {
  std::vector<std::string> w;
  for (const auto& o : overrides) w.insert(w.end(), {"--set", o});
  return sh_words(w);
}

bool on_path(const std::string& program) {
  const char* path = std::getenv("PATH");
  std::istringstream dirs(path ? path : "");
  for (std::string d; std::getline(dirs, d, ':');)
    if (!d.empty() && ::access((fs::path(d) / program).c_str(), X_OK) == 0) return true;
  return false;
}

// Runs sbatch --parsable ARGS FILE; returns the job id (the part before ';').
std::string sbatch(const std::string& args, const std::string& file) {
  const std::string cmd = "sbatch --parsable " + args + " " + sh_quote(file) + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  std::string out;
  char buf[512];
  while (pipe && fgets(buf, sizeof buf, pipe)) out += buf;
  const int status = pipe ? pclose(pipe) : -1;
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  if (status != 0 || out.empty()) throw Error(fmt::format("sweep: {} failed: {}", cmd.substr(0, cmd.size() - 5), out));
  return out.substr(0, out.find(';'));
}

}  // namespace

std::string slurm_script(const SlurmSettings& s, const std::string& exe, const std::string& config,
                         const fs::path& sweep_dir, const SweepTask& fill, const std::vector<SweepTask>& outlets) {
  const std::size_t k = outlets.size();
  const std::string range = k == 1 ? "1" : fmt::format("1-{}", k);
  const std::string file = fs::absolute(s.file).string();
  std::ostringstream o;
  o << "#!/bin/bash\n"
    << "# hourglass sweep as a Slurm job array (written by hourglass sweep --slurm).\n"
    << fmt::format("# Task 0 is the fill, tasks {} the outlets. Submit the fill, then the outlets after it:\n", range)
    << fmt::format("#   fill=$(sbatch --parsable --array=0 {0}) && sbatch --dependency=afterok:${{fill%%;*}} {0}\n",
                   sh_quote(file))
    << "# (hourglass sweep ... --submit does this). Resubmitting the same way resumes: a task whose\n"
    << "# run finished exits at once, one with a checkpoint continues from it, one without starts again.\n"
    << "#SBATCH --job-name=hourglass-sweep\n"
    << fmt::format("#SBATCH --array={}{}\n", range, s.max_running > 0 ? fmt::format("%{}", s.max_running) : "")
    << fmt::format("#SBATCH --ntasks={}\n#SBATCH --cpus-per-task={}\n", s.ranks, s.threads);
  if (!s.time.empty()) o << "#SBATCH --time=" << s.time << "\n";
  if (!s.partition.empty()) o << "#SBATCH --partition=" << s.partition << "\n";
  o << "#SBATCH --output=" << (sweep_dir / "logs" / "slurm-%A_%a.log").string() << "\n"
    << "set -eo pipefail\n"
    << "HOURGLASS=" << sh_quote(exe) << "\n"
    << "CONFIG=" << sh_quote(config) << "\n"
    << "LOGS=" << sh_quote((sweep_dir / "logs").string()) << "\n"
    << "THREADS=" << s.threads << "\n"
    << "LAUNCH=(" << sh_words(expand_launcher(s.launcher, s.ranks, s.threads)) << ")\n"
    << "export OMP_NUM_THREADS=$THREADS\n"
    << "# Slurm 22.05 stopped srun taking --cpus-per-task from sbatch\n"
    << "export SRUN_CPUS_PER_TASK=${SLURM_CPUS_PER_TASK:-$THREADS}\n"
    << fmt::format("task=${{SLURM_ARRAY_TASK_ID:?not a Slurm array task (0 = fill, {} = outlets)}}\n", range)
    << "case \"$task\" in\n";
  const auto emit = [&](std::size_t index, const SweepTask& t) {
    o << fmt::format("  {}) name={}; dir={}\n", index, t.name, sh_quote(t.dir.string()))
      << "     fresh=(" << set_words(t.fresh) << ")\n"
      << "     resume=(" << set_words(t.resume) << ") ;;\n";
  };
  emit(0, fill);
  for (std::size_t i = 0; i < k; ++i) emit(i + 1, outlets[i]);
  o << fmt::format("  *) echo \"hourglass sweep: no task $task (0 = fill, {} = outlets)\" >&2; exit 2 ;;\n", range)
    << "esac\n"
    << "if [ -e \"$dir/.sweep_done\" ]; then echo \"hourglass sweep: $name: already done\"; exit 0; fi\n"
    << "if [ -e \"$dir/checkpoint.h5\" ]; then args=(\"${resume[@]}\" --resume \"$dir/checkpoint.h5\")\n"
    << "elif [ -e \"$dir/run_info.json\" ] || [ -e \"$dir/discharge.csv\" ]; then args=(\"${fresh[@]}\" --overwrite)\n"
    << "else args=(\"${fresh[@]}\"); fi\n"
    << "if [ \"$task\" != 0 ] && [ ! -e \"$dir/checkpoint.h5\" ] && [ ! -e " << sh_quote((fill.dir / ".sweep_done").string())
    << " ]; then\n"
    << "  echo \"hourglass sweep: $name: the fill (task 0) has not finished; submit it first\" >&2; exit 2\n"
    << "fi\n"
    << "mkdir -p \"$dir\"\n"
    << "echo \"hourglass sweep: $name: ${LAUNCH[*]} $HOURGLASS run $CONFIG --out $dir ${args[*]} --threads $THREADS"
       " (log: $LOGS/$name.log)\"\n"
    << "\"${LAUNCH[@]}\" \"$HOURGLASS\" run \"$CONFIG\" --out \"$dir\" \"${args[@]}\" --threads \"$THREADS\""
       " >> \"$LOGS/$name.log\" 2>&1\n"
    << "echo finished > \"$dir/.sweep_done\"\n"
    << "echo \"hourglass sweep: $name: finished\"\n";
  return o.str();
}

void submit_slurm(const SlurmSettings& s, bool fill_finished) {
  const std::string file = fs::absolute(s.file).string();
  if (!on_path("sbatch"))
    throw Error(fmt::format("sweep: --submit: sbatch is not on PATH (no Slurm on this machine?); the script is "
                            "written: submit it where Slurm runs with: fill=$(sbatch --parsable --array=0 {0}) && "
                            "sbatch --dependency=afterok:${{fill%%;*}} {0}",
                            file));
  std::string after;
  if (!fill_finished) {
    const std::string fill = sbatch("--array=0", file);
    fmt::print("submitted the fill: job {}\n", fill);
    after = "--dependency=afterok:" + fill;
  }
  const std::string outlets = sbatch(after, file);
  fmt::print("submitted the outlets: job array {}\n", outlets);
}

}  // namespace hourglass::cli
