// The MPI domain decomposition (slabs along z, ghosts, migration at rebuilds) against one engine:
// the same bits on any number of ranks and threads. Run under mpirun with 1, 2 and 3 ranks; each
// test runs the decomposed engine on the first 1, 2, ... ranks of the world (sub-communicators)
// and one plain engine on rank 0, and compares on rank 0. Collective steps come first in every
// test and assertions after them, so that a failure cannot leave a rank waiting.
#include <gtest/gtest.h>
#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <thread>
#include <array>
#include <cmath>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "hourglass/core/rng.hpp"
#include "hourglass/dem/canonical_state.hpp"
#include "hourglass/dem/engine.hpp"
#include "hourglass/domain/gathered_state.hpp"
#include "hourglass/domain/mpi_halo.hpp"
#include "hourglass/domain/slabs.hpp"

namespace hd = hourglass::dem;
namespace dm = hourglass::domain;

namespace {

int world_rank() { int r = 0; MPI_Comm_rank(MPI_COMM_WORLD, &r); return r; }
int world_size() { int n = 1; MPI_Comm_size(MPI_COMM_WORLD, &n); return n; }

// A barrier that sleeps while it waits: the ranks left out of a sub-communicator's run must not
// take the cores (oversubscribed) from those in it.
void sleeping_barrier() {
  MPI_Request r;
  MPI_Ibarrier(MPI_COMM_WORLD, &r);
  for (int done = 0; !done;) {
    MPI_Test(&r, &done, MPI_STATUS_IGNORE);
    if (!done) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

constexpr double kRadius = 0.004;  // mean radius [m]; radii 0.9-1.1 of it

// A small silo: a cylinder (R = 4 cm) over an open orifice plate (hole 1.4 cm), ~2700 grains of
// three sizes on a loose lattice falling onto it at 1 m/s with random velocities and spins. In 2000 steps of
// 4e-5 s they pile on the plate, some leave through the hole, and the bottom layers move by
// several slabs' boundaries' worth relative to the cuts. All on every rank.
hd::Engine make_silo() {
  hd::EngineSettings s;
  s.dt = 4e-5;
  s.skin = 0.25 * kRadius;
  s.particle = hd::PairProperties{2e4, 2e4 * 2.0 / 7.0, 1e4, 1e4 / 3.0, 0.5};  // restitution ~0.1
  s.wall = s.particle;
  const double lo[3] = {-0.05, -0.05, -0.2}, hi[3] = {0.05, 0.05, 0.8};
  for (int k = 0; k < 3; ++k) { s.domain_lo[k] = lo[k]; s.domain_hi[k] = hi[k]; }
  hd::Engine e(s);
  hd::Wall tube;
  tube.kind = hd::WallKind::cylinder;
  tube.radius = 0.04;
  tube.lo[2] = 0.0; tube.hi[2] = 0.8;
  hd::Wall plate;
  plate.kind = hd::WallKind::orifice_plane;
  plate.hole = 0.014;
  plate.open = true;
  e.walls = {tube, plate};
  hourglass::Rng rng(2024);
  const double pitch = 2.25 * kRadius;
  std::int64_t id = 0;
  for (int c = 0; c < 60; ++c)
    for (int a = -5; a <= 5; ++a)
      for (int b = -5; b <= 5; ++b) {
        const double x = a * pitch, y = b * pitch;
        if (x * x + y * y > 0.035 * 0.035) continue;
        const double r = kRadius * (0.9 + 0.1 * static_cast<double>(id % 3));
        const double m = 2500.0 * 4.0 / 3.0 * M_PI * r * r * r;
        e.particles.add(id, x + rng.uniform(-1e-4, 1e-4), y + rng.uniform(-1e-4, 1e-4), 0.006 + c * pitch, r, m);
        const std::size_t i = e.particles.size() - 1;
        e.particles.vx(i) = rng.uniform(-0.3, 0.3);
        e.particles.vy(i) = rng.uniform(-0.3, 0.3);
        e.particles.vz(i) = -1.0 + rng.uniform(-0.3, 0.3);
        e.particles.wx(i) = rng.uniform(-20.0, 20.0);
        e.particles.wy(i) = rng.uniform(-20.0, 20.0);
        e.particles.wz(i) = rng.uniform(-20.0, 20.0);
        ++id;
      }
  e.particles_changed();
  return e;
}

// Keeps the grains with id % ranks == rank (any split will do: the first rebuild moves every grain
// to the rank of its slab).
void keep_share(hd::Engine& e, int rank, int ranks) {
  std::vector<char> keep(e.particles.size());
  for (std::size_t i = 0; i < keep.size(); ++i) keep[i] = e.particles.id[i] % ranks == rank ? 1 : 0;
  e.particles.compact(keep);
}

// `steps` steps, with `between` applied to the grains after the first `first`.
void run_with_break(hd::Engine& e, std::int64_t first, std::int64_t steps,
                    const std::function<void(hd::Engine&)>& between) {
  e.run(first);
  if (between) {
    between(e);
    e.particles_changed();
  }
  e.run(steps - first);
}

// What a run gives rank 0: the canonical state and what the decomposition saw.
struct Outcome {
  hd::EngineState state;
  dm::GatherCounts counts;
  std::int64_t migrated_rebuilds = 0;
  unsigned long long migrated = 0, jumps = 0;  // grains moved between ranks; of those, past a rank
  int ranks = 1, threads = 1;
};

// `steps` steps of the silo on the first `ranks` ranks of the world with `threads` each, `between`
// (if any) applied to each engine's grains after the first `first` steps. Collective over the world.
Outcome run_decomposed(int ranks, int threads, std::int64_t first, std::int64_t steps,
                       const std::function<void(hd::Engine&)>& between = {}) {
  Outcome out;
  out.ranks = ranks;
  out.threads = threads;
  MPI_Comm comm;
  const int in = world_rank() < ranks ? 1 : MPI_UNDEFINED;
  MPI_Comm_split(MPI_COMM_WORLD, in, world_rank(), &comm);
  if (comm != MPI_COMM_NULL) {
    int rank = 0;
    MPI_Comm_rank(comm, &rank);
    hd::Engine e = make_silo();
    keep_share(e, rank, ranks);
    dm::MpiHalo halo(comm, e.settings.skin);
    e.set_halo(&halo);
    e.set_threads(threads);
    run_with_break(e, first, steps, between);
    out.state = dm::gather_state(e, comm, 0, &out.counts);
    out.migrated_rebuilds = e.rebuild_count();
    const unsigned long long mine[2] = {halo.traffic().migrated, halo.traffic().jumps};
    unsigned long long all[2] = {0, 0};
    MPI_Reduce(mine, all, 2, MPI_UNSIGNED_LONG_LONG, MPI_SUM, 0, comm);
    out.migrated = all[0];
    out.jumps = all[1];
    MPI_Comm_free(&comm);
  }
  sleeping_barrier();
  return out;
}

// The same steps on one engine (no halo), on rank 0.
hd::EngineState run_alone(int threads, std::int64_t first, std::int64_t steps,
                          const std::function<void(hd::Engine&)>& between = {}) {
  hd::Engine e = make_silo();
  e.set_threads(threads);
  run_with_break(e, first, steps, between);
  return hd::merge_pieces({hd::piece_of(e.export_state())});
}

// Springs with a value, by (lower id, higher id), pointing from the lower id's grain.
std::map<std::pair<std::int64_t, std::int64_t>, std::array<double, 3>> springs_by_id(const hd::EngineState& s) {
  std::map<std::pair<std::int64_t, std::int64_t>, std::array<double, 3>> out;
  for (std::size_t i = 0; i + 1 < s.offsets.size(); ++i)
    for (std::uint32_t k = s.offsets[i]; k < s.offsets[i + 1]; ++k) {
      const double* v = &s.pair_shear[hd::kHistoryWidth * static_cast<std::size_t>(k)];
      if (v[0] == 0.0 && v[1] == 0.0 && v[2] == 0.0) continue;
      out[{s.particles.id[i], s.particles.id[s.partners[k]]}] = {v[0], v[1], v[2]};  // canonical: id order = index order
    }
  return out;
}

// Wall springs with a value, by (grain id, wall, slot).
std::map<std::array<std::int64_t, 3>, std::array<double, 3>> wall_springs_by_id(const hd::EngineState& s) {
  std::map<std::array<std::int64_t, 3>, std::array<double, 3>> out;
  std::int64_t slot = 0;
  for (std::size_t c = 0; c < s.wall_particle.size(); ++c) {
    slot = c > 0 && s.wall_particle[c - 1] == s.wall_particle[c] && s.wall_index[c - 1] == s.wall_index[c] ? slot + 1 : 0;
    const double* v = &s.wall_shear[hd::kHistoryWidth * c];
    if (v[0] == 0.0 && v[1] == 0.0 && v[2] == 0.0) continue;
    out[{s.particles.id[s.wall_particle[c]], s.wall_index[c], slot}] = {v[0], v[1], v[2]};
  }
  return out;
}

// Every particle dataset the same bits (canonical order: by id), and every spring with a value.
void expect_same_grains(const hd::EngineState& a, const hd::EngineState& b, const std::string& where,
                        std::size_t min_springs = 500) {
  ASSERT_EQ(a.particles.id, b.particles.id) << where;
  for (int f = 0; f < hd::ParticleStore::kFieldCount; ++f)
    ASSERT_EQ(a.particles.column(f), b.particles.column(f)) << hd::ParticleStore::kFieldNames[f] << ", " << where;
  const auto sa = springs_by_id(a), sb = springs_by_id(b);
  ASSERT_GT(sa.size(), min_springs) << where;
  ASSERT_EQ(sa.size(), sb.size()) << where;
  ASSERT_TRUE(sa == sb) << "pair springs differ, " << where;
  const auto wa = wall_springs_by_id(a), wb = wall_springs_by_id(b);
  ASSERT_GT(wa.size(), 20u) << where;
  ASSERT_TRUE(wa == wb) << "wall springs differ, " << where;
}

// Every dataset of the state, the list's included: what a checkpoint holds.
void expect_same_state(const hd::EngineState& a, const hd::EngineState& b, const std::string& where,
                       std::size_t min_springs = 500) {
  ASSERT_NO_FATAL_FAILURE(expect_same_grains(a, b, where, min_springs));
  EXPECT_EQ(a.step, b.step) << where;
  EXPECT_EQ(a.time, b.time) << where;
  EXPECT_EQ(a.rebuilds, b.rebuilds) << where;
  EXPECT_EQ(a.ref_x, b.ref_x) << where;
  EXPECT_EQ(a.ref_y, b.ref_y) << where;
  EXPECT_EQ(a.ref_z, b.ref_z) << where;
  EXPECT_EQ(a.offsets, b.offsets) << where;
  EXPECT_EQ(a.partners, b.partners) << where;
  EXPECT_EQ(a.pair_shear, b.pair_shear) << where;
  EXPECT_EQ(a.wall_particle, b.wall_particle) << where;
  EXPECT_EQ(a.wall_index, b.wall_index) << where;
  EXPECT_EQ(a.wall_shear, b.wall_shear) << where;
}

std::string label(const Outcome& o) {
  return std::to_string(o.ranks) + " ranks x " + std::to_string(o.threads) + " threads";
}

}  // namespace

TEST(Slabs, CutsAtQuantilesAndInnerSlabsAtLeastTheReach) {
  std::vector<double> z;
  for (int k = 0; k < 900; ++k) z.push_back(k < 600 ? 0.001 * k : 0.6 + 0.01 * (k - 600));  // dense below
  const dm::Slabs s = dm::choose_slabs(z, 3, 0.05);
  ASSERT_EQ(s.ranks(), 3);
  std::vector<int> count(3, 0);
  for (double v : z) ++count[static_cast<std::size_t>(s.owner(v))];
  EXPECT_EQ(count[0], 300);
  EXPECT_EQ(count[1], 300);
  EXPECT_EQ(count[2], 300);
  // A reach wider than the quantiles' middle slab (0.3 m): the middle slab is widened to it.
  const dm::Slabs wide = dm::choose_slabs(z, 3, 0.4);
  EXPECT_GE(wide.cuts[2] - wide.cuts[1], 0.4);
  EXPECT_EQ(wide.owner(-1.0), 0);
  EXPECT_EQ(wide.owner(1e9), 2);
}

// Bad input: more ranks than slabs of the interaction range fit in the grains' span.
TEST(Slabs, TooManyRanksForTheDomainIsAnErrorWithTheNumbers) {
  std::vector<double> z;
  for (int k = 0; k <= 100; ++k) z.push_back(0.001 * k);  // 0.1 m
  try {
    dm::choose_slabs(z, 5, 0.04);  // 3 inner slabs of 0.04 m need 0.12 m
    FAIL() << "no error";
  } catch (const dm::DomainError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("5 ranks cannot hold this domain"), std::string::npos) << m;
    EXPECT_NE(m.find("0.1 m"), std::string::npos) << m;
    EXPECT_NE(m.find("0.04 m"), std::string::npos) << m;
    EXPECT_NE(m.find("at most 3 ranks"), std::string::npos) << m;
  }
  EXPECT_NO_THROW(dm::choose_slabs(z, 3, 0.04));
}

// 2000 steps of the small silo: on all the world's ranks (1, 2 or 3: CTest runs each) with 1 and 2
// threads each, and on 1 rank, the gathered state is the same bits, lists included (all ranks
// rebuild together); and its grains and springs are the bits of one engine on 2 threads (whose
// list was rebuilt on other steps: it decides two steps back), the reference every world size is
// held to. Boundary pairs are held by both of their ranks, one history each, and both are the
// same bits.
TEST(Decomposition, SameBitsOnAnyRankAndThreadCount) {
  std::vector<Outcome> runs;
  const int world = std::min(3, world_size());
  for (int threads : {1, 2}) runs.push_back(run_decomposed(world, threads, 700, 2000));
  if (world > 1) runs.push_back(run_decomposed(1, 1, 700, 2000));
  hd::EngineState alone;
  if (world_rank() == 0) alone = run_alone(2, 700, 2000);
  sleeping_barrier();
  if (world_rank() != 0) return;
  const Outcome& base = runs.front();
  ASSERT_EQ(base.state.step, 2000);
  ASSERT_GT(base.state.rebuilds, 10);
  for (const Outcome& o : runs) {
    ASSERT_NO_FATAL_FAILURE(expect_same_state(o.state, base.state, label(o) + " against " + label(base)));
    ASSERT_NO_FATAL_FAILURE(expect_same_grains(o.state, alone, label(o) + " against one engine on 2 threads"));
    EXPECT_EQ(o.counts.mismatched, 0u) << label(o);
    if (o.ranks > 1) EXPECT_GT(o.counts.duplicates, 20u) << label(o) << ": too few boundary pairs to test";
    else EXPECT_EQ(o.counts.duplicates, 0u);
  }
}

// Grains moved by hand across two boundaries at once: the bottom of the pile, contacts and all,
// lifted above the top of the column. At the next rebuild the cuts move and those grains go from
// the bottom rank straight to the top one with their springs: the same bits as one engine moving
// them.
TEST(Decomposition, GrainsCrossingTwoBoundariesAtOneRebuildMigrateWithTheirHistory) {
  auto lift = [](hd::Engine& e) {
    for (std::size_t i = 0; i < e.particles.n_owned; ++i)
      if (e.particles.z(i) < 0.04) e.particles.z(i) += 0.65;
  };
  const Outcome o = run_decomposed(std::min(3, world_size()), 1, 1000, 1300, lift);
  hd::EngineState alone;
  if (world_rank() == 0) alone = run_alone(2, 1000, 1300, lift);
  sleeping_barrier();
  if (world_rank() != 0) return;
  ASSERT_NO_FATAL_FAILURE(expect_same_grains(o.state, alone, label(o) + " after the lift", 100));
  if (o.ranks >= 3) {
    EXPECT_GT(o.jumps, 50u) << "the lifted grains should go from rank 0 straight to rank 2";
  }
  if (o.ranks >= 2) {
    EXPECT_GT(o.migrated, o.jumps);
  }
  // The lifted cluster kept contacts with springs among its grains.
  std::size_t lifted_springs = 0;
  const auto springs = springs_by_id(alone);
  for (const auto& [key, v] : springs) {
    const auto it = std::lower_bound(alone.particles.id.begin(), alone.particles.id.end(), key.first);
    lifted_springs += alone.particles.z(static_cast<std::size_t>(it - alone.particles.id.begin())) > 0.62 ? 1 : 0;
  }
  EXPECT_GT(lifted_springs, 50u);
}

// A run of 700 steps on 2 ranks (1 in a world of 1), gathered as a checkpoint would be, broadcast
// and taken up by every rank of the world: the next 700 steps go on without a rebuild of their
// own and end in the same state, every dataset, as 1400 steps without the restart.
TEST(Decomposition, ARunRestartedOnAnotherRankCountContinuesBitForBit) {
  const int from = std::min(2, world_size()), to = world_size();
  const Outcome half = run_decomposed(from, 1, 300, 700);
  const hd::EngineState whole = dm::broadcast_state(half.state, MPI_COMM_WORLD, 0);
  hd::EngineState resumed;
  std::int64_t rebuilds_at_restart = whole.rebuilds;
  {
    hd::Engine e = make_silo();  // walls and settings; the grains come from the state
    dm::MpiHalo halo(MPI_COMM_WORLD, e.settings.skin);
    e.set_halo(&halo);
    e.set_threads(2);
    e.import_state(halo.take_share(whole));
    e.run(700);
    resumed = dm::gather_state(e, MPI_COMM_WORLD, 0);
  }
  const Outcome straight = run_decomposed(1, 2, 300, 1400);
  if (world_rank() != 0) return;
  ASSERT_TRUE(whole.ready);
  ASSERT_EQ(whole.step, 700);
  ASSERT_GT(resumed.rebuilds, rebuilds_at_restart) << "no rebuild after the restart: migration untested";
  ASSERT_NO_FATAL_FAILURE(expect_same_state(resumed, straight.state,
                                            "restarted from " + std::to_string(from) + " ranks on " + std::to_string(to), 100));
}

// A state taken up without its forces (as `initial.state` does: import, then invalidate_forces):
// its list's springs go to the ranks with their rows and the first rebuild carries them, as one
// engine's first rebuild does.
TEST(Decomposition, AStateTakenUpWithoutForcesKeepsItsSprings) {
  const Outcome half = run_decomposed(std::min(2, world_size()), 1, 300, 700);
  hd::EngineState whole = dm::broadcast_state(half.state, MPI_COMM_WORLD, 0);
  whole.ready = false;
  hd::EngineState taken;
  {
    hd::Engine e = make_silo();
    dm::MpiHalo halo(MPI_COMM_WORLD, e.settings.skin);
    e.set_halo(&halo);
    e.import_state(halo.take_share(whole));
    e.run(300);
    taken = dm::gather_state(e, MPI_COMM_WORLD, 0);
  }
  hd::EngineState alone;
  if (world_rank() == 0) {
    hd::Engine e = make_silo();
    e.set_threads(2);
    e.import_state(whole);
    e.invalidate_forces();
    e.run(300);
    alone = hd::merge_pieces({hd::piece_of(e.export_state())});
  }
  sleeping_barrier();
  if (world_rank() != 0) return;
  ASSERT_NO_FATAL_FAILURE(expect_same_grains(taken, alone, "taken up without forces on " + std::to_string(world_size()) + " ranks", 100));
}
