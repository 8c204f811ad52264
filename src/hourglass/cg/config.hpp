#pragma once
// Reading cg::Settings from a validated TOML section (io/config.hpp). Keys, units and ranges are
// documented in docs/cg.md and examples/cg_*.toml:
//   [kernel]   type = "gaussian" | "lucy", width [m] > 0, cutoff [1] in [1, 10]
//   [grid]     kind = "cartesian" | "planar" | "axisymmetric" | "line"
//              per axis <a>_min, <a>_max [m], and <a>_points [1] or spacing [m] (see docs)
//   [fields]   momentum, kinetic_stress, contact_stress (booleans),
//              axisymmetric_kinetic = "exact" | "ring_velocity"
//   [statistics] blocks [1] (split the snapshots into this many blocks) or block_size
#include "hourglass/cg/settings.hpp"
#include "hourglass/io/config.hpp"

namespace hourglass::cg {

// Reads [kernel], [grid], [fields] from `root`; `n_snapshots` turns statistics.blocks into a
// block size. Throws ConfigError naming the key and its allowed range.
Settings settings_from_config(const ConfigSection& root, std::size_t n_snapshots);

}  // namespace hourglass::cg
