#include "hourglass/dem/wall_list.hpp"

#include <cmath>
#include <filesystem>

#include <fmt/format.h>

#include "hourglass/core/error.hpp"
#include "hourglass/io/config.hpp"
#include "hourglass/io/stl.hpp"

namespace hourglass::dem {

namespace {

// A list of exactly n numbers.
std::vector<double> numbers(const ConfigSection& s, const char* key, std::vector<double> fallback, Range range,
                            const char* unit) {
  const std::size_t n = fallback.size();
  std::vector<double> v = s.number_list(key, fallback, range, unit);
  if (v.size() != n) throw ConfigError(fmt::format("{} has {} numbers; give {}", s.where(key), v.size(), n));
  return v;
}

void read_center(const ConfigSection& s, Wall& w) {
  const auto c = numbers(s, "center", {0.0, 0.0}, Range::any(), "m");
  w.origin[0] = c[0];
  w.origin[1] = c[1];
}

void read_z_range(const ConfigSection& s, Wall& w) {
  w.lo[2] = s.required_length("z_min", Range::any());
  w.hi[2] = s.required_length("z_max", Range::any());
  if (!(w.hi[2] > w.lo[2]))
    throw ConfigError(fmt::format("{} = {:g} m must exceed z_min = {:g} m", s.where("z_max"), w.hi[2], w.lo[2]));
}

}  // namespace

std::vector<WallSpec> parse_wall_list(const ConfigSection& root, const std::string& deck_path) {
  std::vector<WallSpec> out;
  const std::filesystem::path base = std::filesystem::path(deck_path).parent_path();
  const Range pos = Range::positive(), nonneg = Range::non_negative();
  for (const ConfigSection& s : root.section_list("wall")) {
    WallSpec spec;
    Wall& w = spec.wall;
    const std::string type = s.required_string("type", {"plane", "cylinder", "cone", "orifice", "slit", "mesh"});
    std::string name;
    if (type == "plane") {
      w.kind = WallKind::plane;
      const auto p = numbers(s, "point", {0.0, 0.0, 0.0}, Range::any(), "m");
      const auto n = numbers(s, "normal", {0.0, 0.0, 1.0}, Range::any(), "(direction)");
      const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      if (!(len > 0.0)) throw ConfigError(fmt::format("{} is the zero vector", s.where("normal")));
      for (int k = 0; k < 3; ++k) {
        w.origin[k] = p[k];
        w.normal[k] = n[k] / len;
      }
      name = fmt::format("plane through ({:g}, {:g}, {:g}) m, normal ({:g}, {:g}, {:g})", p[0], p[1], p[2], w.normal[0],
                         w.normal[1], w.normal[2]);
    } else if (type == "cylinder") {
      w.kind = WallKind::cylinder;
      read_center(s, w);
      w.radius = s.required_length("radius", pos);
      read_z_range(s, w);
      name = fmt::format("cylinder of radius {:g} m around x = {:g}, y = {:g} m, z from {:g} to {:g} m", w.radius,
                         w.origin[0], w.origin[1], w.lo[2], w.hi[2]);
    } else if (type == "cone") {
      w.kind = WallKind::cone;
      read_center(s, w);
      read_z_range(s, w);
      w.radius = s.required_length("radius_bottom", nonneg);
      if (s.has("radius_top") == s.has("half_angle"))
        throw ConfigError(fmt::format("{}: give radius_top or half_angle (one of them)", s.where("type")));
      if (s.has("radius_top")) {
        w.radius_top = s.required_length("radius_top", nonneg);
      } else {
        const double a = s.required_number("half_angle", Range{0.0, 90.0, true, true}, "deg");
        w.radius_top = w.radius + (w.hi[2] - w.lo[2]) * std::tan(a * M_PI / 180.0);
      }
      if (w.radius == 0.0 && w.radius_top == 0.0)
        throw ConfigError(fmt::format("{}: a cone of zero radius at both ends", s.where("type")));
      name = fmt::format("cone around x = {:g}, y = {:g} m: radius {:g} m at z = {:g} m to {:g} m at z = {:g} m",
                         w.origin[0], w.origin[1], w.radius, w.lo[2], w.radius_top, w.hi[2]);
    } else if (type == "orifice") {
      w.kind = WallKind::orifice_plane;
      read_center(s, w);
      w.origin[2] = s.required_length("z", Range::any());
      w.hole = s.length("radius", 0.0, nonneg);
      w.open = true;
      name = fmt::format("plane z = {:g} m with a circular hole of radius {:g} m around x = {:g}, y = {:g} m",
                         w.origin[2], w.hole, w.origin[0], w.origin[1]);
    } else if (type == "slit") {
      w.kind = WallKind::slit_plane;
      w.origin[0] = s.length("x", 0.0, Range::any());
      w.origin[2] = s.required_length("z", Range::any());
      w.hole = s.required_length("half_width", nonneg);
      w.open = true;
      name = fmt::format("plane z = {:g} m with a slit |x - {:g}| < {:g} m", w.origin[2], w.origin[0], w.hole);
    } else {
      w.kind = WallKind::mesh;
      const std::filesystem::path file = s.required_string("file");
      spec.mesh_file = (file.is_absolute() ? file : base / file).string();
      spec.scale = s.number("scale", 1.0, pos, "(dimensionless)");
      const auto t = numbers(s, "translate", {0.0, 0.0, 0.0}, Range::any(), "m");
      for (int k = 0; k < 3; ++k) spec.translate[k] = t[k];
      try {
        const TriangleMesh m = load_mesh(spec);
        name = fmt::format("mesh {} ({} triangles)", file.string(), m.size());
      } catch (const Error& e) {
        throw ConfigError(fmt::format("{}: {}", s.where("file"), e.what()));
      }
    }
    spec.name = s.string("name", name);
    if (s.has("material")) {
      spec.material = s.string("material", "");
      spec.material_where = s.where("material");
    }
    out.push_back(std::move(spec));
  }
  return out;
}

TriangleMesh load_mesh(const WallSpec& spec) {
  const StlMesh stl = read_stl(spec.mesh_file);
  std::vector<Triangle> tris(stl.triangles());
  for (std::size_t t = 0; t < tris.size(); ++t)
    for (int v = 0; v < 3; ++v)
      for (int k = 0; k < 3; ++k)
        tris[t].v[v][k] = spec.scale * stl.vertices[9 * t + 3 * static_cast<std::size_t>(v) + static_cast<std::size_t>(k)] +
                          spec.translate[k];
  // STL coordinates are float32 (binary) or written from them (ASCII): 6e-8 relative.
  return TriangleMesh(std::move(tris), spec.mesh_file, 6e-8);
}

void add_walls(WallSet& set, const std::vector<WallSpec>& specs) {
  for (const WallSpec& s : specs) {
    if (s.wall.kind == WallKind::mesh) set.add_mesh(load_mesh(s), s.name);
    else set.add(s.wall, s.name);
  }
}

}  // namespace hourglass::dem
