// Fuzz target: the LIGGGHTS/LAMMPS dump reader (io/liggghts_dump).
// Input: the atoms dump, then optionally a line "%%" and the pair/gran/local dump, then another
// "%%" and the wall/gran/local dump (the compute keywords of tests/data/liggghts_small). Every
// frame is read. Expected: frames of finite numbers or an IoError; anything else is a finding.
#include "fuzz_util.hpp"
#include "hourglass/core/error.hpp"
#include "hourglass/io/liggghts_dump.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto parts = fuzz::split_parts(fuzz::as_text(data, size), 3);
  hourglass::LiggghtsDumpOptions options;
  options.atoms_path = fuzz::write_input("atoms.dump", parts[0]);
  if (parts.size() > 1) options.pairs_path = fuzz::write_input("pairs.dump", parts[1]);
  if (parts.size() > 2) options.walls_path = fuzz::write_input("walls.dump", parts[2]);
  options.timestep = 1e-6;
  try {
    hourglass::LiggghtsDumpReader reader(options);
    hourglass::Snapshot s;
    while (reader.next(s)) fuzz::require_finite(s);
  } catch (const hourglass::Error& e) {
    fuzz::rejected(e);
  }
  return 0;
}
