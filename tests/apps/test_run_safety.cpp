// Issue 22, `hourglass run`: each finding reproduced on the 700-grain variant of examples/tiny.toml
// and what the command does now. Run identity (a checkpoint continues only its own run and
// config), --overwrite and kills, the directory lock, the watchdog, full disks, out of memory.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <functional>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "hourglass/io/archive.hpp"

#include "apps_test_util.hpp"

namespace fs = std::filesystem;

namespace {

using appstest::wait_status;
using appstest::read_text;

const std::string kSmall =
    " --threads 1 --set particles.count=700 --set silo.radius=0.15625 --set silo.height=1.0"
    " --set outlet.radius=0.078125 --set fill.settle_min_time=0.12 --set fill.settle_max_time=0.12";

std::string tiny() { return std::string(HOURGLASS_SOURCE_DIR) + "/examples/tiny.toml"; }

struct Result {
  int status;
  std::string err;
};

// `hourglass run ARGS` through the shell; `prefix` runs before it in the same shell (ulimit).
Result run_cli(const std::string& args, const fs::path& scratch, const std::string& prefix = "") {
  const fs::path err = scratch / "stderr.txt";
  const std::string cmd = prefix + std::string(HOURGLASS_BINARY) + " run " + args + " > /dev/null 2> " + err.string();
  const int raw = std::system(("bash -c '" + cmd + "'").c_str());
  return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, read_text(err)};
}

std::map<std::string, std::string> tree(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) out[e.path().string()] = read_text(e.path());
  return out;
}

std::vector<std::string> temporaries(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name.find(".tmp") != std::string::npos) out.push_back(name);
  }
  return out;
}

pid_t spawn(const std::string& args) {
  const pid_t pid = fork();
  if (pid == 0) {
    const int devnull = ::open("/dev/null", O_WRONLY);
    if (devnull >= 0) { dup2(devnull, 1); dup2(devnull, 2); }
    execl("/bin/sh", "sh", "-c", (std::string("exec ") + HOURGLASS_BINARY + " run " + args).c_str(), nullptr);
    _exit(127);
  }
  return pid;
}

