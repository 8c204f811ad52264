// `hourglass sweep` on a cluster: runs behind an MPI launcher (--ranks, --launcher) and the Slurm
// job array (--slurm, --submit). The array's tasks are run here by bash with a fake
// SLURM_ARRAY_TASK_ID; sbatch and mpirun are stand-ins that record their arguments.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "apps_test_util.hpp"

namespace fs = std::filesystem;
using appstest::read_text;
using appstest::shell;
using appstest::write_text;

namespace {

// The micro silo of test_sweep_analyze.cpp: 1500 grains, about 2 s per run.
const std::string kMicro =
    " --set particles.count=1500 --set silo.radius=0.25 --set silo.height=0.6"
    " --set run.discharge_time=0.15 --set output.snapshot_interval=0.00998 --set output.snapshot_start=0.03"
    " --set fill.settle_max_time=0.5 --set fill.settle_min_time=0.1";

const std::string kTiny = std::string(HOURGLASS_SOURCE_DIR) + "/examples/tiny.toml";

std::string sweep(const fs::path& out, const std::string& rest) {
  return std::string(HOURGLASS_BINARY) + " sweep " + kTiny + " --out " + out.string() + " " + rest;
}

fs::path scratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("hourglass_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

// Runs task `task` of the array script, as Slurm would start it on a node.
appstest::Result task(const fs::path& script, const std::string& task_id) {
  return shell("SLURM_ARRAY_TASK_ID=" + task_id + " bash " + script.string());
}

std::string last_line(const std::string& text) {
  std::string t = text;
  while (!t.empty() && t.back() == '\n') t.pop_back();
  return t.substr(t.rfind('\n') + 1);
}

bool has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

}  // namespace

TEST(SweepSlurm, ScriptForThreeRadiiHasTheArrayTheTasksAndTheResumeLogic) {
  const fs::path dir = scratch("slurm_script");
  const fs::path script = dir / "sweep.sbatch", out = dir / "sweep";
  // A launcher that prints instead of running: the task's command line lands in logs/<run>.log.
  const auto made = shell(sweep(out, "--radii-rp 4,5,6 --slurm " + script.string() +
                                         " --ranks 4 --threads 2 --time 02:00:00 --partition short --jobs 2"
                                         " --launcher 'echo LAUNCH -n {ranks} -c {threads}'" + kMicro));
  ASSERT_EQ(made.status, 0) << made.output;
  const std::string text = read_text(script);
  EXPECT_TRUE(has(text, "#SBATCH --array=1-3%2\n")) << text;
  EXPECT_TRUE(has(text, "#SBATCH --ntasks=4\n#SBATCH --cpus-per-task=2\n")) << text;
  EXPECT_TRUE(has(text, "#SBATCH --time=02:00:00\n#SBATCH --partition=short\n")) << text;
  EXPECT_TRUE(has(text, "#SBATCH --output=" + (out / "logs").string() + "/slurm-%A_%a.log\n")) << text;
  EXPECT_TRUE(fs::exists(out / "sweep.json"));  // analyze reads the plan when the array is done

  // One case per task: 0 the fill, then the outlets in order, each radius its r_p multiple.
  const std::regex entry(R"(\n  (\d+)\) name=(\w+); dir='([^']*)'\n     fresh=\(([^)]*)\)\n     resume=\(([^)]*)\) ;;)");
  std::vector<std::smatch> tasks;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), entry); it != std::sregex_iterator(); ++it)
    tasks.push_back(*it);
  ASSERT_EQ(tasks.size(), 4u) << text;
  const char* names[] = {"fill", "R04", "R05", "R06"};
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(tasks[i][1].str(), std::to_string(i));
    EXPECT_EQ(tasks[i][2].str(), names[i]);
    EXPECT_EQ(tasks[i][3].str(), (out / names[i]).string());
    const std::string fresh = tasks[i][4], resume = tasks[i][5];
    if (i == 0) {
      EXPECT_TRUE(has(fresh, "'run.discharge_time=0'")) << fresh;
      EXPECT_FALSE(has(fresh, "initial.state")) << fresh;
      EXPECT_EQ(fresh, resume);
      continue;
    }
    const double rp = 0.015625;  // tiny.toml's particles.radius
    EXPECT_TRUE(has(fresh, "'outlet.radius=")) << fresh;
    const std::smatch& m = tasks[i];
    std::smatch r;
    ASSERT_TRUE(std::regex_search(m[4].first, m[4].second, r, std::regex(R"('outlet.radius=([0-9.e-]+)')")));
    EXPECT_DOUBLE_EQ(std::stod(r[1]), static_cast<double>(i + 3) * rp) << fresh;
    EXPECT_TRUE(has(fresh, "'initial.state=" + (out / "fill/checkpoint.h5").string() + "'")) << fresh;
    EXPECT_FALSE(has(resume, "initial.state")) << resume;
    EXPECT_TRUE(has(resume, r[0].str())) << resume;
  }

  const fs::path log = out / "logs" / "R05.log";
  // An outlet before the fill finished: refused.
  auto r = task(script, "2");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_TRUE(has(r.output, "the fill (task 0) has not finished")) << r.output;
  EXPECT_FALSE(fs::exists(log));
  fs::create_directories(out / "fill");
  write_text(out / "fill" / ".sweep_done", "finished\n");
  // A fresh start: the launcher's words, the executable, the run from the fill's checkpoint.
  r = task(script, "2");
  ASSERT_EQ(r.status, 0) << r.output;
  std::string line = last_line(read_text(log));
  const std::string launched =
      std::string("LAUNCH -n 4 -c 2 ") + HOURGLASS_BINARY + " run " + kTiny + " --out " + (out / "R05").string() + " --set ";
  EXPECT_EQ(line.rfind(launched, 0), 0u) << line;
  EXPECT_TRUE(has(line, "--set initial.state=" + (out / "fill/checkpoint.h5").string() + " --threads 2")) << line;
  EXPECT_FALSE(has(line, "--resume")) << line;
  EXPECT_TRUE(fs::exists(out / "R05" / ".sweep_done"));
  // Finished: skipped, nothing launched.
  const std::string before = read_text(log);
  r = task(script, "2");
  EXPECT_EQ(r.status, 0);
  EXPECT_TRUE(has(r.output, "R05: already done")) << r.output;
  EXPECT_EQ(read_text(log), before);
  // A checkpoint: continued from it, without initial.state.
  fs::remove(out / "R05" / ".sweep_done");
  write_text(out / "R05" / "checkpoint.h5", "");
  r = task(script, "2");
  ASSERT_EQ(r.status, 0) << r.output;
  line = last_line(read_text(log));
  EXPECT_TRUE(has(line, "--resume " + (out / "R05/checkpoint.h5").string() + " --threads 2")) << line;
  EXPECT_FALSE(has(line, "initial.state")) << line;
  // A run that died before its first checkpoint: started again over its directory.
  fs::create_directories(out / "R06");
  write_text(out / "R06" / "run_info.json", "{}");
  r = task(script, "3");
  ASSERT_EQ(r.status, 0) << r.output;
  line = last_line(read_text(out / "logs" / "R06.log"));
  EXPECT_TRUE(has(line, "initial.state=")) << line;
  EXPECT_TRUE(has(line, " --overwrite --threads 2")) << line;
  // Outside the array, or a task it does not have: a clear error.
  r = task(script, "7");
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(has(r.output, "no task 7 (0 = fill, 1-3 = outlets)")) << r.output;
  r = shell("env -u SLURM_ARRAY_TASK_ID bash " + script.string());
  EXPECT_NE(r.status, 0);
  EXPECT_TRUE(has(r.output, "not a Slurm array task")) << r.output;
  fs::remove_all(dir);
}

