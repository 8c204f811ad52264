#pragma once
// The coarse-graining engine's entry point: feed snapshots one at a time (memory does not grow
// with their number), then read the time-averaged fields.
//
//   cg::Settings s; s.width = r_p; s.grid = cg::GridSpec::axisymmetric(...);
//   cg::Accumulator acc(s);
//   for (const auto& file : files) acc.add(read_snapshot_file(file));
//   cg::FieldSet fields = acc.result();
//
// A snapshot's contacts are used when settings.fields.contact_stress is set; a snapshot without
// contacts (has_contacts == false) is then an error. Contacts refer to particles by id; an id
// absent from the snapshot is an error.
#include <cstddef>
#include <memory>
#include <vector>

#include "hourglass/cg/fieldset.hpp"
#include "hourglass/cg/settings.hpp"
#include "hourglass/core/snapshot.hpp"

namespace hourglass::cg {

class Accumulator {
 public:
  explicit Accumulator(Settings settings);  // validates the settings (ConfigError)
  ~Accumulator();
  Accumulator(Accumulator&&) noexcept;
  Accumulator& operator=(Accumulator&&) noexcept;

  void add(const Snapshot& snap);

  // One snapshot's contribution, computed once and added to several accumulators whose settings
  // differ at most in block_size (a whole-run average and per-block ones): add(sample(s)) is
  // add(s). sample() does not add anything itself.
  struct Sample {
    double time = 0.0;
    std::vector<double> raw;  // per point, per raw channel
  };
  Sample sample(const Snapshot& snap);
  void add(const Sample& sample);

  // Everything added so far, for checkpoints: an accumulator of the same settings that restores
  // it continues bit for bit. An empty vector restores as zeros.
  struct State {
    std::size_t snapshots = 0, in_block = 0, blocks = 0;  // added; in the open block; complete blocks
    double time_first = 0.0, time_last = 0.0;
    std::vector<double> total, block;           // raw sums over all snapshots, over the open block
    std::vector<double> block_sum, block_sumsq;  // sums of the complete blocks' derived values and squares
  };
  State state() const;
  void restore(const State& state);  // throws Error when the sizes or counts do not fit the settings

  std::size_t snapshots() const;
  const Settings& settings() const;
  // Time averages and standard errors of everything added so far (callable repeatedly).
  FieldSet result() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// One snapshot, coarse-grained: Accumulator(settings).add(snap).result().
FieldSet coarse_grain(const Settings& settings, const Snapshot& snap);

}  // namespace hourglass::cg
