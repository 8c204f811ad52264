#pragma once
// The engine's halo (dem/halo.hpp) over MPI: slabs along z (slabs.hpp), one rank each. At a list
// rebuild the cuts move to the quantiles of the grains' heights, every grain goes to the rank of
// its slab (from any rank to any: one all-to-all) with its contact history, and each rank sends its
// neighbours copies of its grains within the interaction range of their slabs (all of a grain's
// fields, once). Every step after that only the copies' positions, velocities and spins travel,
// to the two neighbours. Every rank holds every wall (the engine's, as it is).
#include <cstdint>
#include <vector>

#include <mpi.h>

#include "hourglass/dem/engine.hpp"
#include "hourglass/dem/halo.hpp"
#include "hourglass/domain/slabs.hpp"

namespace hourglass::domain {

class MpiHalo final : public dem::Halo {
 public:
  // `skin`: the engine's Verlet skin [m] (with the largest radius it sets the interaction range).
  MpiHalo(MPI_Comm comm, double skin);

  int rank() const { return rank_; }
  int ranks() const { return ranks_; }
  const Slabs& slabs() const { return slabs_; }
  double reach() const { return reach_; }
  // Bytes and messages this rank sent since the last reset (ghost updates and migrations).
  // jumps: grains that went to a rank two or more slabs away (cuts moved past them).
  struct Traffic { std::uint64_t bytes = 0, messages = 0, migrated = 0, jumps = 0; };
  const Traffic& traffic() const { return traffic_; }

  // This rank's share of a whole state (every rank passes the same: a checkpoint of any number of
  // ranks, or of one engine, read and broadcast): the grains of its slab, cut at the quantiles of
  // the heights at the state's last list build, then copies of the neighbours' grains within
  // reach of it, and the list's rows of its grains, so that the run goes on without a rebuild, as
  // it would have. Without forces (not ready) the list's rows still go along and the first
  // rebuild carries their springs; without a list: the grains of the slab, to be rebuilt. Sets
  // the ghost exchange up; import the result into the engine whose halo this is.
  dem::EngineState take_share(const dem::EngineState& whole);

  double max_all(double local) override;
  bool any_all(bool local) override;
  std::vector<std::uint32_t> plan_migration(const dem::ParticleStore& p) override;
  std::vector<dem::GrainHistory> migrate(dem::ParticleStore& p, const std::vector<dem::GrainHistory>& leaving) override;
  void ghosts_placed(const dem::ParticleStore& p) override;
  void update_ghosts(dem::ParticleStore& p) override;

 private:
  MPI_Comm comm_;
  int rank_ = 0, ranks_ = 1;
  double skin_;
  double reach_ = 0.0;
  Slabs slabs_;
  std::vector<std::uint32_t> leaving_;  // the owned grains that leave at this rebuild
  std::vector<int> destination_;       // the rank each goes to
  // The copies this rank sends its lower and upper neighbour (ids until ghosts_placed, then
  // indices), and how many it gets from each (its ghosts: lower's first, then upper's).
  std::vector<std::int64_t> send_id_[2];
  std::vector<std::uint32_t> send_index_[2];
  std::size_t recv_count_[2] = {0, 0};
  std::vector<double> send_buf_[2], recv_buf_[2];
  Traffic traffic_;
};

}  // namespace hourglass::domain
