#pragma once
// Slabs along the column axis (z): rank r owns the grains with cuts[r] <= z < cuts[r + 1] (cuts[0]
// = -inf, cuts[ranks] = +inf). The cuts sit at the quantiles of the grains' heights, so every rank
// owns about as many grains (the work follows the grains in a silo, dense below, sparse above). A
// pair reaches across at most one cut when every inner slab is at least the interaction range
// thick (2 r_max + skin), so ghosts come only from the two neighbours; cuts closer than that are
// moved up, and a rank count whose inner slabs cannot all be that thick is refused. No MPI here.
#include <vector>

#include "hourglass/core/error.hpp"

namespace hourglass::domain {

// A decomposition that cannot work (too many ranks for the domain), with the numbers: bad input
// (`hourglass run` exits with status 2).
class DomainError : public ConfigError {
 public:
  using ConfigError::ConfigError;
};

struct Slabs {
  std::vector<double> cuts;  // ranks + 1
  int ranks() const { return static_cast<int>(cuts.size()) - 1; }
  // The rank owning height z.
  int owner(double z) const;
};

// The slabs of `ranks` ranks for grains at heights `z` (sorted ascending; every rank passes the
// same values and gets the same cuts) and an interaction range `reach` [m].
Slabs choose_slabs(const std::vector<double>& sorted_z, int ranks, double reach);

}  // namespace hourglass::domain
