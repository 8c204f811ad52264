#pragma once
// The Verlet neighbour list: a cell list (cell edge >= 2 r_max + skin) sorts the grains by cell,
// then a half list (each pair once, j > i) in CSR form holds every pair within skin of touching,
// and the wall candidates (grain, wall) every grain within skin of a wall, in grain order. Beside
// each entry, its contact history (kHistoryWidth doubles). The list is rebuilt when some grain
// would move more than skin/2 from its place at the last build (ref_x/y/z).
//
// Ghosts (indices [n_owned, size()), copies of other domains' grains) keep their indices and order
// through a build: only the owned grains are sorted; ghosts are binned in cells of their own. The
// list holds owned-owned and owned-ghost pairs (the owned grain's row), never ghost-ghost pairs,
// and ghosts have no wall candidates.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "hourglass/dem/particles.hpp"
#include "hourglass/dem/triangle_mesh.hpp"
#include "hourglass/dem/walls.hpp"

namespace hourglass::dem {

// Rows [0, n) in chunks, for work shared among the threads as OpenMP tasks: inside the `single`
// of a parallel region the other threads, waiting at its end, take them; elsewhere the one thread
// runs them all. Chunk c is rows [begin(c), begin(c + 1)).
struct RowChunks {
  std::size_t n, count;
  explicit RowChunks(std::size_t rows) : n(rows), count(std::clamp<std::size_t>(rows / 1024, 1, 32)) {}
  std::size_t begin(std::size_t c) const { return c * n / count; }
  // body(c, first row, end row) for every chunk, a task each; returns once all are done.
  template <class Body>
  void each(const Body& body) const {
    for (std::size_t c = 0; c < count; ++c) {
#pragma omp task default(shared) firstprivate(c)
      body(c, begin(c), begin(c + 1));
    }
#pragma omp taskwait
  }
};

// Where the grid lies and how far the list reaches.
struct CellGridSettings {
  double skin = 1e-3;  // [m]
  double domain_lo[3] = {-1, -1, -1}, domain_hi[3] = {1, 1, 1};  // [m]; grains outside go to the border cells
};

// The contact history of one grain, keyed by its partners' ids and its walls' indices, for moving
// the grain to another domain (whose list has other indices). The springs are as seen from this
// grain (a pair's spring from it towards the partner).
struct GrainHistory {
  std::int64_t id = -1;
  std::vector<std::int64_t> partner;
  std::vector<double> pair_spring;  // kHistoryWidth per partner
  std::vector<std::int32_t> wall;
  std::vector<std::int32_t> wall_slot;  // the slot of a mesh wall's contact (mesh_wall.hpp), else 0
  std::vector<double> wall_spring;  // kHistoryWidth per wall
};

struct NeighborList {
  std::vector<double> ref_x, ref_y, ref_z;  // positions at the last build
  // Half list (CSR): row i holds partners[offsets[i] .. offsets[i + 1]), ascending, all > i.
  std::vector<std::uint32_t> offsets, partners;
  std::vector<std::uint32_t> owner;  // per entry: the grain whose row holds it (set_owners)
  std::vector<double> pair_shear;    // kHistoryWidth per entry
  std::vector<std::uint32_t> wall_particle;
  std::vector<std::int32_t> wall_index;
  std::vector<double> wall_shear;  // kHistoryWidth per wall candidate

  std::size_t rows() const { return offsets.empty() ? 0 : offsets.size() - 1; }
  // Whether the list is one of the grains of p (not emptied by a history capture or a resize).
  bool matches(const ParticleStore& p) const { return offsets.size() == p.size() + 1; }

  // Sorts the owned grains of p by cell (permuting p) and builds the list and the wall candidates,
  // their histories zero, the rows in chunks as tasks (the callers' threads take them: see
  // RowChunks). rmax: the largest radius of p.
  // A grain near a mesh wall gets kMeshSlots candidates (mesh_wall.hpp); the meshes are binned.
  void build(ParticleStore& p, const std::vector<Wall>& walls, const std::vector<TriangleMesh>& meshes,
             const CellGridSettings& grid, double rmax);
  // The reference positions of the rebuild test: the grains' positions now.
  void set_reference(const ParticleStore& p);
  void set_owners();
  void clear();
  // Grain i's contacts with a history (non-zero spring), and the inverse: the springs of grain
  // i's listed contacts set to h's (zero where h has none). The list must match p.
  // Candidate c's place among its grain's consecutive candidates of the same wall.
  std::int32_t slot_of(std::size_t c) const;
  GrainHistory pack(const ParticleStore& p, std::uint32_t i) const;
  void unpack(const ParticleStore& p, std::uint32_t i, const GrainHistory& h);
  // The same for many grains at once, in one pass over the list (a domain's migration at a
  // rebuild): pack_many gives the histories of grains `which`, in that order; unpack_many sets
  // the springs of each h's grain (found by id among the owned ones) where h has one, and leaves
  // the others as they are.
  std::vector<GrainHistory> pack_many(const ParticleStore& p, const std::vector<std::uint32_t>& which) const;
  void unpack_many(const ParticleStore& p, const std::vector<GrainHistory>& histories);

 private:
  // Cell grid scratch, and the list's rows built chunk by chunk.
  std::vector<std::uint32_t> cell_of_, cell_start_, order_, fill_, ghost_start_, ghost_order_;
  std::vector<std::vector<std::uint32_t>> chunk_partners_;
  std::vector<std::vector<std::pair<std::uint32_t, std::int32_t>>> chunk_walls_;
  ParticleStore permute_scratch_;
};

}  // namespace hourglass::dem