// Polls until `ready()` or ~60 s.
bool wait_for(const std::function<bool()>& ready) {
  for (int k = 0; k < 6000; ++k) {
    if (ready()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

// Fails the test unless `text` is JSON without inf/nan (Python's parser, which accepts them
// unless told not to).
void expect_strict_json(const fs::path& path) {
  const std::string cmd = "/usr/bin/python3 -c \"import json,sys; json.loads(open(sys.argv[1]).read(), "
                          "parse_constant=lambda c: sys.exit('non-finite ' + c))\" " + path.string();
  EXPECT_EQ(std::system(cmd.c_str()), 0) << path << ":\n" << read_text(path);
}

struct Scratch {
  fs::path dir;
  explicit Scratch(const std::string& name)
      : dir(fs::temp_directory_path() / ("hourglass_run_safety_" + name + "_" + std::to_string(::getpid()))) {
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  ~Scratch() { fs::remove_all(dir); }
};

}  // namespace

// Finding 1: a checkpoint is resumed only into its own run directory, with its own config.
TEST(RunSafety, ResumeRefusesAnotherRunsCheckpointAndAChangedConfig) {
  Scratch s("identity");
  const fs::path a = s.dir / "a", b = s.dir / "b";
  const std::string base = tiny() + kSmall + " --set output.checkpoint_interval=0.1";
  ASSERT_EQ(run_cli(base + " --set run.discharge_time=0.2 --out " + a.string(), s.dir).status, 0);
  ASSERT_EQ(run_cli(base + " --set run.discharge_time=0.4 --set run.seed=2 --out " + b.string(), s.dir).status, 0);
  const auto b_before = tree(b);

  // A's checkpoint into B's finished directory, with A's config and with B's: refused, B intact.
  for (const std::string t : {"0.2 --set run.seed=1", "0.4 --set run.seed=2"}) {
    const Result r = run_cli(base + " --set run.discharge_time=" + t + " --out " + b.string() + " --resume " +
                                 (a / "checkpoint.h5").string(), s.dir);
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_NE(r.err.find("belongs to run " + read_text(a / "run_id").substr(0, 32)), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("holds run " + read_text(b / "run_id").substr(0, 32)), std::string::npos) << r.err;
    EXPECT_EQ(tree(b), b_before) << "a refused resume changed run B";
  }
  // Into a directory holding no run.
  Result r = run_cli(base + " --set run.discharge_time=0.2 --out " + (s.dir / "c").string() + " --resume " +
                         (a / "checkpoint.h5").string(), s.dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("holds no run"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("initial.state"), std::string::npos) << r.err;

  // A forgotten --set on resume: refused, naming the key and both values.
  const auto a_before = tree(a);
  const std::string resume_a = " --out " + a.string() + " --resume " + (a / "checkpoint.h5").string();
  r = run_cli(base + " --set run.discharge_time=0.2 --set outlet.radius=0.09375" + resume_a, s.dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("outlet.radius (checkpoint 0.078125, now 0.09375)"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("cannot change within a run"), std::string::npos) << r.err;
  r = run_cli(base + " --set run.discharge_time=0.3" + resume_a, s.dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("run.discharge_time (checkpoint 0.2, now 0.3)"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--allow-changed run.discharge_time"), std::string::npos) << r.err;
  r = run_cli(base + " --set run.discharge_time=0.3 --set outlet.radius=0.09 --allow-changed outlet.radius" + resume_a, s.dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--allow-changed outlet.radius: this key cannot change within a run"), std::string::npos) << r.err;
  EXPECT_EQ(tree(a), a_before) << "a refused resume changed run A";

  // The same config: the finished run has nothing to do, and says so.
  r = run_cli(base + " --set run.discharge_time=0.2" + resume_a, s.dir);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("already complete"), std::string::npos) << r.err;
  // A named change of a key that may change: the run goes on, and run_info.json records it.
  r = run_cli(base + " --set run.discharge_time=0.3 --allow-changed run.discharge_time" + resume_a, s.dir);
  EXPECT_EQ(r.status, 0) << r.err;
  const std::string info = read_text(a / "run_info.json");
  EXPECT_NE(info.find("\"key\": \"run.discharge_time\", \"before\": \"0.2\", \"after\": \"0.3\""), std::string::npos) << info;
  EXPECT_NE(info.find("\"resumed_from_step\": "), std::string::npos) << info;
  const std::string csv = read_text(a / "discharge.csv");
  EXPECT_NE(csv.find("\n0.42024,"), std::string::npos) << "the discharge did not continue to t_open + 0.3 s";
  expect_strict_json(a / "run_info.json");
}

// Finding 1, third point: --overwrite removes the old checkpoint first, so a run killed before
// its first checkpoint cannot be "resumed" from the replaced run's state.
TEST(RunSafety, AKilledOverwriteLeavesNoStaleStateToResume) {
  Scratch s("overwrite");
  const fs::path a = s.dir / "a";
  const std::string base = tiny() + kSmall + " --out " + a.string();
  ASSERT_EQ(run_cli(base + " --set run.discharge_time=0.1", s.dir).status, 0);
  const std::string old_id = read_text(a / "run_id");
  fs::copy_file(a / "checkpoint.h5", s.dir / "old_checkpoint.h5");
  const pid_t pid = spawn(base + " --set run.discharge_time=100 --overwrite");
  ASSERT_TRUE(wait_for([&] { return fs::exists(a / "run_id") && read_text(a / "run_id") != old_id; }));
  EXPECT_FALSE(fs::exists(a / "checkpoint.h5")) << "the old checkpoint outlived the new run id";
  kill(pid, SIGKILL);
  wait_status(pid);
  Result r = run_cli(base + " --set run.discharge_time=100 --resume " + (a / "checkpoint.h5").string(), s.dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("does not exist"), std::string::npos) << r.err;
  // The replaced run's checkpoint, put back by hand, belongs to another run.
  r = run_cli(base + " --set run.discharge_time=0.1 --resume " + (s.dir / "old_checkpoint.h5").string(), s.dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("belongs to run " + old_id.substr(0, 32)), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("done"), std::string::npos) << r.err;
}

// Item 8: a second run in a directory in use is refused; the first goes on undisturbed.
TEST(RunSafety, ASecondRunInTheSameDirectoryIsRefused) {
  Scratch s("lock");
  const fs::path a = s.dir / "a";
  const std::string base = tiny() + kSmall + " --out " + a.string();
  const pid_t first = spawn(base + " --set run.discharge_time=100");
  ASSERT_TRUE(wait_for([&] { return fs::exists(a / "discharge.csv") && read_text(a / "discharge.csv").size() > 200; }));
  for (const std::string& extra : std::vector<std::string>{" --overwrite", " --resume " + (a / "checkpoint.h5").string(), ""}) {
    const Result r = run_cli(base + " --set run.discharge_time=100" + extra, s.dir);
    EXPECT_EQ(r.status, 2) << extra;
    EXPECT_NE(r.err.find("is in use by another hourglass run (pid " + std::to_string(first) + ")"), std::string::npos)
        << extra << ": " << r.err;
  }
  const std::size_t rows = read_text(a / "discharge.csv").size();
  ASSERT_TRUE(wait_for([&] { return read_text(a / "discharge.csv").size() > rows; })) << "the first run stopped";
  kill(first, SIGINT);
  EXPECT_EQ(wait_status(first), 130);
  EXPECT_TRUE(fs::exists(a / "checkpoint.h5"));
  EXPECT_NE(read_text(a / "run_info.json").find("\"status\": \"stopped\""), std::string::npos);
}

// Finding 2: blow-ups stop with a clear error and exit status 4; the last good checkpoint stays.
TEST(RunSafety, TheWatchdogStopsBlowUpsAndKeepsTheLastGoodCheckpoint) {
  Scratch s("watchdog");
  struct Case {
    const char* what;
    std::string sets;
    std::vector<std::string> expected;
    int threads = 1;
  };
  const std::string soft = " --set outlet.radius=0 --set contact.kn=1e3 --set contact.kt=285.7 --set run.dt=2.38e-3";
  const std::vector<Case> cases = {
      {"soft contacts leak through the closed bottom", soft, {"passed through the closed bottom", "of zero size"}},
      {"soft contacts overlap", soft + " --set watchdog.max_overlap=0.2", {"overlap by", "watchdog.max_overlap = 0.2 d"}},
      {"re-insertion at -100 m/s", " --set reinsert.velocity=-100", {"watchdog stopped the run"}},
      {"re-insertion at -100 m/s throws grains out", " --set reinsert.velocity=-100 --set watchdog.max_overlap=0.99",
       {"left the silo", "reinsert.velocity = -100"}},
      // The exact sums' range check trips ~36 steps before the leak shows (on any thread count);
      // the run steps on until the watchdog names it.
      {"soft contacts leak through the closed bottom, 2 threads", soft,
       {"passed through the closed bottom", "of zero size", "before it, in DEM steps"}, 2},
      // With nothing to name it, the range check's own message, after the 1000 steps it waits.
      {"soft contacts, the watchdog's checks off", soft + " --set watchdog.enabled=false",
       {"the watchdog stopped the run: in DEM steps", "beyond the range of exact sums"}},
  };
  int k = 0;
  for (const auto& c : cases) {
    const fs::path dir = s.dir / ("case" + std::to_string(k++));
    std::string small = kSmall;
    small.replace(small.find("--threads 1"), 11, "--threads " + std::to_string(c.threads));
    const Result r = run_cli(tiny() + small + c.sets + " --set run.discharge_time=0.6 --set output.checkpoint_interval=0.1"
                             " --out " + dir.string(), s.dir);
    EXPECT_EQ(r.status, 4) << c.what << ": " << r.err;
    for (const auto& e : c.expected) EXPECT_NE(r.err.find(e), std::string::npos) << c.what << ": '" << e << "' not in " << r.err;
    const std::string log = read_text(dir / "run.log");
    EXPECT_NE(log.find("watchdog stopped the run"), std::string::npos) << c.what << ": run.log: " << log;
    EXPECT_NE(read_text(dir / "run_info.json").find("\"status\": \"failed\""), std::string::npos) << c.what;
    expect_strict_json(dir / "run_info.json");
    if (fs::exists(dir / "checkpoint.h5")) {
      // The kept checkpoint is an earlier, sane state: the one the message names.
      const hourglass::ArchiveReader ck((dir / "checkpoint.h5").string());
      const auto step = ck.scalar_int64("step");
      EXPECT_NE(r.err.find("step " + std::to_string(step) + ") is kept"), std::string::npos) << c.what << ": " << r.err;
      for (double z : ck.doubles("particle_z")) ASSERT_LE(z, 1.0 + 0.04) << c.what;
    } else {
      EXPECT_NE(r.err.find("no checkpoint was written"), std::string::npos) << c.what << ": " << r.err;
    }
    EXPECT_TRUE(temporaries(dir).empty()) << c.what;
  }
}

// Finding 3: a full disk during a checkpoint write is a clear error and a clean exit status 2 (it
// was a segfault in HDF5's shutdown); the previous checkpoint is kept and no temporary is left.
// The disk fills by RLIMIT_FSIZE (with SIGXFSZ ignored, writes past it fail with EFBIG).
TEST(RunSafety, AFullDiskDuringACheckpointIsACleanError) {
  Scratch s("disk");
  const fs::path a = s.dir / "a";
  const std::string base = tiny() + kSmall + " --out " + a.string();
  ASSERT_EQ(run_cli(base + " --set run.discharge_time=0.1", s.dir).status, 0);
  const std::string good = read_text(a / "checkpoint.h5");
  ASSERT_GT(good.size(), 150'000u);
  fs::create_directories(a / "snapshots");
  appstest::write_text(a / ".checkpoint.h5.tmp.99999.0", "left by a killed run");
  appstest::write_text(a / "run_info.json.tmp", "left by a killed run");
  const Result r = run_cli(base + " --set run.discharge_time=0.2 --allow-changed run.discharge_time --resume " +
                               (a / "checkpoint.h5").string(), s.dir, "trap \"\" XFSZ; ulimit -f 100; ");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("cannot write the checkpoint"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("File too large"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("the previous checkpoint"), std::string::npos) << r.err;
  EXPECT_EQ(read_text(a / "checkpoint.h5"), good);
  EXPECT_TRUE(temporaries(a).empty()) << temporaries(a).front();
  EXPECT_NE(read_text(a / "run.log").find("cannot write the checkpoint"), std::string::npos);
  expect_strict_json(a / "run_info.json");
}

// Item 8: running out of memory is said as such (it was "internal error: std::bad_alloc").
TEST(RunSafety, OutOfMemoryIsSaidAsSuch) {
  Scratch s("memory");
  const Result r = run_cli(tiny() + " --threads 1 --set particles.count=20000000 --set silo.radius=8 --set silo.height=10"
                           " --set outlet.radius=0.5 --out " + (s.dir / "a").string(), s.dir, "ulimit -v 400000; ");
  EXPECT_EQ(r.status, 3) << r.err;
  EXPECT_NE(r.err.find("hourglass: error: out of memory"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.err;
}

// Issue 23: run.log holds the progress and messages (no carriage returns), run_info.json the
// provenance; the ETA while settling is an estimate, not "?".
TEST(RunSafety, RunLogAndProvenance) {
  Scratch s("provenance");
  const fs::path a = s.dir / "a";
  const Result r = run_cli(tiny() + kSmall + " --set run.discharge_time=0.1 --out " + a.string(), s.dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string log = read_text(a / "run.log");
  EXPECT_EQ(log.find('\r'), std::string::npos);
  EXPECT_NE(log.find("hourglass run: started at "), std::string::npos) << log;
  EXPECT_NE(log.find("settling  ETA ~"), std::string::npos) << log;
  EXPECT_NE(log.find("(est.)"), std::string::npos) << log;
  EXPECT_EQ(log.find("ETA ?"), std::string::npos) << log;
  EXPECT_NE(log.find("hourglass run: done at t = "), std::string::npos) << log;
  // Every line of stderr is in the log.
  for (std::size_t at = 0, end; (end = r.err.find('\n', at)) != std::string::npos; at = end + 1)
    EXPECT_NE(log.find(r.err.substr(at, end - at)), std::string::npos) << r.err.substr(at, end - at);
  const std::string info = read_text(a / "run_info.json");
  expect_strict_json(a / "run_info.json");
  EXPECT_NE(info.find("\"version\": \"" + std::string(HOURGLASS_VERSION) + "\""), std::string::npos) << info;
  EXPECT_NE(info.find("\"git_commit\": \""), std::string::npos) << info;
  EXPECT_NE(info.find("--out " + a.string()), std::string::npos) << info;
  EXPECT_NE(info.find("\"host\": \""), std::string::npos) << info;
  EXPECT_NE(info.find("\"threads\": 1,"), std::string::npos) << info;
  EXPECT_NE(info.find("\"status\": \"finished\""), std::string::npos) << info;
  EXPECT_NE(info.find("\"run_id\": \"" + read_text(a / "run_id").substr(0, 32) + "\""), std::string::npos) << info;
  const auto wall = info.find("\"wall_time\": ");
  ASSERT_NE(wall, std::string::npos);
  EXPECT_GT(std::stod(info.substr(wall + 13)), 0.0);
}

// A checkpoint written before run ids (as in run directories made by earlier versions) is
// resumed after a check of the config it holds; the directory then gets a run id.
TEST(RunSafety, ACheckpointFromBeforeRunIdsIsResumedAfterAConfigCheck) {
  Scratch s("legacy");
  const fs::path a = s.dir / "a";
  const std::string base = tiny() + kSmall + " --out " + a.string();
  ASSERT_EQ(run_cli(base + " --set run.discharge_time=0.1", s.dir).status, 0);
  // What an earlier version wrote: no identity datasets, no DIR/run_id.
  const std::string strip =
      "/usr/bin/python3 -c \"import h5py,sys; f = h5py.File(sys.argv[1], 'r+'); "
      "[f.__delitem__(k) for k in ('run_id', 'run_directory', 'config_effective', 'config_hash', 'config_changes', "
      "'wall_time', 'watchdog_energy_reference')]\" " + (a / "checkpoint.h5").string();
  ASSERT_EQ(std::system(strip.c_str()), 0);
  fs::remove(a / "run_id");
  const std::string resume = " --resume " + (a / "checkpoint.h5").string();
  Result r = run_cli(base + " --set run.discharge_time=0.1 --set outlet.radius=0.09" + resume, s.dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("outlet.radius (checkpoint 0.078125, now 0.09)"), std::string::npos) << r.err;
  r = run_cli(base + " --set run.discharge_time=0.15 --allow-changed run.discharge_time" + resume, s.dir);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("predates run ids"), std::string::npos) << r.err;
  ASSERT_TRUE(fs::exists(a / "run_id"));
  const hourglass::ArchiveReader ck((a / "checkpoint.h5").string());
  EXPECT_EQ(ck.string("run_id") + "\n", read_text(a / "run_id"));
}
