// `hourglass run` end to end: SIGINT writes a checkpoint and exits 130; --resume continues it, and
// the continued run's discharge log and last snapshot equal those of an uninterrupted run.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "hourglass/io/snapshot_file.hpp"

#include "apps_test_util.hpp"

namespace fs = std::filesystem;

namespace {

using appstest::spawn;
using appstest::wait_status;
using appstest::read_text;

std::vector<std::string> small_run_args(const fs::path& out) {
  return {HOURGLASS_BINARY, "run", std::string(HOURGLASS_SOURCE_DIR) + "/examples/tiny.toml", "--out", out.string(),
          "--threads", "1", "--set", "particles.count=700", "--set", "silo.radius=0.15625", "--set",
          "silo.height=1.0", "--set", "outlet.radius=0.078125", "--set", "fill.settle_min_time=0.12", "--set",
          "fill.settle_max_time=0.12", "--set", "run.discharge_time=0.6", "--set", "output.snapshot_interval=0.05",
          "--set", "output.checkpoint_interval=0.1"};
}

}  // namespace

TEST(RunResume, InterruptedAndResumedRunEqualsUninterrupted) {
  const fs::path scratch = fs::temp_directory_path() / ("hourglass_run_resume_" + std::to_string(::getpid()));
  fs::remove_all(scratch);
  const fs::path full = scratch / "full", cut = scratch / "cut";
  ASSERT_EQ(wait_status(spawn(small_run_args(full))), 0);

  // Interrupt once the discharge has started (a snapshot exists), then resume.
  const pid_t pid = spawn(small_run_args(cut));
  bool signalled = false;
  for (int k = 0; k < 6000 && !signalled; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    std::error_code ec;
    if (fs::exists(cut / "snapshots", ec) && !fs::is_empty(cut / "snapshots", ec)) {
      kill(pid, SIGINT);
      signalled = true;
    }
  }
  const int status = wait_status(pid);
  ASSERT_TRUE(signalled);
  // The signal lands after the first snapshot, thousands of steps before the end of the discharge
  // (the stop flag is polled every 2000 steps), so a clean exit here means SIGINT was ignored.
  ASSERT_EQ(status, 130);
  ASSERT_TRUE(fs::exists(cut / "checkpoint.h5"));
  const std::string partial = read_text(cut / "discharge.csv");
  EXPECT_LT(partial.size(), read_text(full / "discharge.csv").size());

  std::vector<std::string> resume = small_run_args(cut);
  resume.push_back("--resume");
  resume.push_back((cut / "checkpoint.h5").string());
  ASSERT_EQ(wait_status(spawn(resume)), 0);

  EXPECT_EQ(read_text(cut / "discharge.csv"), read_text(full / "discharge.csv"));
  const auto files_full = hourglass::list_snapshot_files(full.string());
  const auto files_cut = hourglass::list_snapshot_files(cut.string());
  ASSERT_EQ(files_full.size(), files_cut.size());
  ASSERT_GE(files_full.size(), 10u);
  const hourglass::Snapshot a = hourglass::read_snapshot_file(files_full.back());
  const hourglass::Snapshot b = hourglass::read_snapshot_file(files_cut.back());
  EXPECT_EQ(a.step, b.step);
  EXPECT_EQ(a.position, b.position);
  EXPECT_EQ(a.velocity, b.velocity);
  EXPECT_EQ(a.pair_contacts.force, b.pair_contacts.force);
  EXPECT_EQ(a.wall_contacts.force, b.wall_contacts.force);
  EXPECT_GT(a.pair_contacts.size(), 100u);
  fs::remove_all(scratch);
}

// A run started from another run's state records initial.state in DIR/config.toml, the deck that
// --resume asks for: the resume passes over the key (with a note) and continues the run itself.
TEST(RunResume, ARunStartedFromAStateResumesWithItsRecordedDeck) {
  const fs::path scratch = fs::temp_directory_path() / ("hourglass_resume_from_state_" + std::to_string(::getpid()));
  fs::remove_all(scratch);
  const fs::path fill = scratch / "fill", run = scratch / "run";
  std::vector<std::string> fill_args = small_run_args(fill);
  fill_args.insert(fill_args.end(), {"--set", "run.discharge_time=0"});
  ASSERT_EQ(wait_status(spawn(fill_args)), 0);
  const std::string deck = std::string(HOURGLASS_SOURCE_DIR) + "/examples/tiny.toml";
  const std::string common = " --threads 1 --set particles.count=700 --set silo.radius=0.15625 --set silo.height=1.0"
                             " --set outlet.radius=0.078125 --set fill.settle_min_time=0 --set output.snapshot_interval=0"
                             " --set output.checkpoint_interval=0";
  const appstest::Result first =
      appstest::shell(std::string(HOURGLASS_BINARY) + " run " + deck + " --out " + run.string() + common +
                      " --set run.discharge_time=0.05 --set initial.state='\"" + (fill / "checkpoint.h5").string() + "\"'");
  ASSERT_EQ(first.status, 0) << first.output;
  const std::string rows_before = read_text(run / "discharge.csv");
  // Continue it for longer, from its own recorded deck (which names the fill's state).
  const appstest::Result more = appstest::shell(std::string(HOURGLASS_BINARY) + " run " + (run / "config.toml").string() +
                                                " --out " + run.string() + " --threads 1 --resume " +
                                                (run / "checkpoint.h5").string() +
                                                " --allow-changed run.discharge_time --set run.discharge_time=0.1");
  ASSERT_EQ(more.status, 0) << more.output;
  EXPECT_NE(more.output.find("initial.state"), std::string::npos) << more.output;
  EXPECT_NE(more.output.find("not read on --resume"), std::string::npos) << more.output;
  const std::string rows_after = read_text(run / "discharge.csv");
  EXPECT_GT(rows_after.size(), rows_before.size());
  EXPECT_EQ(rows_after.substr(0, rows_before.size() / 2), rows_before.substr(0, rows_before.size() / 2));
  fs::remove_all(scratch);
}
