#pragma once
// The whole state of a decomposed run in one place: every rank's piece (dem/canonical_state.hpp)
// sent to one rank and merged there into the canonical EngineState, the same bits on any number
// of ranks; a checkpoint of it is written by that rank alone, in the single-engine format.
#include <cstddef>

#include <mpi.h>

#include "hourglass/dem/canonical_state.hpp"
#include "hourglass/dem/engine.hpp"

namespace hourglass::domain {

struct GatherCounts {
  std::size_t duplicates = 0;  // boundary pairs held by both ranks
  std::size_t mismatched = 0;  // of those, pairs whose two springs differ
};

// On `root`: the merged state (and, with `counts`, what the merge found); elsewhere an empty state.
// Collective.
dem::EngineState gather_state(const dem::Engine& engine, MPI_Comm comm, int root = 0, GatherCounts* counts = nullptr);

// `whole` of `root` (a state without ghosts: a gathered one, or a checkpoint's) on every rank, in
// canonical form. Collective.
dem::EngineState broadcast_state(const dem::EngineState& whole, MPI_Comm comm, int root = 0);

}  // namespace hourglass::domain
