#pragma once
// The silo run: builds the walls of the configured geometry, fills the silo with a random gas,
// settles it with the outlet closed, opens the outlet and discharges with re-insertion (or
// without), writing the outputs of a run directory (see docs/config_run.md):
//   config.toml, run_info.json, discharge.csv, snapshots/snap_<step>.h5, snapshots.xdmf, checkpoint.h5
//   (and with output.vtk the VTK series: dem/run_directory.hpp)
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "hourglass/core/rng.hpp"
#include "hourglass/dem/engine.hpp"
#include "hourglass/dem/run_identity.hpp"
#include "hourglass/dem/silo_config.hpp"
#include "hourglass/dem/silo_geometry.hpp"
#include "hourglass/dem/wall_set.hpp"

namespace hourglass {
class ArchiveWriter;
}

namespace hourglass::dem {

enum class Phase : std::int32_t { settle = 0, discharge = 1, done = 2 };

// One row of discharge.csv.
struct DischargeRecord {
  double time;
  std::int64_t step;
  double discharged_mass;
  std::int64_t discharged_count;
  double column_height;
  double kinetic_energy;
  std::int64_t contacts;
};

// Advances an engine by a number of steps somewhere else (a device), leaving the engine as if it
// had run them itself.
class StepRunner {
 public:
  virtual ~StepRunner() = default;
  virtual void run(Engine& engine, std::int64_t steps) = 0;
  // The stop flag the driver acts on at a poll, from this process's: a runner of several processes
  // makes them agree (every process calls this at the same polls).
  virtual int agree_stop(int local) { return local; }
};

class SiloSimulation {
 public:
  SiloSimulation(SiloConfig config, int threads);

  // Fresh start: random gas (or the particles of config.initial_state).
  void initialize();
  // Continue from a checkpoint written by write_checkpoint(); identity() is then the checkpoint's
  // (legacy: a checkpoint without one, its config read back from its config text).
  void restore_checkpoint(const std::string& path);
  // `extra` adds entries of other modules (in-situ sampling) to the same file, so that they are
  // committed together with the state (one rename).
  void write_checkpoint(const std::string& path, const std::function<void(ArchiveWriter&)>& extra = {}) const;
  // The run this state belongs to, written into every checkpoint (run_identity.hpp).
  const RunIdentity& identity() const { return identity_; }
  RunIdentity& identity() { return identity_; }

  // The physical-sanity watchdog (watchdog.hpp) on the current state; throws WatchdogError. run()
  // calls it before every log row, snapshot and checkpoint.
  void check_sanity() const;

  // Steps until the run ends or `stop` becomes non-zero; callbacks fire at their events.
  // Returns true when the run completed, false when stopped.
  struct Hooks {
    std::function<void(const DischargeRecord&)> on_log;
    std::function<void(const Snapshot&)> on_snapshot;
    std::function<void()> on_checkpoint;   // periodic checkpoint due
    std::function<void()> on_outlet_open;
    std::function<void(double wall_seconds)> on_poll;  // every few thousand steps
  };
  bool run(const Hooks& hooks, const std::atomic<int>* stop = nullptr);
  // Who advances the engine between outputs (default: the engine itself, on the CPU). A device
  // engine (gpu/device_stepper.hpp) takes the engine's state, runs the steps and gives it back;
  // the recorded step of a snapshot with contacts, re-insertion and outputs stay on the host.
  void set_step_runner(std::unique_ptr<StepRunner> runner) { runner_ = std::move(runner); }

  // Settling only (for tests): steps until the settling criterion opens the outlet.
  const Engine& engine() const { return engine_; }
  Engine& engine() { return engine_; }
  const SiloConfig& config() const { return config_; }
  Phase phase() const { return phase_; }
  double t_open() const { return t_open_; }
  double t_end() const { return t_open_ + config_.discharge_time; }
  // Snapshots run() takes during a whole discharge (output.snapshot_*; run.discharge_time).
  std::int64_t snapshots_planned() const;
  double discharged_mass() const { return discharged_mass_; }
  std::int64_t discharged_count() const { return discharged_count_; }
  std::vector<std::string> wall_names() const { return walls_.names; }
  // The walls with their names and meshes (engine().walls is the engine's copy of walls().walls).
  const WallSet& walls() const { return walls_; }
  // The shape of config() (a view of it: made on demand, so a moved simulation has no stale one).
  SiloGeometry geometry() const { return SiloGeometry(config_); }
  void domain(double lo[3], double hi[3]) const;

  // Height of the free surface [m]: the z of the k-th highest grain that touches something, k
  // half a layer of grains, so a few grains colliding in flight above the column do not count.
  double column_height() const;
  double kinetic_energy() const { return engine_.translational_energy() + engine_.rotational_energy(); }
  DischargeRecord record() const;
  // Solid fraction of the bulk: grains whose centre lies in a region away from the walls, the
  // outlet and the free surface.
  double bulk_packing_fraction() const;

 private:
  void advance(std::int64_t steps);
  void build_walls();
  // Whether a grain of radius r at (x, y, z) may be placed: inside the shape and clear of the
  // [[wall]] entries (the preset walls are kept clear by the sampling itself).
  bool fits(double x, double y, double z, double r) const;
  void fill_gas();
  void load_initial_state(const std::string& path);
  void open_outlet();
  void reinsert_or_remove();
  std::int64_t steps_of(double seconds) const;
  // The energy the grains can have gained (watchdog): all of them falling the silo's height plus
  // the re-insertion margin, re-inserted at reinsert.velocity, plus their kinetic energy now.
  void set_energy_reference();

  SiloConfig config_;
  WallSet walls_;
  Engine engine_;
  std::unique_ptr<StepRunner> runner_;
  Rng rng_;
  Phase phase_ = Phase::settle;
  double t_open_ = -1.0;
  std::int64_t open_step_ = -1;
  double discharged_mass_ = 0.0;
  std::int64_t discharged_count_ = 0;
  std::size_t bottom_wall_ = 0;
  RunIdentity identity_;
  double energy_reference_ = 0.0;  // [J]
};

}  // namespace hourglass::dem
