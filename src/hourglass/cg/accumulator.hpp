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
