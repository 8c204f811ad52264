#pragma once
// In-situ sampling during `hourglass run`: the time-averaged CG fields of a [cg] section and the
// axis acceleration statistics of an [acceleration] section, accumulated from the engine's own
// snapshots at the snapshot times (output.snapshot_interval, snapshot_start), so that a run need
// not store its snapshots for `hourglass cg` or `hourglass analyze`. Keys: docs/config_run.md
// ("In-situ sampling"); files: docs/file_formats.md.
//
//   [cg]            the keys of an `hourglass cg` deck (cg/config.hpp) without [input]:
//                   [cg.kernel], [cg.grid], [cg.fields], [cg.statistics], cg.threads, and
//                   [cg.output] path / profile_csv (relative to the run directory), cg.enabled
//   [acceleration]  enabled, dt [s], bin_width [m], height [m], blocks [1]
//
// Outputs, in the run directory:
//   <cg.output.path> (cg.h5)      what `hourglass cg` writes over the run's snapshots with the
//                                 same keys (the same numbers, to the last bit)
//   insitu/cg_block_<k>.h5        the fields of each of the blocks `hourglass analyze` uses
//   insitu/acceleration.h5        per-bin sums of a and a^2 and counts, in total and per block
//   insitu/insitu.json            the manifest: counts, blocks, files, cost
// The sampling's state goes into the run's checkpoint (save()), so a resumed run gives the
// outputs of the uninterrupted one.
#include <cstddef>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "hourglass/analysis/acceleration.hpp"
#include "hourglass/cg/fieldset.hpp"
#include "hourglass/cg/settings.hpp"
#include "hourglass/core/snapshot.hpp"

namespace hourglass {
class ConfigFile;
class ArchiveWriter;
}  // namespace hourglass

namespace hourglass::analysis {

struct InSituConfig {
  bool cg = false;
  cg::Settings settings;           // block_size is set from the planned snapshot count
  std::size_t blocks = 10;         // cg.statistics.blocks
  bool block_size_given = false;   // cg.statistics.block_size given instead
  std::string output = "cg.h5", profile_csv;
  bool acceleration = false;
  static constexpr double kDefault = std::numeric_limits<double>::quiet_NaN();
  double acceleration_dt = kDefault;   // [s]; NaN: t_d / 8, t_d = sqrt(2 d / g)
  double bin_width = kDefault;         // [m]; NaN: 2 r_p
  double height = kDefault;            // [m]; NaN: 6 R
  std::size_t acceleration_blocks = 0;  // 0: the CG blocks, or 8 without [cg]
  bool any() const { return cg || acceleration; }
  bool needs_contacts() const { return cg && settings.fields.contact_stress; }
};

// Reads [cg] and [acceleration] of a run deck. Call it before the deck's other reader rejects
// unknown keys. Throws ConfigError naming the key.
InSituConfig read_insitu_config(const ConfigFile& file);

// What the run tells the sampling.
struct InSituRun {
  std::string directory;  // the run directory
  std::string deck;       // the run's config text (provenance in the field files)
  bool slab = false;
  double particle_radius = 0, gravity = 0, outlet = 0, dt = 0, snapshot_interval = 0;
  bool snapshot_files = true, snapshot_contacts = true;
  std::size_t planned = 0;  // snapshots of the whole discharge (SiloSimulation::snapshots_planned)
  int threads = 0;          // the run's threads: the CG's when cg.threads = 0
};

class InSitu {
 public:
  // Checks the keys against the run (ConfigError naming them); inactive without [cg] and
  // [acceleration].
  InSitu(InSituConfig config, InSituRun run);
  ~InSitu();
  InSitu(const InSitu&) = delete;
  InSitu& operator=(const InSitu&) = delete;

  bool active() const;
  // A fresh run: removes the insitu/ folder an earlier run in this directory left.
  void clear_outputs() const;
  void add(const Snapshot& snap);
  std::size_t samples() const;
  // Into the checkpoint being written / back from it. `sampling_started`: the checkpoint lies at
  // or after the first sampling time (then it must hold the sampling's state).
  void save(ArchiveWriter& w) const;
  void restore(const std::string& checkpoint, bool sampling_started);
  // Writes (again) every output of what was sampled so far; nothing before the first sample.
  void write_outputs();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// ---- reading the outputs back (`hourglass analyze`) ----

struct InSituOutputs {
  std::string directory;
  std::size_t snapshots = 0, planned = 0, blocks = 0;
  bool complete = false;  // every planned snapshot was sampled
  std::vector<std::size_t> block_snapshots;
  bool has_cg = false;
  std::vector<cg::FieldSet> cg_blocks;  // one per block
  bool has_acceleration = false;
  AxialBinning binning;
  double acceleration_dt = 0.0;
  AxialAccelerationAccumulator::Sums acceleration;  // all pairs
  std::vector<AxialAccelerationAccumulator::Sums> acceleration_blocks;
};

bool has_insitu_outputs(const std::string& run_directory);
// Throws IoError naming the file at fault.
InSituOutputs read_insitu_outputs(const std::string& run_directory);

}  // namespace hourglass::analysis
