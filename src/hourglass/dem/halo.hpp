#pragma once
// What the engine needs from a domain decomposition (domain/ implements it over MPI): the engine
// owns the grains [0, n_owned) of its domain and holds copies (ghosts) of the neighbours' grains
// within reach of it. With a halo set, Engine::run exchanges the ghosts' motion after every drift,
// moves grains between domains at list rebuilds (their contact history with them), and takes the
// rebuild decision and the exact-sum quanta from values reduced over all domains, so that every
// domain steps alike. Every domain calls these in the same order (they are collective).
#include <cstdint>
#include <vector>

#include "hourglass/dem/neighbor_list.hpp"
#include "hourglass/dem/particles.hpp"

namespace hourglass::dem {

class Halo {
 public:
  virtual ~Halo() = default;
  // The largest of every domain's value, and whether any domain's flag is set.
  virtual double max_all(double local) = 0;
  virtual bool any_all(bool local) = 0;
  // A rebuild, 1: the domains' new extents from the owned grains' positions now; returns the owned
  // grains that leave this domain (indices).
  virtual std::vector<std::uint32_t> plan_migration(const ParticleStore& p) = 0;
  // 2: the leaving grains (with `leaving`, their histories, in plan order) go to their new
  // domains; the old ghosts are dropped, the arrivals appended as owned grains, then the new
  // ghosts; returns the arrivals' histories.
  virtual std::vector<GrainHistory> migrate(ParticleStore& p, const std::vector<GrainHistory>& leaving) = 0;
  // 3: after the list build sorted the owned grains: where the grains the neighbours get copies
  // of now are.
  virtual void ghosts_placed(const ParticleStore& p) = 0;
  // Every step after the drift: the ghosts' positions, velocities and spins from their owners.
  virtual void update_ghosts(ParticleStore& p) = 0;
};

}  // namespace hourglass::dem