TEST(SweepSlurm, TasksRunATinyDeck) {
  const fs::path dir = scratch("slurm_run");
  const fs::path script = dir / "sweep.sbatch", out = dir / "sweep";
  const auto made = shell(sweep(out, "--radii-rp 4,5 --threads 1 --launcher '' --slurm " + script.string() + kMicro));
  ASSERT_EQ(made.status, 0) << made.output;
  auto r = task(script, "0");
  ASSERT_EQ(r.status, 0) << r.output << read_text(out / "logs" / "fill.log");
  EXPECT_TRUE(fs::exists(out / "fill" / "checkpoint.h5"));
  r = task(script, "1");
  ASSERT_EQ(r.status, 0) << r.output << read_text(out / "logs" / "R04.log");
  EXPECT_TRUE(fs::exists(out / "R04" / ".sweep_done"));
  // The outlet run started from the fill, with its own outlet radius (4 r_p).
  EXPECT_TRUE(has(read_text(out / "R04" / "config.toml"), "0.0625")) << read_text(out / "R04" / "config.toml");
  const std::string csv = read_text(out / "R04" / "discharge.csv");
  EXPECT_GT(std::count(csv.begin(), csv.end(), '\n'), 3) << csv;
  // The local sweep over the same directory takes the array's finished runs as its own.
  r = shell(sweep(out, "--radii-rp 4 --threads 1" + kMicro));
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(has(r.output, "R04: already done")) << r.output;
  fs::remove_all(dir);
}

