#pragma once
// Reader for LIGGGHTS / LAMMPS text dumps, one frame at a time, into hourglass::Snapshot:
//   atoms:  `dump custom` with (at least) id x y z vx vy vz radius mass; omegax omegay omegaz are
//           optional (all three or none); xs/ys/zs (scaled) or xu/yu/zu (unwrapped) are accepted for
//           x/y/z; diameter for radius. Columns are found from the "ITEM: ATOMS" header.
//   pairs:  optional `dump local` of `compute pair/gran/local` (LIGGGHTS): each pair once, the force
//           on the first particle from the second. The branch vector r_i - r_j is computed from the
//           atom positions (minimum image on periodic axes).
//   walls:  optional `dump local` of `compute wall/gran/local` (mesh walls): wall point, particle,
//           mesh index (-> wall index), force on the particle. Needs the pairs file too.
// A compute writes its values in a fixed order whatever the order of its keywords: pos (6), vel (6),
// id (3), force (3), force_normal (3), force_tangential (3), torque (3), history (n), contactArea (1),
// delta (1), contactPoint (3) (checked against LIGGGHTS 3.8). The dump's "ITEM: ENTRIES" header
// names the compute columns it holds (c_ID[k]); any subset, in any order, is read.
// Every malformed line is an IoError "<file>:<line>: <what>"; nothing is skipped.
#include <memory>
#include <string>
#include <vector>

#include "hourglass/core/snapshot.hpp"

namespace hourglass {

struct LiggghtsDumpOptions {
  std::string atoms_path;
  std::string pairs_path;  // empty: no contacts (Snapshot::has_contacts = false)
  std::string walls_path;  // empty: no wall contacts
  // The keywords given to `compute pair/gran/local` / `compute wall/gran/local` (any order).
  std::vector<std::string> pair_keywords = {"pos", "id", "force", "contactPoint"};
  std::vector<std::string> wall_keywords = {"pos", "id", "force"};
  int history_values = 3;  // values of the `history` keyword (3 for tangential history)
  // [s]. Snapshot time = step * timestep, unless the dump has "ITEM: TIME" (LAMMPS
  // dump_modify time yes). Must be > 0 when the dump has no time.
  double timestep = 0.0;
};

class LiggghtsDumpReader {
 public:
  explicit LiggghtsDumpReader(const LiggghtsDumpOptions& options);  // opens the files
  ~LiggghtsDumpReader();
  LiggghtsDumpReader(const LiggghtsDumpReader&) = delete;
  LiggghtsDumpReader& operator=(const LiggghtsDumpReader&) = delete;

  // Reads the next frame into `out` (its arrays' capacity is reused). False at the end of the
  // atoms file; then the contact files must be at their end too.
  bool next(Snapshot& out);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// All frames of a dump at once (tests and small data).
std::vector<Snapshot> read_liggghts_dump(const LiggghtsDumpOptions& options);

}  // namespace hourglass
