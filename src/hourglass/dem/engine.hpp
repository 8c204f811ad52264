#pragma once
// The DEM engine: particles, walls, the Verlet neighbour list and the velocity-Verlet integrator.
// It knows nothing of silos; the silo driver (simulation.hpp) owns filling, re-insertion, outputs.
//
// Neighbour search: a cell list (cell edge >= 2 r_max + skin) rebuilt when some particle would move
// more than skin/2 from its place at the last build. At each build the particles are reordered by cell, a half
// list (each pair once, j > i) is built in CSR form, and the tangential springs are carried over at
// build time only, by grain id (through the old index of each id when ids are dense, otherwise by
// sorted (id_lo, id_hi) keys and a binary search). Walls keep candidate lists
// (particle, wall) of particles within skin of the wall, built at the same time.
//
// A step is one sweep over the grains in index order (= cell order), chunk by chunk: the drift runs
// ahead of the force loop just far enough to cover the partners of the chunk, and the chunk's grains
// get their second half kick as soon as their forces are complete (every pair (i, j) is evaluated by
// its lower index i, so a grain's force is complete once the sweep has passed it). A grain's records
// are thus fetched from memory once per step, not once per pass, which keeps the step's cost per
// grain flat when the grains no longer fit in the last-level cache. The rebuild test uses the
// displacement the next drift will produce, computed at the kick with the drift's own operations.
//
// Threads: the grains are split into contiguous index ranges, each holding a share of the work
// of a work model (grains, list entries, wall candidates, entries touching at the last build); the
// shares follow the threads' measured speeds (rebalance() every 128 steps), because the cores of a
// shared machine do not run equally fast. A thread adds its forces straight into its grains'
// records, except those on grains of a later range (that range's head, reached by the pairs of
// this range's tail), which go to the thread's spill rows. Each thread drifts its head first and
// evaluates its tail's contacts first (waiting, by spinning on an epoch flag, until the later
// heads have drifted), then sweeps the rest; it kicks its head last, once the lower ranges' spill
// rows are complete. On several threads every contribution to a force or torque is first rounded
// to a multiple of a quantum (2^-51 of kn r_max), so that every sum is exact and a run is the same
// bits whatever the split and the number of threads; one thread sums unrounded, in index order.
// Either way a run is bit-for-bit reproducible for a thread count, resumed or not. One parallel
// region runs all the steps of a run() call; the threads meet at a barrier only at list rebuilds
// and rebalances, since the rebuild decision is taken from the reports of two steps back (run()).
#include <atomic>
#include <cstdint>
#include <memory>
#include <utility>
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

// What a sweep's kicks tell of its grains' next drift: the largest squared displacement from the
// neighbour list's reference positions after it [m^2], and the largest squared velocity of it
// [m^2/s^2] (on several threads only).
struct NextDrift {
  double disp2 = 0.0, speed2 = 0.0;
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
  // Fixes each thread's share of the work (one per thread, summing to 1), where by default the
  // shares follow the threads' measured speeds; empty: back to the default. The results are the
  // same bits either way (forces are summed exactly); this is for benchmarks and tests.
  void set_work_shares(std::vector<double> shares);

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
  // How far the farthest grain is from where it was at the last list rebuild [m]: the list holds
  // every contact while this is below skin / 2 (run() keeps it there).
  double largest_list_offset() const;
  // Number of touching partners (pairs and walls) per particle index.
  void contacts_per_particle(std::vector<std::uint32_t>& out) const;
  // The deepest overlap among the listed pairs and wall candidates [m] and who has it (indices;
  // wall >= 0 for a wall contact, then j is unused). overlap = 0 when nothing touches.
  struct Overlap { double overlap = 0.0; std::uint32_t i = 0, j = 0; std::int32_t wall = -1; };
  Overlap largest_overlap() const;

  // What each thread's share of the step holds (the partition's balance, for benchmarks).
  struct ThreadShare { std::size_t grains = 0, candidates = 0, contacts = 0, wall_candidates = 0; };
  std::vector<ThreadShare> thread_shares() const;

  EngineState export_state() const;
  void import_state(EngineState state);

