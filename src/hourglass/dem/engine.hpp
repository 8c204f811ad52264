#pragma once
// The DEM engine: particles, walls, the Verlet neighbour list and the velocity-Verlet integrator.
// It knows nothing of silos; the silo driver (simulation.hpp) owns filling, re-insertion, outputs.
//
// Neighbour search: a cell list (cell edge >= 2 r_max + skin) rebuilt when some particle has moved
// more than skin/2 since the last build. At each build the particles are reordered by cell, a half
// list (each pair once, j > i) is built in CSR form, and the tangential springs are carried over by
// (id_lo, id_hi) keys, sorted and binary-searched at build time only. Walls keep candidate lists
// (particle, wall) of particles within skin of the wall, built at the same time.
//
// Threads: for the pair phase the particles are split into contiguous index ranges balanced by a
// work model (grains, list entries, entries touching at the last build); each thread accumulates
// into its own force buffer over the index window it touches, and the buffers are summed in thread
// order, so a run is bit-for-bit reproducible for a thread count, resumed or not. The kicks and the
// drift split the grains evenly.
#include <cstdint>
#include <vector>

#include "hourglass/core/snapshot.hpp"
#include "hourglass/dem/contact_law.hpp"
#include "hourglass/dem/particles.hpp"
#include "hourglass/dem/walls.hpp"

namespace hourglass::dem {

struct EngineSettings {
  double dt = 1e-6;                      // [s]
  double gravity[3] = {0.0, 0.0, -9.81}; // [m/s^2]
  ContactParams particle;                // particle-particle law
  ContactParams wall;                    // particle-wall law
  double skin = 1e-3;                    // Verlet skin [m]
  // Box used for the cell grid; particles outside are clamped into its border cells (correct,
  // only slower), so stray grains cannot blow up the grid.
  double domain_lo[3] = {-1, -1, -1};
  double domain_hi[3] = {1, 1, 1};
};

// Everything needed to continue a run bit for bit (the list itself included, because summation
// order follows it).
struct EngineState {
  double time = 0.0;
  std::int64_t step = 0;
  double time_origin = 0.0;  // time = time_origin + (step - step_origin) dt
  std::int64_t step_origin = 0;
  ParticleStore particles;
  std::vector<double> ref_x, ref_y, ref_z;  // positions at the last list build
  std::vector<std::uint32_t> offsets, partners;
  std::vector<double> pair_shear;
  std::vector<std::uint32_t> wall_particle;
  std::vector<std::int32_t> wall_index;
  std::vector<double> wall_shear;
  bool ready = false;  // forces of the current positions are in particles.f*/t*
  bool rebuild_pending = false;
  std::int64_t rebuilds = 0;
};

class Engine {
 public:
  explicit Engine(EngineSettings settings);

  EngineSettings settings;
  ParticleStore particles;
  std::vector<Wall> walls;

  double time() const { return time_; }
  std::int64_t step_count() const { return step_; }
  std::int64_t rebuild_count() const { return rebuilds_; }

  void set_threads(int n);
  int threads() const { return threads_; }

  // Advance n steps.
  void run(std::int64_t n);
  // Force a neighbour-list rebuild before the next force evaluation (geometry changed, particles
  // moved by hand). History is kept.
  void request_rebuild() { rebuild_pending_ = true; }
  // Removing particles: keep[k] == 0 drops index k; the history of the other contacts is kept.
  void remove_particles(const std::vector<char>& keep);
  // After moving particles by hand (re-insertion) or appending particles: the list is rebuilt at
  // the next step, history carried over.
  void particles_changed() { rebuild_pending_ = true; }
  // Forces are recomputed from scratch before the next step (new walls, state loaded from another
  // run).
  void invalidate_forces();

  // The next step records every contact with its force; take them with recorded_contacts().
  void record_next_step() { record_ = true; }
  bool has_recorded_contacts() const { return recorded_valid_; }
  Snapshot snapshot(bool with_contacts) const;

  // Diagnostics (serial, deterministic).
  double translational_energy() const;
  double rotational_energy() const;
  double elastic_energy() const;  // springs of current contacts (normal and tangential)
  std::size_t contact_count() const;
  // Number of touching partners (pairs and walls) per particle index.
  void contacts_per_particle(std::vector<std::uint32_t>& out) const;

  // What each thread's share of the step holds (the partition's balance, for benchmarks).
  struct ThreadShare { std::size_t grains = 0, candidates = 0, contacts = 0, wall_candidates = 0; };
  std::vector<ThreadShare> thread_shares() const;

  EngineState export_state() const;
  void import_state(EngineState state);

 private:
  void ensure_ready();
  void capture_history();
  void rebuild();
  void partition();
  void set_owners();
  // The spheres of grains i and j overlap now (the touch test, outside the force loop).
  bool pair_touches(std::uint32_t i, std::uint32_t j) const;
  // The same at the positions of the last list build (ref_*), which checkpoints keep: the thread
  // partition depends on it, and a resumed run must split the work (and so round its force sums)
  // as the uninterrupted one did.
  bool touched_at_build(std::uint32_t i, std::uint32_t j) const;
  template <bool Record>
  void compute_forces_and_kick();
  void drift_and_kick();

  double time_ = 0.0;
  std::int64_t step_ = 0;
  double time_origin_ = 0.0;
  std::int64_t step_origin_ = 0;
  std::int64_t rebuilds_ = 0;
  int threads_ = 1;
  bool ready_ = false;
  bool rebuild_pending_ = true;
  bool record_ = false;
  bool recorded_valid_ = false;
  double max_disp2_ = 0.0;

  std::vector<double> ref_x_, ref_y_, ref_z_;
  // Half neighbour list (CSR) and its tangential springs, 3 per entry.
  std::vector<std::uint32_t> offsets_, partners_;
  std::vector<double> pair_shear_;
  std::vector<std::uint32_t> owner_;  // per list entry: the grain whose row holds it (set_owners)
  std::vector<std::uint32_t> wall_particle_;
  std::vector<std::int32_t> wall_index_;
  std::vector<double> wall_shear_;

  // History carried across a rebuild: sorted keys.
  struct PairKey { std::int64_t lo, hi; double s[3]; };
  struct WallKey { std::int64_t id; std::int32_t wall; double s[3]; };
  std::vector<PairKey> carried_pairs_;
  std::vector<WallKey> carried_walls_;
  bool history_captured_ = false;

  // Cell grid scratch.
  std::vector<std::uint32_t> cell_of_, cell_start_, order_, fill_;
  ParticleStore permute_scratch_;

  // Thread partition: particle ranges, wall-candidate ranges, touched index windows.
  std::vector<std::uint32_t> part_begin_, wall_begin_, touch_lo_, touch_hi_;
  std::vector<std::vector<double>> buffers_;  // 6 doubles per particle, per thread

  // Recorded contacts (per thread, concatenated in thread order).
  std::vector<PairContacts> rec_pairs_;
  std::vector<WallContacts> rec_walls_;
};

}  // namespace hourglass::dem
