#pragma once
// The files of a run's output directory (the analysis depends on this layout):
//   config.toml, run_id, run_info.json, run.log, discharge.csv, snapshots/snap_<12-digit step>.h5,
//   snapshots.xdmf, checkpoint.h5, .lock; with output.vtk also particles.pvd, contacts.pvd,
//   vtk/*.vtp and walls.vtp (written with the first snapshot)
// Every file is written to a temporary name and renamed, except discharge.csv and run.log, which
// are appended line by line and flushed, so a crash loses at most the line or snapshot being
// written. One process at a time works in a directory: lock() holds an flock on DIR/.lock.
#include <cstdint>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "hourglass/core/snapshot.hpp"
#include "hourglass/dem/simulation.hpp"

namespace hourglass::dem {

// What run_info.json says about the invocation besides the run itself.
struct RunProvenance {
  std::string command_line;
  std::string host;
  std::string started_at;           // local time, ISO 8601
  int threads = 1;
  double wall_time = 0.0;           // [s] of this invocation so far
  double wall_time_before = 0.0;    // [s] of the run's earlier invocations (from the checkpoint)
  std::string status = "running";   // running | finished | stopped | failed
  std::string error;                // why it failed
  std::int64_t resumed_from_step = -1;
};

class RunDirectory {
 public:
  // Checks the name; does not touch the file system.
  explicit RunDirectory(std::string dir);
  ~RunDirectory();
  RunDirectory(const RunDirectory&) = delete;
  RunDirectory& operator=(const RunDirectory&) = delete;

  const std::string& path() const { return dir_; }
  std::string checkpoint_path() const { return dir_ + "/checkpoint.h5"; }
  bool holds_run() const;
  // The id in DIR/run_id; empty when the directory has none. Throws IoError on a malformed one.
  std::string run_id() const;

  // Creates DIR and takes the lock on DIR/.lock (IoError naming the holder's pid when another
  // process has it), held until destruction. With `only_if_present`, a probe that changes
  // nothing: throws the same error when DIR/.lock exists and is held. Idempotent.
  void lock(bool only_if_present = false);
  // Temporary files left by a process killed while writing (the lock says none is writing now).
  void remove_stale_temporaries() const;

  // A new run in DIR (fresh or --overwrite): the old checkpoint goes first, so that no stale
  // state can be resumed whatever happens next, then the new run id is written, then the old
  // snapshots go and config.toml is written.
  void prepare(const std::string& config_text, const std::string& run_id);
  // A directory made before run ids, continued: it gets one.
  void write_run_id(const std::string& run_id) const;
  void write_run_info(const SiloSimulation& sim, const RunProvenance& prov) const;
  // DIR/run.log: truncated for a new run, appended to on resume. log_line() writes one line.
  void open_log(bool append);
  void log_line(const std::string& line);
  // Fresh: truncates and writes the header. Resume: keeps the rows up to `step`.
  void open_discharge_log(bool resume, std::int64_t step);
  void append(const DischargeRecord& rec);
  void write_snapshot(const Snapshot& snap, const SiloSimulation& sim);
  void write_checkpoint(const SiloSimulation& sim, const std::function<void(ArchiveWriter&)>& extra = {}) const;

 private:
  std::string dir_;
  int lock_fd_ = -1;
  std::ofstream log_, run_log_;
  std::vector<std::string> snapshots_;
  bool walls_written_ = false;
};

// Writes `text` to `path` through a temporary file and a rename; the temporary is removed when
// the write fails.
void write_file_atomically(const std::string& path, const std::string& text);

// A JSON number: the shortest digits that read back as the same double, or null when not finite (JSON has no inf or nan).
std::string json_number(double v);
// A JSON string literal with the escapes JSON requires.
std::string json_string(const std::string& s);

}  // namespace hourglass::dem
