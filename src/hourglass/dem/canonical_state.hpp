#pragma once
// The engine's state in a form that does not depend on how the grains are split among domains or
// ordered in memory: the grains in id order, the list's pairs each once, in the rows of the lower
// index, springs pointing from it (zeros as +0), wall candidates by (grain, wall, slot). Each
// domain gives its piece (its owned grains and their list rows, by id); merging the pieces of every
// domain gives the same EngineState bits for any decomposition whose domains rebuilt together
// (domain/: gathered checkpoints). A single engine's state is one piece.
#include <cstdint>
#include <vector>

#include "hourglass/dem/engine.hpp"

namespace hourglass::dem {

struct StatePiece {
  // The scalars of EngineState (every domain has the same).
  double time = 0.0, time_origin = 0.0;
  std::int64_t step = 0, step_origin = 0, rebuilds = 0;
  bool ready = false, rebuild_pending = false;
  ParticleStore grains;  // owned grains only
  std::vector<double> ref_x, ref_y, ref_z;  // empty when the list is not of these grains
  // The list's entries of the owned grains' rows, by id, the spring from `pair_a` towards `pair_b`.
  std::vector<std::int64_t> pair_a, pair_b;
  std::vector<double> pair_spring;  // kHistoryWidth per entry
  std::vector<std::int64_t> wall_id;
  std::vector<std::int32_t> wall_index, wall_slot;
  std::vector<double> wall_spring;  // kHistoryWidth per candidate
};

// The piece of a state: its owned grains [0, n_owned) and their rows.
StatePiece piece_of(const EngineState& s);
// The canonical state of all pieces. A pair held by two pieces (a boundary pair, in both domains'
// lists) is kept once; `duplicates`, when given, counts those, and `mismatched` those whose two
// springs differ (should be none: both domains evaluate the pair to the same bits).
EngineState merge_pieces(const std::vector<StatePiece>& pieces, std::size_t* duplicates = nullptr,
                         std::size_t* mismatched = nullptr);

}  // namespace hourglass::dem
