#pragma once
// The DEM engine: particles, walls, the Verlet neighbour list and the velocity-Verlet integrator.
// It knows nothing of silos; the silo driver (simulation.hpp) owns filling, re-insertion, outputs.
//
// A step is one sweep over the grains in index order (= cell order), chunk by chunk: the drift runs
// ahead of the force loop just far enough to cover the partners of the chunk, and the chunk's grains
// get their second half kick as soon as their forces are complete (every pair (i, j) is evaluated by
// its lower index i, so a grain's force is complete once the sweep has passed it). A grain's records
// are thus fetched from memory once per step, not once per pass, which keeps the step's cost per
// grain flat when the grains no longer fit in the last-level cache. The rebuild test uses the
// displacement the next drift will produce, computed at the kick with the drift's own operations.
// Every contribution to a force or torque is rounded to a multiple of a quantum (exact_sum.hpp),
// one thread included, so a run is the same bits whatever the split and the number of threads,
// resumed or not. One parallel region runs all the steps of a run() call; the threads meet
// at a barrier only at list rebuilds and rebalances, since the rebuild decision is taken from the
// reports of two steps back (run()). Ghosts ([n_owned, size()): particles.hpp) take part in the
// owned grains' contacts but are neither integrated nor reordered.
//
// The pieces: neighbor_list.* (cells, CSR list, wall candidates), history_carry.* (springs across
// a rebuild), integrator.hpp and kick.hpp (kick, drift), pair_kernel*.hpp (touch test, staging,
// the contact model in SIMD lanes, force scatter), wall_contacts.hpp, exact_sum.* (quanta, range
// check), cpu_scheduler.* (ranges, heads, tails, spill rows, epoch flags, rebalance); the step
// itself (run, sweep) is engine_step.cpp, the rebuild and state engine.cpp, the diagnostics
// engine_diagnostics.cpp.
#include <cstddef>
#include <cstdint>
#include <new>
#include <vector>

#include "hourglass/core/snapshot.hpp"
#include "hourglass/dem/contact/models.hpp"
#include "hourglass/dem/cpu_scheduler.hpp"
#include "hourglass/dem/exact_sum.hpp"
#include "hourglass/dem/halo.hpp"
#include "hourglass/dem/history_carry.hpp"
#include "hourglass/dem/integrator.hpp"
#include "hourglass/dem/neighbor_list.hpp"
#include "hourglass/dem/particles.hpp"
#include "hourglass/dem/triangle_mesh.hpp"
#include "hourglass/dem/walls.hpp"

namespace hourglass::dem {

// Several species of grains (GrainSpin::species) and wall materials (Wall::material): what the
// contact of species a with species b is made of, at pair[a * species + b] (symmetric), and of
// species a with wall material m, at wall[a * wall_materials + m]. Empty: one species and one wall
// material, EngineSettings::particle and ::wall. The tables are made into the model's Params at each
// list rebuild (pair_kernel.hpp gathers a contact's by its species pair).
struct MaterialGrid {
  std::uint32_t species = 1, wall_materials = 1;  // species: at most 16
  std::vector<PairProperties> pair, wall;
  bool empty() const { return pair.empty(); }
};

struct EngineSettings {
  double dt = 1e-6;                      // [s]
  double gravity[3] = {0.0, 0.0, -9.81}; // [m/s^2]
  ContactChoice model;                   // the contact model (chosen once: the loops are templates on it)
  PairProperties particle;               // what particle-particle contacts are made of
  PairProperties wall;                   // what particle-wall contacts are made of
  MaterialGrid materials;                // several species or wall materials (instead of the two above)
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
  // The triangles of the walls of kind mesh (Wall::mesh indexes them); binned at each list build
  // for the largest radius plus the skin (mesh_wall.hpp).
  std::vector<TriangleMesh> meshes;

  double time() const { return time_; }
  std::int64_t step_count() const { return step_; }
  std::int64_t rebuild_count() const { return rebuilds_; }
  // Whether the list is due to be rebuilt (grains changed by hand) and whether the forces of the
  // current positions are known: what an external stepper checks before taking the state over.
  bool rebuild_pending() const { return rebuild_pending_; }
  bool forces_ready() const { return ready_; }

  void set_threads(int n);
  int threads() const { return threads_; }
  // Fixes each thread's share of the work (one per thread, summing to 1), where by default the
  // shares follow the threads' measured speeds; empty: back to the default. The results are the
  // same bits either way (forces are summed exactly); this is for benchmarks and tests.
  void set_work_shares(std::vector<double> shares);

