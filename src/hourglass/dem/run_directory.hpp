#pragma once
// The files of a run's output directory (the analysis depends on this layout):
//   config.toml, run_info.json, discharge.csv, snapshots/snap_<12-digit step>.h5, snapshots.xdmf,
//   checkpoint.h5; with output.vtk also particles.pvd, contacts.pvd, vtk/*.vtp and walls.vtp
//   (written with the first snapshot)
// Every file is written to a temporary name and renamed, except discharge.csv, which is appended
// line by line and flushed, so a crash loses at most the line or snapshot being written.
#include <cstdint>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "hourglass/core/snapshot.hpp"
#include "hourglass/dem/simulation.hpp"

namespace hourglass::dem {

class RunDirectory {
 public:
  // Checks that `dir` can be created and written; does not touch existing files.
  explicit RunDirectory(std::string dir);

  const std::string& path() const { return dir_; }
  std::string checkpoint_path() const { return dir_ + "/checkpoint.h5"; }
  bool holds_run() const;

  // Creates dir and dir/snapshots, writes config.toml (fresh runs).
  void prepare(const std::string& config_text);
  void write_run_info(const SiloSimulation& sim, int threads) const;
  // Fresh: truncates and writes the header. Resume: keeps the rows up to `step`.
  void open_discharge_log(bool resume, std::int64_t step);
  void append(const DischargeRecord& rec);
  void write_snapshot(const Snapshot& snap, const SiloSimulation& sim);
  void write_checkpoint(const SiloSimulation& sim, const std::function<void(ArchiveWriter&)>& extra = {}) const;

 private:
  std::string dir_;
  std::ofstream log_;
  std::vector<std::string> snapshots_;
  bool walls_written_ = false;
};

// Writes `text` to `path` through a temporary file and a rename.
void write_file_atomically(const std::string& path, const std::string& text);

}  // namespace hourglass::dem
