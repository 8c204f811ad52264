// `hourglass sweep`, `analyze` and `figures` driven as a user would, on a micro silo (1500 grains,
// outlets of 4 and 5 r_p, 0.15 s of discharge): seconds per run.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <thread>

#include "hourglass/analysis/flow_rate.hpp"
#include "hourglass/analysis/json.hpp"

namespace fs = std::filesystem;
using hourglass::analysis::Json;

namespace {

const std::string kMicro =
    " --threads 1 --set particles.count=1500 --set silo.radius=0.25 --set silo.height=0.6"
    " --set run.discharge_time=0.15 --set output.snapshot_interval=0.00998 --set output.snapshot_start=0.03"
    " --set fill.settle_max_time=0.5 --set fill.settle_min_time=0.1";

std::string sweep_command(const fs::path& out) {
  return std::string(HOURGLASS_BINARY) + " sweep " + HOURGLASS_SOURCE_DIR + "/examples/tiny.toml --out " +
         out.string() + " --radii-rp 4,5" + kMicro;
}

struct Result {
  int status;
  std::string output;
};

Result run(const std::string& command) {
  const std::string full = command + " 2>&1";
  FILE* pipe = popen(full.c_str(), "r");
  std::string out;
  char buf[4096];
  while (pipe && fgets(buf, sizeof buf, pipe)) out += buf;
  const int status = pipe ? pclose(pipe) : -1;
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

fs::path scratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("hourglass_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  return p;
}

}  // namespace

TEST(SweepCommand, RunsEveryRadiusResumesAfterInterruptAndSkipsFinishedRuns) {
  const fs::path dir = scratch("sweep");
  // Interrupt a first attempt part way (wherever it is: filling or running an outlet).
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    setpgid(0, 0);
    execl("/bin/sh", "sh", "-c", (sweep_command(dir) + " > /dev/null 2>&1").c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  // Wait until the first outlet's run is discharging (its log has rows), then interrupt it.
  const fs::path first_log = dir / "R04" / "discharge.csv";
  for (int k = 0; k < 600; ++k) {
    std::ifstream in(first_log);
    std::string line;
    int rows = 0;
    while (std::getline(in, line)) ++rows;
    if (rows >= 4) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  kill(-pid, SIGINT);  // the whole group, as Ctrl-C would
  int status = 0;
  waitpid(pid, &status, 0);

  const auto again = run(sweep_command(dir));
  ASSERT_EQ(again.status, 0) << again.output;
  // The interrupted run wrote a checkpoint on SIGINT and continues from it.
  EXPECT_NE(again.output.find("--resume"), std::string::npos) << again.output;
  for (const char* name : {"fill", "R04", "R05"}) {
    EXPECT_TRUE(fs::exists(dir / name / ".sweep_done")) << name;
    EXPECT_TRUE(fs::exists(dir / name / "checkpoint.h5")) << name;
  }
  // A resumed run's log continues without a gap or a repeated row (the parser insists on it).
  for (const char* name : {"R04", "R05"}) {
    const auto log = hourglass::analysis::read_discharge_log((dir / name / "discharge.csv").string());
    EXPECT_GT(log.discharged_mass.back(), 0.0) << name;
  }
  const Json plan = hourglass::analysis::read_json_file((dir / "sweep.json").string());
  EXPECT_EQ(plan.at("runs").items().size(), 2u);
  EXPECT_EQ(plan.at("runs").items()[0].at("directory").string(), "R04");

  // Everything done: a third call starts nothing.
  const auto third = run(sweep_command(dir));
  ASSERT_EQ(third.status, 0) << third.output;
  EXPECT_NE(third.output.find("fill: already done"), std::string::npos) << third.output;
  EXPECT_NE(third.output.find("R05: already done"), std::string::npos) << third.output;
  EXPECT_EQ(third.output.find("hourglass run"), std::string::npos) << third.output;

  // Another sweep's overrides into the same directory are refused.
  const auto other = run(sweep_command(dir) + " --set contact.mu=0.3");
  EXPECT_EQ(other.status, 2);
  EXPECT_NE(other.output.find("belongs to another sweep"), std::string::npos) << other.output;
  fs::remove_all(dir);
}

TEST(SweepCommand, BadArguments) {
  const std::string sweep = std::string(HOURGLASS_BINARY) + " sweep " + HOURGLASS_SOURCE_DIR + "/examples/tiny.toml";
  auto r = run(sweep + " --out /tmp/x_never");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("exactly one of --radii"), std::string::npos) << r.output;
  r = run(sweep + " --out /tmp/x_never --radii-rp 4 --set outlet.radius=0.1");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("conflicts"), std::string::npos) << r.output;
  r = run(std::string(HOURGLASS_BINARY) + " sweep /nonexistent.toml --out /tmp/x_never --radii-rp 4");
  EXPECT_EQ(r.status, 2);
  EXPECT_FALSE(fs::exists("/tmp/x_never"));
}

TEST(AnalyzeCommand, SweepToJsonAndFigures) {
  const fs::path dir = scratch("analyze");
  const auto sweep = run(sweep_command(dir));
  ASSERT_EQ(sweep.status, 0) << sweep.output;
  const std::string analyze_command = std::string(HOURGLASS_BINARY) + " analyze " + dir.string() + " --blocks 3 --threads 1 --quiet";
  const auto analyze = run(analyze_command);
  ASSERT_EQ(analyze.status, 0) << analyze.output;
  // Finished runs of a sweep: no warning about either of them, no nan anywhere.
  EXPECT_EQ(analyze.output.find("warning: R0"), std::string::npos) << analyze.output;
  EXPECT_EQ(analyze.output.find("nan"), std::string::npos) << analyze.output;
  {
    // Snapshots 0.00998 s apart and an acceleration step of 3.5 of them: no gamma, and it says why.
    const auto far = run(analyze_command + " --acceleration-dt 0.035 --out " + (dir / "far.json").string());
    ASSERT_EQ(far.status, 0) << far.output;
    EXPECT_NE(far.output.find("gamma = null ("), std::string::npos) << far.output;
    EXPECT_NE(far.output.find("warning: R04: gamma: no snapshot pair is 0.035 s apart"), std::string::npos) << far.output;
    EXPECT_EQ(far.output.find("nan"), std::string::npos) << far.output;
    const Json doc = hourglass::analysis::read_json_file((dir / "far.json").string());
    EXPECT_TRUE(doc.at("runs").items()[0].at("gamma").at("value").is_null());
    EXPECT_GE(doc.at("warnings").items().size(), 2u);
  }
  const Json doc = hourglass::analysis::read_json_file((dir / "analysis.json").string());
  ASSERT_EQ(doc.at("runs").items().size(), 2u);
  const double w4 = doc.at("runs").items()[0].at("flow_rate").at("value").number();
  const double w5 = doc.at("runs").items()[1].at("flow_rate").at("value").number();
  EXPECT_GT(w4, 0.0);
  EXPECT_GT(w5, w4);  // a wider outlet discharges faster
  const double phi = doc.at("bulk_density").at("solid_fraction").number();
  EXPECT_GT(phi, 0.5);
  EXPECT_LT(phi, 0.66);
  // Nothing recorded names the folder the sweep was made in: each path is relative to the folder of
  // the file that holds it (a copy of the sweep stays valid).
  EXPECT_EQ(doc.at("runs").items()[0].at("path").string(), "R04");
  const Json plan = hourglass::analysis::read_json_file((dir / "sweep.json").string());
  EXPECT_TRUE(fs::equivalent(dir / plan.at("config").string(), std::string(HOURGLASS_SOURCE_DIR) + "/examples/tiny.toml"))
      << plan.at("config").string();
  for (const fs::path& f : {dir / "analysis.json", dir / "sweep.json", dir / "R04" / "config.toml"}) {
    std::ifstream in(f);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_EQ(text.find(dir.string()), std::string::npos) << f;
  }
  EXPECT_NE(doc.at("runs").items()[0].at("config").string().find("state = \"../fill/checkpoint.h5\""),
            std::string::npos);
  for (const auto& run : doc.at("runs").items()) {
    EXPECT_EQ(run.at("n_snapshots").number(), 13.0);
    EXPECT_GT(run.at("acceleration").at("pairs").number(), 10.0);
    EXPECT_GT(run.at("outlet_velocity").at("measured").number(), 0.0);  // downwards at the outlet
  }
  // Not a run directory: a clear message.
  const auto bad = run(std::string(HOURGLASS_BINARY) + " analyze " + (dir / "logs").string());
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.output.find("holds no run directory"), std::string::npos) << bad.output;

  if (fs::exists("/usr/bin/python3") && std::system("/usr/bin/python3 -c 'import matplotlib' 2>/dev/null") == 0) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto fig = run(std::string(HOURGLASS_BINARY) + " figures " + dir.string());
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ASSERT_EQ(fig.status, 0) << fig.output;
    EXPECT_LT(seconds, 60.0);
    for (const char* f : {"fig1_velocity_solid_fraction.png", "fig2_pressure_maps.pdf", "fig3_axial_pressures.png",
                          "fig4_maxima_dome.png", "fig5_acceleration.png", "flow_rate_beverloo.png",
                          "outlet_velocity.png"})
      EXPECT_TRUE(fs::exists(dir / "figures" / f)) << f;
    EXPECT_TRUE(fs::exists(dir / "report.md"));
  }
  fs::remove_all(dir);
}
