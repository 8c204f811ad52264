#pragma once
// A whole `hourglass cg CONFIG` run: where the snapshots come from, which of them, the settings,
// and where the fields go. Also usable from Python or tests without the command line.
//
// [input]    format = "hourglass" (a run directory or its snapshots/ folder) | "liggghts"
//            (dump custom atoms + optional pair/gran/local and wall/gran/local dumps, and
//            [[input.primitive_walls]] whose per-atom forces the atoms dump holds) |
//            "tracking_csv" (2D tracking data: frame, time, id, x, y[, vx, vy]);
//            t_min, t_max [s]: the time window (inclusive); every [1]: take every n-th snapshot
// [output]   path: HDF5 file (+ .xdmf sidecar); profile_csv: optional CSV (1D grids only)
// and the [kernel], [grid], [fields], [statistics] sections of cg/config.hpp. Relative paths in
// the file are relative to the config file's folder.
#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "hourglass/cg/fieldset.hpp"
#include "hourglass/cg/settings.hpp"
#include "hourglass/core/snapshot.hpp"
#include "hourglass/io/config.hpp"
#include "hourglass/io/liggghts_dump.hpp"

namespace hourglass::cg {

struct InputSpec {
  std::string format = "hourglass";
  std::string path;  // hourglass: directory; tracking_csv: file
  // liggghts
  std::string atoms, pairs, walls;
  std::vector<std::string> pair_keywords{"pos", "id", "force", "contactPoint"};
  std::vector<std::string> wall_keywords{"pos", "id", "force"};
  std::vector<PrimitiveWall> primitive_walls;  // forces from the atoms dump's f_force_<ID> columns
  int history_values = 3;
  double timestep = 0.0;  // [s]
  // tracking_csv
  double particle_radius = 0.0, particle_mass = 0.0, length_scale = 1.0, time_scale = 1.0;
  std::string isolated = "drop";  // drop | keep_at_rest | fail
};

// A stream of snapshots, one at a time.
class SnapshotSource {
 public:
  virtual ~SnapshotSource() = default;
  virtual bool next(Snapshot& out) = 0;  // false at the end
  virtual std::vector<std::string> warnings() const { return {}; }
  // After the last snapshot: why the data give no usable velocity at all ("" when they do).
  virtual std::string no_velocity_reason() const { return {}; }
};

std::unique_ptr<SnapshotSource> open_input(const InputSpec& spec);

struct Job {
  Settings settings;
  InputSpec input;
  double t_min = -1e300, t_max = 1e300;  // [s]
  std::size_t every = 1;
  std::size_t blocks = 10;      // used when block_size_given is false
  bool block_size_given = false;
  std::string output = "cg.h5";
  std::string profile_csv;
  std::string config_text;      // embedded in the output's metadata
};

// Reads and validates the whole file (unknown keys are errors). `output_override`, when not
// empty, replaces output.path (relative to the working directory).
Job job_from_config(const ConfigFile& file, const std::string& output_override = {});

// Streams the input through an Accumulator (two passes when statistics.blocks is used: one to
// count the snapshots in the window), writes the outputs, returns the fields. `progress` is
// called after each snapshot with (done, total or 0, time); `warn` with each of the input's
// warnings (also kept in the output's metadata, input_warnings). Refuses, before anything is
// written, inputs that would give fields without content: no particle in any snapshot, a density
// of zero at every grid point, or (when momentum or kinetic stress is asked for) tracking data in
// which no velocity could be formed.
FieldSet run_job(const Job& job, const std::function<void(std::size_t, std::size_t, double)>& progress = {},
                 const std::function<void(const std::string&)>& warn = {});

}  // namespace hourglass::cg
