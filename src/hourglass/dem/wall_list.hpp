#pragma once
// The [[wall]] entries of a run deck: walls given as data (docs/config_run.md, "[[wall]]"). Each
// entry has a `type` (plane, cylinder, cone, orifice, slit, mesh) and the keys of that type; a mesh
// is an STL file (io/stl.hpp), its path relative to the deck, scaled then translated.
#include <string>
#include <vector>

#include "hourglass/dem/wall_set.hpp"

namespace hourglass {
class ConfigSection;
}

namespace hourglass::dem {

struct WallSpec {
  Wall wall;               // the geometry; for a mesh only its kind
  std::string name;
  std::string material;    // its [[material]] ("": contact.wall_material); `where` it was given
  std::string material_where;
  std::string mesh_file;   // resolved against the deck's directory
  double scale = 1.0;
  double translate[3] = {0, 0, 0};
};

// Reads every [[wall]] entry of `root` (with its unit and range; throws ConfigError naming the
// key). Mesh files are read here too, so a missing or malformed STL is an error of the deck.
std::vector<WallSpec> parse_wall_list(const ConfigSection& root, const std::string& deck_path);

// The mesh of a mesh entry: its STL read, scaled and translated. Throws IoError / Error.
TriangleMesh load_mesh(const WallSpec& spec);

// Appends the walls of `specs` to `set` (reading the STL files of mesh walls).
void add_walls(WallSet& set, const std::vector<WallSpec>& specs);

}  // namespace hourglass::dem
