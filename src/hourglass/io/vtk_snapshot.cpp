#include "hourglass/io/vtk_snapshot.hpp"

#include <cmath>
#include <filesystem>
#include <limits>
#include <unordered_map>

#include <fmt/format.h>

#include "hourglass/core/error.hpp"
#include "hourglass/io/snapshot_file.hpp"

namespace hourglass {

namespace fs = std::filesystem;

namespace {

std::string vtk_name(const char* kind, std::int64_t step) { return fmt::format("{}_{:012d}.vtp", kind, step); }

// force . (a - b) / |a - b|; NaN where a = b (no direction).
double normal_component(const double* force, const double* a, const double* b) {
  const double d[3] = {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
  const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  if (len == 0.0) return std::numeric_limits<double>::quiet_NaN();
  return (force[0] * d[0] + force[1] * d[1] + force[2] * d[2]) / len;
}

}  // namespace

VtkPolyData particles_vtk(const Snapshot& s) {
  VtkPolyData d;
  const std::size_t n = s.size();
  d.points = s.position;
  d.time = s.time;
  d.has_time = true;
  d.verts.connectivity.resize(n);
  d.verts.offsets.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    d.verts.connectivity[k] = static_cast<std::int64_t>(k);
    d.verts.offsets[k] = static_cast<std::int64_t>(k + 1);
  }
  d.point_data.push_back(VtkArray::doubles("velocity", 3, s.velocity));
  if (!s.angular_velocity.empty()) d.point_data.push_back(VtkArray::doubles("angular_velocity", 3, s.angular_velocity));
  d.point_data.push_back(VtkArray::doubles("radius", 1, s.radius));
  d.point_data.push_back(VtkArray::doubles("mass", 1, s.mass));
  d.point_data.push_back(VtkArray::int64s("id", s.id));
  return d;
}

VtkPolyData contacts_vtk(const Snapshot& s) {
  const std::size_t n = s.size();
  std::unordered_map<std::int64_t, std::int64_t> index;
  index.reserve(n);
  for (std::size_t k = 0; k < n; ++k) index.emplace(s.id[k], static_cast<std::int64_t>(k));
  auto at = [&](std::int64_t id, const char* what) {
    const auto it = index.find(id);
    if (it == index.end())
      throw IoError(fmt::format("snapshot at step {}: a {} contact names particle id {}, which the snapshot lacks",
                                s.step, what, id));
    return it->second;
  };
  const PairContacts& p = s.pair_contacts;
  const WallContacts& w = s.wall_contacts;
  const std::size_t m = p.size(), nw = w.size();

  VtkPolyData d;
  d.time = s.time;
  d.has_time = true;
  d.points = s.position;
  d.points.reserve(3 * (n + nw));
  std::vector<double> force, normal;
  std::vector<std::int32_t> kind, wall;
  std::vector<std::int64_t> id_i, id_j;
  force.reserve(3 * (m + nw));
  normal.reserve(m + nw);
  for (std::size_t c = 0; c < m; ++c) {
    const std::int64_t a = at(p.i[c], "pair"), b = at(p.j[c], "pair");
    const double* ra = &s.position[3 * static_cast<std::size_t>(a)];
    const double* rb = &s.position[3 * static_cast<std::size_t>(b)];
    const double* branch = &p.branch[3 * c];
    std::int64_t end = b;
    // Across a periodic boundary the centres are far apart: the line goes to r_i - branch instead.
    const double tol = 1e-9 * (std::fabs(branch[0]) + std::fabs(branch[1]) + std::fabs(branch[2]));
    if (std::fabs(ra[0] - rb[0] - branch[0]) > tol || std::fabs(ra[1] - rb[1] - branch[1]) > tol ||
        std::fabs(ra[2] - rb[2] - branch[2]) > tol) {
      end = static_cast<std::int64_t>(d.n_points());
      for (int k = 0; k < 3; ++k) d.points.push_back(ra[k] - branch[k]);
    }
    d.lines.add({end, a});
    const double zero[3] = {0, 0, 0};
    force.insert(force.end(), &p.force[3 * c], &p.force[3 * c] + 3);
    normal.push_back(normal_component(&p.force[3 * c], branch, zero));
    kind.push_back(0);
    wall.push_back(-1);
    id_i.push_back(p.i[c]);
    id_j.push_back(p.j[c]);
  }
  for (std::size_t c = 0; c < nw; ++c) {
    const std::int64_t a = at(w.id[c], "wall");
    const std::int64_t q = static_cast<std::int64_t>(d.n_points());
    d.points.insert(d.points.end(), &w.point[3 * c], &w.point[3 * c] + 3);
    d.lines.add({a, q});
    force.insert(force.end(), &w.force[3 * c], &w.force[3 * c] + 3);
    normal.push_back(normal_component(&w.force[3 * c], &s.position[3 * static_cast<std::size_t>(a)], &w.point[3 * c]));
    kind.push_back(1);
    wall.push_back(w.wall[c]);
    id_i.push_back(w.id[c]);
    id_j.push_back(-1);
  }
  d.cell_data.push_back(VtkArray::doubles("force", 3, std::move(force)));
  d.cell_data.push_back(VtkArray::doubles("normal_force", 1, std::move(normal)));
  d.cell_data.push_back(VtkArray::int32s("kind", std::move(kind)));
  d.cell_data.push_back(VtkArray::int64s("id_i", std::move(id_i)));
  d.cell_data.push_back(VtkArray::int64s("id_j", std::move(id_j)));
  d.cell_data.push_back(VtkArray::int32s("wall", std::move(wall)));
  return d;
}

void write_vtk_snapshot(const std::string& dir, const Snapshot& snap) {
  const fs::path out = fs::path(dir) / "vtk";
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw IoError(fmt::format("cannot create directory '{}': {}", out.string(), ec.message()));
  write_vtp((out / vtk_name("particles", snap.step)).string(), particles_vtk(snap));
  if (snap.has_contacts) write_vtp((out / vtk_name("contacts", snap.step)).string(), contacts_vtk(snap));
}

void write_vtk_collections(const std::string& dir) {
  std::vector<PvdEntry> particles, contacts;
  std::error_code ec;
  for (const std::string& file : list_snapshot_files(dir)) {
    const SnapshotHeader h = read_snapshot_header(file);
    for (auto [kind, list] : {std::pair{"particles", &particles}, std::pair{"contacts", &contacts}}) {
      const std::string rel = "vtk/" + vtk_name(kind, h.step);
      if (fs::exists(fs::path(dir) / rel, ec)) list->push_back({h.time, rel});
    }
  }
  if (!particles.empty()) write_pvd((fs::path(dir) / "particles.pvd").string(), particles);
  if (!contacts.empty()) write_pvd((fs::path(dir) / "contacts.pvd").string(), contacts);
}

void remove_vtk_outputs(const std::string& dir) {
  std::error_code ec;
  for (const char* name : {"particles.pvd", "contacts.pvd", "walls.vtp"}) fs::remove(fs::path(dir) / name, ec);
  const fs::path vtk = fs::path(dir) / "vtk";
  if (!fs::is_directory(vtk, ec)) return;
  std::vector<fs::path> stale;
  for (const auto& e : fs::directory_iterator(vtk, ec)) {
    const std::string f = e.path().filename().string();
    if ((f.starts_with("particles_") || f.starts_with("contacts_")) && f.ends_with(".vtp")) stale.push_back(e.path());
  }
  for (const auto& f : stale) fs::remove(f, ec);
}

}  // namespace hourglass