 private:
  void ensure_ready();
  void capture_history();
  void rebuild();
  // The work model of a sweep (after a list build or a change of thread count), then the split.
  void partition();
  // Contiguous ranges holding share_[t] of the modelled work, their heads, tails and spill rows.
  void split_work();
  // Moves the shares towards the threads' measured speeds and splits again.
  void rebalance();
  // The quanta of the multi-thread sums for the stiffness and the largest radius of the grains.
  void set_quanta(double rmax);
  // Throws if a sweep of the last parallel region met a sum beyond the range of exact sums.
  void check_loads_in_range() const;
  void set_owners();
  // The spheres of grains i and j overlap now (the touch test, outside the force loop).
  bool pair_touches(std::uint32_t i, std::uint32_t j) const;
  // The same at the positions of the last list build (ref_*), for the work model of the thread
  // split (the same model for a resumed run as for the uninterrupted one).
  bool touched_at_build(std::uint32_t i, std::uint32_t j) const;
  // Thread t's share of one step (see the header comment); `epoch` numbers the sweep for the head
  // and spill flags, `next` collects what the kicks tell of the next drift.
  template <bool Record, bool Drift, bool Exact>
  void sweep(int t, std::uint64_t epoch, NextDrift& next);
  // The sweep instance for a step's flags (Exact: on several threads).
  using SweepFn = void (*)(Engine*, int, std::uint64_t, NextDrift&);
  static SweepFn sweep_of(bool record, bool drift, bool exact);
  // First half kick and drift of every grain at once (before a list rebuild).
  void drift_all();
  // Largest squared displacement from the list's reference that the next drift will produce.
  double predicted_displacement() const;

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
  // Or, with dense ids, the old list itself and the old index of each id.
  bool carry_by_index_ = false;
  std::vector<std::uint32_t> old_index_of_id_, old_offsets_, old_partners_;
  std::vector<double> old_shear_;
  std::vector<WallKey> carried_walls_;
  bool history_captured_ = false;

  // Cell grid scratch, and the list's rows built chunk by chunk.
  std::vector<std::uint32_t> cell_of_, cell_start_, order_, fill_;
  std::vector<std::vector<std::uint32_t>> chunk_partners_;
  std::vector<std::vector<std::pair<std::uint32_t, std::int32_t>>> chunk_walls_;
  ParticleStore permute_scratch_;

  // Thread partition: particle ranges, wall-candidate ranges, the end of the index window each
  // range's pairs reach, the end of each range's head (grains that lower ranges add forces to) and
  // the start of its tail (grains with partners in later ranges).
  std::vector<std::uint32_t> part_begin_, wall_begin_, touch_hi_, head_end_, tail_begin_;
  // The modelled work of grains [0, i) (partition()); each thread's share of it, which follows
  // the threads' measured speeds (the cores of a shared machine do not run equally fast).
  std::vector<double> work_prefix_, share_;
  bool fixed_shares_ = false;
  // Per thread, since the last rebalance(): seconds of its own sweeps, and the work they did.
  struct alignas(64) ThreadClock { double busy = 0.0, work = 0.0; };
  std::unique_ptr<ThreadClock[]> thread_clock_;
  // Per thread: force and torque rows (the GrainLoad layout, 8 doubles) for the grains
  // [part_begin_[t + 1], touch_hi_[t]) of later ranges.
  std::vector<std::vector<double>> spill_;
  // On several threads every contribution to a force or torque is rounded to a multiple of these
  // quanta (powers of two set from the stiffness and the largest radius), so that the sums are
  // exact, the same in any order: whatever the split of the grains among threads.
  double force_quantum_ = 1.0, torque_quantum_ = 1.0;  // [N], [N m]
  // Per thread: set by a sweep that met a sum beyond the range of exact sums (run() then throws).
  std::vector<char> load_out_of_range_;
  // Per thread, the number of the last sweep (epoch) in which its head has drifted, and in which
  // its spill rows are complete.
  struct alignas(64) EpochFlag { std::atomic<std::uint64_t> value{0}; };
  std::unique_ptr<EpochFlag[]> head_ready_, spill_ready_;
  int flag_count_ = 0;
  std::uint64_t epoch_ = 0;
  // Per thread, what its sweeps of the last four steps told (slot epoch % 4) and the epoch of the
  // newest: threads read each other's without waiting at a barrier (run()).
  struct alignas(64) StepReport {
    NextDrift step[4];
    std::atomic<std::uint64_t> epoch{0};
  };
  std::unique_ptr<StepReport[]> reports_;

  // Recorded contacts per thread, of its range's body and of its tail (snapshot() puts them in
  // owner order).
  std::vector<PairContacts> rec_pairs_, rec_tail_pairs_;
  std::vector<WallContacts> rec_walls_, rec_tail_walls_;
};

}  // namespace hourglass::dem