TEST(SweepSlurm, SubmitRunsSbatchForTheFillThenTheOutletsAndSaysWhenThereIsNone) {
  const fs::path dir = scratch("slurm_submit");
  const fs::path script = dir / "sweep.sbatch", out = dir / "sweep", bin = dir / "bin", calls = dir / "calls";
  const std::string command = sweep(out, "--radii-rp 4,5,6 --slurm " + script.string() + " --submit" + kMicro);
  // No sbatch: the script is written and the error says how to submit it.
  auto r = shell("PATH=" + (dir / "empty").string() + " " + command);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_TRUE(has(r.output, "sbatch is not on PATH")) << r.output;
  EXPECT_TRUE(has(r.output, "sbatch --parsable --array=0 " + script.string())) << r.output;
  EXPECT_TRUE(fs::exists(script));
  // A stand-in sbatch: records its arguments, answers job ids 101 and 102.
  fs::create_directories(bin);
  write_text(bin / "sbatch", "#!/bin/sh\necho \"$*\" >> " + calls.string() + "\nn=$(wc -l < " + calls.string() +
                                 ")\necho \"$((100 + n));cluster\"\n");
  fs::permissions(bin / "sbatch", fs::perms::owner_all);
  r = shell("PATH=" + bin.string() + ":/usr/bin:/bin " + command);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(read_text(calls), "--parsable --array=0 " + script.string() + "\n--parsable --dependency=afterok:101 " +
                                  script.string() + "\n");
  EXPECT_TRUE(has(r.output, "submitted the fill: job 101")) << r.output;
  EXPECT_TRUE(has(r.output, "submitted the outlets: job array 102")) << r.output;
  // The fill already done: the outlets alone, without a dependency.
  fs::remove(calls);
  fs::create_directories(out / "fill");
  write_text(out / "fill" / ".sweep_done", "finished\n");
  r = shell("PATH=" + bin.string() + ":/usr/bin:/bin " + command);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(read_text(calls), "--parsable " + script.string() + "\n");
  // A failing sbatch is an error with its message.
  write_text(bin / "sbatch", "#!/bin/sh\necho 'sbatch: error: invalid partition' >&2\nexit 1\n");
  r = shell("PATH=" + bin.string() + ":/usr/bin:/bin " + command);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_TRUE(has(r.output, "invalid partition")) << r.output;
  fs::remove_all(dir);
}