  // Advance n steps. A sum beyond the exact sums' range in them throws ExactSumRangeError
  // (watchdog.hpp) after all n, the engine left as after them (a caller may look or step on).
  void run(std::int64_t n);
  // Runs as one domain of a decomposition (halo.hpp; null: alone, the default). The engine then
  // holds its domain's grains and the ghosts the halo gives it, and every call of run() is
  // collective: the steps are unfused (drift of every grain, ghost exchange, then the sweep),
  // the sums exact on any thread count, the rebuild decided each step from the largest drift of
  // all domains (engine_halo.cpp). The halo must outlive the engine's use of it.
  void set_halo(Halo* halo) { halo_ = halo; }
  Halo* halo() const { return halo_; }
  // Force a neighbour-list rebuild before the next force evaluation (geometry changed, particles
  // moved by hand). History is kept.
  void request_rebuild() { rebuild_pending_ = true; }
  // Removing particles: keep[k] == 0 drops index k; the history of the other contacts is kept.
  void remove_particles(const std::vector<char>& keep);
  // After moving particles by hand (re-insertion) or appending particles: the list is rebuilt at
  // the next step, history carried over.
  void particles_changed() { rebuild_pending_ = true; }
  // Rebuilds the neighbour list now (grains sorted by cell, history carried), e.g. after grains
  // were added, before unpack_history() gives them their springs.
  void rebuild_list() { rebuild(); }
  // One grain's contact history keyed by partner ids and wall indices (for moving it to another
  // domain), and its inverse: the springs of the contacts of grain h.id now in the list are set to
  // h's (zero where h has none). Both need the list of the current grains (after a step or
  // rebuild_list()); they throw std::logic_error otherwise or if h.id is not here.
  GrainHistory pack_history(std::uint32_t index) const;
  void unpack_history(const GrainHistory& h);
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
  void capture_history() { carry_.capture(particles, list_); }
  // Grains sorted by cell, the list and wall candidates built, the history carried, the threads'
  // ranges split again.
  void rebuild();
  void partition() { sched_.partition(particles, list_, threads_); }
  // The spheres of grains i and j overlap now (the touch test, outside the force loop).
  bool pair_touches(std::uint32_t i, std::uint32_t j) const;
  // Thread t's share of one step (engine_step.cpp); `epoch` numbers the sweep for the head and
  // spill flags, `next` collects what the kicks tell of the next drift.
  template <class Model, bool Record, bool Drift>
  void sweep(int t, std::uint64_t epoch, NextDrift& next);
  // The sweep instance for the run's contact model and a step's flags (every sweep sums exactly).
  using SweepFn = void (*)(Engine*, int, std::uint64_t, NextDrift&);
  SweepFn sweep_of(bool record, bool drift) const;
  // The exact-sum quanta for the largest radius rmax, from the model's reference force.
  void set_quanta(double rmax);
  // The model's Params of settings.materials (params_), after checking that every grain's species
  // and every wall's material is in the tables (std::invalid_argument otherwise).
  void make_params();
  // The Params of the run's pairs and walls: params_ of MaterialGrid, or pp and pw (made from
  // settings.particle and .wall) when it is empty.
  template <class Model>
  struct ParamTables {
    const typename Model::Params* pair;
    const typename Model::Params* wall;
    std::uint32_t species, wall_materials;
  };
  template <class Model>
  ParamTables<Model> param_tables(const typename Model::Params& pp, const typename Model::Params& pw) const;
  // First half kick and drift of every grain at once (before a list rebuild).
  void drift_all();
  // Largest squared displacement from the list's reference that the next drift will produce.
  double predicted_displacement() const;
  // Empties the per-thread contact records before a recorded step.
  void clear_records(int threads);
  // With a halo (engine_halo.cpp): run(), and a rebuild with the grains' migration.
  void run_halo(std::int64_t n);
  void halo_rebuild();
  // The largest radius the quanta are set from: of every domain with a halo.
  double quanta_radius(double local_rmax) { return halo_ ? halo_->max_all(local_rmax) : local_rmax; }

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
  Halo* halo_ = nullptr;
  double quanta_rmax_ = 0.0;  // with a halo: the largest radius of every domain, at the last rebuild

  // Storage of the Params of settings.materials: the pairs', then the walls' (make_params).
  std::vector<std::max_align_t> params_;

  NeighborList list_;
  HistoryCarry carry_;
  CpuScheduler sched_;
  ExactSum sums_;

  // Recorded contacts per thread, of its range's body and of its tail (snapshot() puts them in
  // owner order).
  std::vector<PairContacts> rec_pairs_, rec_tail_pairs_;
  std::vector<WallContacts> rec_walls_, rec_tail_walls_;
};

template <class Model>
Engine::ParamTables<Model> Engine::param_tables(const typename Model::Params& pp,
                                                const typename Model::Params& pw) const {
  const MaterialGrid& g = settings.materials;
  if (g.empty()) return {&pp, &pw, 1, 1};
  const auto* base = std::launder(reinterpret_cast<const typename Model::Params*>(params_.data()));
  return {base, base + g.pair.size(), g.species, g.wall_materials};
}

}  // namespace hourglass::dem
