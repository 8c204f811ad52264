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
//   primitive walls: LIGGGHTS primitive walls (`fix ID all wall/gran ... primitive type T zcylinder
//           R c1 c2 store_force yes`) have no local compute; `store_force yes` keeps each atom's
//           force from the wall in `fix property/atom force_ID`, which the atoms dump holds as
//           columns f_force_ID[1] f_force_ID[2] f_force_ID[3]. Each atom that touches the wall
//           (distance from the surface <= radius) and has a non-zero force there gives one wall
//           contact, at the wall's nearest point (from the geometry given here). LIGGGHTS keeps
//           an atom's last force after it leaves the wall: forces of atoms that do not touch are
//           stale and dropped (counted in warnings()). Needs the pairs file too.
// Every file may be gzip-compressed (detected by its magic bytes, as LAMMPS writes `dump ... .gz`).
// A compute writes its values in a fixed order whatever the order of its keywords: pos (6), vel (6),
// id (3), force (3), force_normal (3), force_tangential (3), torque (3), history (n), contactArea (1),
// delta (1), contactPoint (3) (checked against LIGGGHTS 3.8). The dump's "ITEM: ENTRIES" header
// names the compute columns it holds (c_ID[k]); any subset, in any order, is read.
// Every malformed line is an IoError "<file>:<line>: <what>"; nothing is skipped.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "hourglass/core/snapshot.hpp"

namespace hourglass {

// A LIGGGHTS primitive wall, as given to its `fix wall/gran ... primitive type T <style> <args>`.
struct PrimitiveWall {
  std::string fix_id;      // ID of the fix wall/gran: columns f_force_<fix_id>[1..3] (or f_<fix_id>[k])
  std::string style;       // xplane, yplane, zplane, xcylinder, ycylinder, zcylinder
  double position = 0.0;   // planes: the plane's coordinate [m]
  double radius = 0.0;     // cylinders [m]
  double c1 = 0.0, c2 = 0.0;  // cylinders: the axis's coordinates on the other two axes, in x y z order [m]
};
// Wall index of primitive wall k in Snapshot::wall_contacts (mesh walls keep their mesh index).
constexpr std::int32_t kPrimitiveWallIndexBase = 1000;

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
  std::vector<PrimitiveWall> primitive_walls;  // wall k: index kPrimitiveWallIndexBase + k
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
  // What was read but not used (stale primitive-wall forces; wall-force columns of walls not
  // described in primitive_walls), one line each; for the output's metadata.
  std::vector<std::string> warnings() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// All frames of a dump at once (tests and small data).
std::vector<Snapshot> read_liggghts_dump(const LiggghtsDumpOptions& options);

}  // namespace hourglass