TEST(SweepLauncher, RunsGoThroughTheLauncherAndOneRankWithoutOneRunsAsBefore) {
  const fs::path dir = scratch("launcher");
  const fs::path out = dir / "sweep";
  // One rank, no launcher: `hourglass run` itself, as before --ranks existed.
  auto r = shell(sweep(out, "--radii-rp 4 --threads 1 --ranks 1 --launcher ''" + kMicro));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(has(r.output, "fill: hourglass run ")) << r.output;
  EXPECT_TRUE(has(r.output, "R04: hourglass run ")) << r.output;
  EXPECT_TRUE(fs::exists(out / "R04" / ".sweep_done"));
  // A launcher template: its words before the executable, placeholders replaced; env runs the rest.
  r = shell(sweep(out, "--radii-rp 4,5 --threads 1 --ranks 2 --launcher 'env HG_RANKS={ranks} HG_THREADS={threads}'" +
                           kMicro));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(has(r.output, "R04: already done")) << r.output;
  EXPECT_TRUE(has(r.output, "R05: env HG_RANKS=2 HG_THREADS=1 hourglass run ")) << r.output;
  EXPECT_TRUE(fs::exists(out / "R05" / ".sweep_done"));
  fs::remove_all(dir);
}

TEST(SweepLauncher, DefaultIsMpirunOversubscribedWhenRanksTimesThreadsExceedTheCores) {
  const fs::path dir = scratch("mpirun");
  const fs::path bin = dir / "bin", calls = dir / "calls";
  fs::create_directories(bin);
  // A stand-in mpirun: records its arguments and fails, so the sweep stops at the fill.
  write_text(bin / "mpirun", "#!/bin/sh\necho \"$*\" >> " + calls.string() + "\nexit 1\n");
  fs::permissions(bin / "mpirun", fs::perms::owner_all);
  const int cores = static_cast<int>(std::thread::hardware_concurrency());
  const int threads = 2, ranks = cores;  // ranks x threads > cores
  auto r = shell("PATH=" + bin.string() + ":/usr/bin:/bin " +
                 sweep(dir / "sweep", "--radii-rp 4 --ranks " + std::to_string(ranks) + " --threads 2" + kMicro));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_TRUE(has(r.output, "the fill run failed")) << r.output;
  const std::string expected = "-np " + std::to_string(ranks) + " --bind-to none --oversubscribe " + HOURGLASS_BINARY +
                               " run " + kTiny + " --out " + (dir / "sweep/fill").string() + " --set ";
  EXPECT_EQ(read_text(calls).rfind(expected, 0), 0u) << read_text(calls);
  EXPECT_TRUE(has(read_text(calls), " --threads " + std::to_string(threads) + "\n")) << read_text(calls);
  // One thread per rank within the cores: plain mpirun -np N.
  fs::remove(calls);
  r = shell("PATH=" + bin.string() + ":/usr/bin:/bin " + sweep(dir / "sweep", "--radii-rp 4 --ranks 1 --threads 1 --launcher 'mpirun -np {ranks}'" + kMicro));
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(read_text(calls).rfind(std::string("-np 1 ") + HOURGLASS_BINARY + " run ", 0), 0u) << read_text(calls);
  fs::remove_all(dir);
}

TEST(SweepLauncher, BadClusterOptions) {
  const fs::path dir = scratch("cluster_bad");
  const auto bad = [&](const std::string& rest, const std::string& message) {
    const auto r = shell(sweep(dir / "never", "--radii-rp 4 " + rest));
    EXPECT_EQ(r.status, 2) << rest << ": " << r.output;
    EXPECT_TRUE(has(r.output, message)) << rest << ": " << r.output;
    EXPECT_FALSE(fs::exists(dir / "never")) << rest;
  };
  bad("--submit", "go with --slurm FILE");
  bad("--time 1:00:00", "go with --slurm FILE");
  bad("--slurm " + (dir / "s.sh").string() + " --time soon", "expected a Slurm time");
  bad("--slurm " + (dir / "s.sh").string() + " --partition 'a b'", "expected a partition name");
  bad("--slurm " + (dir / "s.sh").string() + " --analyze", "hourglass analyze DIR");
  bad("--ranks 2 --launcher ''", "--ranks 2 needs a launcher");
  bad("--launcher 'mpirun -np {nodes}'", "unknown placeholder '{nodes}'");
  fs::remove_all(dir);
}
