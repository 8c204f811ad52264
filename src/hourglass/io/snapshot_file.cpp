#include "hourglass/io/snapshot_file.hpp"

#include <algorithm>
#include <charconv>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>

#include "hourglass/core/error.hpp"
#include "hourglass/io/hdf5_detail.hpp"
#include "hourglass/io/xml_escape.hpp"

#ifndef HOURGLASS_VERSION
#define HOURGLASS_VERSION "unknown"
#endif

namespace hourglass {

namespace fs = std::filesystem;
using io_detail::Handle;

namespace {

constexpr const char* kParticles = "particles/all";

void check_size(const std::string& path, const char* what, std::size_t got, std::size_t want) {
  if (got != want)
    throw IoError(fmt::format("{}: cannot write snapshot: {} has {} values, expected {}", path, what, got, want));
}

void validate(const std::string& path, const Snapshot& s) {
  if (s.dim != 2 && s.dim != 3)
    throw IoError(fmt::format("{}: cannot write snapshot: dim is {}, must be 2 or 3", path, s.dim));
  const std::size_t n = s.id.size();
  check_size(path, "position", s.position.size(), 3 * n);
  check_size(path, "velocity", s.velocity.size(), 3 * n);
  if (!s.angular_velocity.empty()) check_size(path, "angular_velocity", s.angular_velocity.size(), 3 * n);
  check_size(path, "radius", s.radius.size(), n);
  check_size(path, "mass", s.mass.size(), n);
  if (!s.species.empty()) check_size(path, "species", s.species.size(), n);
  const auto& p = s.pair_contacts;
  check_size(path, "pair_contacts.j", p.j.size(), p.i.size());
  check_size(path, "pair_contacts.force", p.force.size(), 3 * p.i.size());
  check_size(path, "pair_contacts.branch", p.branch.size(), 3 * p.i.size());
  const auto& w = s.wall_contacts;
  check_size(path, "wall_contacts.wall", w.wall.size(), w.id.size());
  check_size(path, "wall_contacts.force", w.force.size(), 3 * w.id.size());
  check_size(path, "wall_contacts.point", w.point.size(), 3 * w.id.size());
}

void write_unit(const std::string& path, hid_t parent, const std::string& dataset, const char* unit) {
  Handle d(H5Dopen2(parent, dataset.c_str(), H5P_DEFAULT));
  if (!d.valid()) io_detail::fail(path, fmt::format("cannot reopen dataset '{}'", dataset));
  io_detail::write_string_attribute(path, d.get(), "unit", unit);
}

// One H5MD time-dependent element: {step, time, value}. The step and time datasets of every
// element are hard links to those of the first (position), which H5MD allows.
void write_element(const std::string& path, hid_t particles, const std::string& name, hid_t type,
                   std::vector<hsize_t> value_dims, const void* data, const char* unit, const Snapshot& s,
                   bool first) {
  const io_detail::WriteOptions checked{true};
  Handle g = io_detail::create_group(path, particles, name);
  if (first) {
    io_detail::write_dataset(path, g.get(), "step", H5T_NATIVE_INT64, {1}, &s.step, checked);
    io_detail::write_dataset(path, g.get(), "time", H5T_NATIVE_DOUBLE, {1}, &s.time, checked);
    write_unit(path, g.get(), "time", "s");
  } else {
    if (H5Lcreate_hard(particles, "position/step", g.get(), "step", H5P_DEFAULT, H5P_DEFAULT) < 0 ||
        H5Lcreate_hard(particles, "position/time", g.get(), "time", H5P_DEFAULT, H5P_DEFAULT) < 0)
      io_detail::fail(path, fmt::format("cannot link step/time of '{}'", name));
  }
  io_detail::write_dataset(path, g.get(), "value", type, value_dims, data, checked);
  if (unit != nullptr) write_unit(path, g.get(), "value", unit);
}

void write_contents(const std::string& path, hid_t file, const Snapshot& s, const SnapshotMetadata& meta) {
  using namespace io_detail;
  const WriteOptions checked{true};
  const hsize_t n = s.id.size();

  {
    Handle h5md = create_group(path, file, "h5md");
    write_int_attribute(path, h5md.get(), "version", {1, 1}, false);
    Handle author = create_group(path, h5md.get(), "author");
    write_string_attribute(path, author.get(), "name", "hourglass");
    Handle creator = create_group(path, h5md.get(), "creator");
    write_string_attribute(path, creator.get(), "name", "hourglass");
    write_string_attribute(path, creator.get(), "version", HOURGLASS_VERSION);
    Handle modules = create_group(path, h5md.get(), "modules");
    Handle units = create_group(path, modules.get(), "units");
    write_int_attribute(path, units.get(), "version", {1, 0}, false);
    write_string_attribute(path, units.get(), "system", "SI");
  }
  {
    Handle particles_group = create_group(path, file, "particles");
    Handle all = create_group(path, particles_group.get(), "all");
    Handle box = create_group(path, all.get(), "box");
    // Vectors always have 3 components, so the box is 3-dimensional even for 2D data (which
    // lies in z = 0 and says dim = 2 in /parameters).
    write_int_attribute(path, box.get(), "dimension", {3}, true);
    write_string_list_attribute(path, box.get(), "boundary", std::vector<std::string>(3, "none"));
    const double edges[3] = {meta.box_hi.x - meta.box_lo.x, meta.box_hi.y - meta.box_lo.y,
                             meta.box_hi.z - meta.box_lo.z};
    write_dataset(path, box.get(), "edges", H5T_NATIVE_DOUBLE, {3}, edges, checked);
    write_unit(path, box.get(), "edges", "m");
    box.reset();

    write_element(path, all.get(), "position", H5T_NATIVE_DOUBLE, {1, n, 3}, s.position.data(), "m", s, true);
    write_element(path, all.get(), "velocity", H5T_NATIVE_DOUBLE, {1, n, 3}, s.velocity.data(), "m s-1", s, false);
    if (!s.angular_velocity.empty())
      write_element(path, all.get(), "angular_velocity", H5T_NATIVE_DOUBLE, {1, n, 3}, s.angular_velocity.data(),
                    "rad s-1", s, false);
    write_element(path, all.get(), "id", H5T_NATIVE_INT64, {1, n}, s.id.data(), nullptr, s, false);
    write_element(path, all.get(), "radius", H5T_NATIVE_DOUBLE, {1, n}, s.radius.data(), "m", s, false);
    write_element(path, all.get(), "mass", H5T_NATIVE_DOUBLE, {1, n}, s.mass.data(), "kg", s, false);
    if (!s.species.empty())
      write_element(path, all.get(), "species", H5T_NATIVE_INT32, {1, n}, s.species.data(), nullptr, s, false);
  }
  if (s.has_contacts) {
    Handle contacts = create_group(path, file, "contacts");
    {
      const auto& p = s.pair_contacts;
      const hsize_t m = p.size();
      Handle pair = create_group(path, contacts.get(), "pair");
      write_dataset(path, pair.get(), "i", H5T_NATIVE_INT64, {m}, p.i.data(), checked);
      write_dataset(path, pair.get(), "j", H5T_NATIVE_INT64, {m}, p.j.data(), checked);
      write_dataset(path, pair.get(), "force", H5T_NATIVE_DOUBLE, {m, 3}, p.force.data(), checked);
      write_unit(path, pair.get(), "force", "N");
      write_dataset(path, pair.get(), "branch", H5T_NATIVE_DOUBLE, {m, 3}, p.branch.data(), checked);
      write_unit(path, pair.get(), "branch", "m");
    }
    {
      const auto& w = s.wall_contacts;
      const hsize_t k = w.size();
      Handle wall = create_group(path, contacts.get(), "wall");
      write_dataset(path, wall.get(), "id", H5T_NATIVE_INT64, {k}, w.id.data(), checked);
      write_dataset(path, wall.get(), "wall", H5T_NATIVE_INT32, {k}, w.wall.data(), checked);
      write_dataset(path, wall.get(), "force", H5T_NATIVE_DOUBLE, {k, 3}, w.force.data(), checked);
      write_unit(path, wall.get(), "force", "N");
      write_dataset(path, wall.get(), "point", H5T_NATIVE_DOUBLE, {k, 3}, w.point.data(), checked);
      write_unit(path, wall.get(), "point", "m");
    }
  }
  {
    Handle params = create_group(path, file, "parameters");
    write_int_attribute(path, params.get(), "dim", {s.dim}, true);
    write_double_list_attribute(path, params.get(), "box_lo", {meta.box_lo.x, meta.box_lo.y, meta.box_lo.z});
    write_double_list_attribute(path, params.get(), "box_hi", {meta.box_hi.x, meta.box_hi.y, meta.box_hi.z});
    write_string_attribute(path, params.get(), "config_text", meta.config_text);
    write_string_list_attribute(path, params.get(), "wall_names", meta.wall_names);
  }
}

// ---- reading ----------------------------------------------------------------------------------

std::string dims_text(const std::vector<hsize_t>& dims) {
  std::string out = "(";
  for (std::size_t k = 0; k < dims.size(); ++k) out += fmt::format("{}{}", k ? ", " : "", dims[k]);
  return out + ")";
}

struct Reader {
  std::string path;
  hid_t file;

  Handle open(const std::string& name, H5T_class_t cls, const std::vector<hsize_t>& dims) const {
    Handle d = io_detail::open_dataset(path, file, name);
    const auto got = io_detail::dataset_dims(path, d.get(), name);
    if (got != dims)
      throw IoError(fmt::format("{}: dataset '{}' has shape {}, expected {}", path, name, dims_text(got),
                                dims_text(dims)));
    if (io_detail::dataset_class(d.get()) != cls)
      throw IoError(fmt::format("{}: dataset '{}' has the wrong type (expected {})", path, name,
                                cls == H5T_FLOAT ? "floating point" : "integer"));
    return d;
  }
  // Reads into `out`, reusing its capacity: a stream of snapshots read into one Snapshot does not
  // pay for fresh pages (the dominant cost of a large read on this kind of machine).
  void doubles(const std::string& name, const std::vector<hsize_t>& dims, std::vector<double>& out) const {
    Handle d = open(name, H5T_FLOAT, dims);
    hsize_t count = 1;
    for (hsize_t x : dims) count *= x;
    out.resize(count);
    io_detail::read_dataset(path, d.get(), name, H5T_NATIVE_DOUBLE, out.data());
  }
  std::vector<double> doubles(const std::string& name, const std::vector<hsize_t>& dims) const {
    std::vector<double> out;
    doubles(name, dims, out);
    return out;
  }
  template <class T>
  void integers(const std::string& name, const std::vector<hsize_t>& dims, hid_t mem_type, std::vector<T>& out) const {
    Handle d = open(name, H5T_INTEGER, dims);
    hsize_t count = 1;
    for (hsize_t x : dims) count *= x;
    out.resize(count);
    io_detail::read_dataset(path, d.get(), name, mem_type, out.data());
  }
  template <class T>
  std::vector<T> integers(const std::string& name, const std::vector<hsize_t>& dims, hid_t mem_type) const {
    std::vector<T> out;
    integers(name, dims, mem_type, out);
    return out;
  }
  // A (1, N, D) vector element into 3 components per particle. hourglass writes D = 3; files
  // of other H5MD writers with a 2-dimensional box have D = 2 (z = 0 then).
  void vectors(const std::string& name, hsize_t n, int box_dim, std::vector<double>& out) const {
    doubles(name, {1, n, static_cast<hsize_t>(box_dim)}, out);
    if (box_dim == 3) return;
    out.resize(3 * n);
    for (std::size_t k = n; k-- > 0;) {
      out[3 * k + 2] = 0.0;
      out[3 * k + 1] = out[2 * k + 1];
      out[3 * k] = out[2 * k];
    }
  }
  // Length of the leading axis of a 1-D or (M, 3) dataset, checked.
  hsize_t rows(const std::string& name) const {
    Handle d = io_detail::open_dataset(path, file, name);
    const auto got = io_detail::dataset_dims(path, d.get(), name);
    if (got.empty()) throw IoError(fmt::format("{}: dataset '{}' is a scalar, expected an array", path, name));
    return got[0];
  }
};

// Metadata are optional: a file from another writer may lack any of them (then empty, and the
// box from /particles/all/box/edges with its lower corner at the origin).
void read_metadata(const std::string& path, hid_t file, SnapshotMetadata& meta) {
  meta = SnapshotMetadata{};
  const std::string where = "/parameters";
  auto vec3 = [&](hid_t obj, const char* name) {
    const auto v = io_detail::read_double_attribute(path, obj, where, name);
    if (v.size() != 3) throw IoError(fmt::format("{}: attribute '{}' of '/parameters' must hold 3 values", path, name));
    return Vec3{v[0], v[1], v[2]};
  };
  if (io_detail::link_exists(file, "parameters")) {
    Handle params = io_detail::open_group(path, file, "parameters");
    const hid_t p = params.get();
    if (io_detail::attribute_exists(p, "config_text"))
      meta.config_text = io_detail::read_string_attribute(path, p, where, "config_text");
    if (io_detail::attribute_exists(p, "wall_names"))
      meta.wall_names = io_detail::read_string_list_attribute(path, p, where, "wall_names");
    if (io_detail::attribute_exists(p, "box_lo") && io_detail::attribute_exists(p, "box_hi")) {
      meta.box_lo = vec3(p, "box_lo");
      meta.box_hi = vec3(p, "box_hi");
      return;
    }
  }
  if (io_detail::link_exists(file, "particles/all/box/edges")) {
    const Reader r{path, file};
    Handle d = io_detail::open_dataset(path, file, "particles/all/box/edges");
    const auto dims = io_detail::dataset_dims(path, d.get(), "particles/all/box/edges");
    if (dims.size() == 1 && (dims[0] == 2 || dims[0] == 3)) {
      const auto e = r.doubles("particles/all/box/edges", dims);
      meta.box_hi = {e[0], e[1], dims[0] == 3 ? e[2] : 0.0};
    }
  }
}

void read_contents(const std::string& path, hid_t file, Snapshot& s, SnapshotMetadata* meta) {
  const Reader r{path, file};
  if (!io_detail::link_exists(file, "h5md"))
    throw IoError(fmt::format("{}: not an H5MD file (no /h5md group)", path));
  {
    Handle h5md = io_detail::open_group(path, file, "h5md");
    const auto version = io_detail::read_int_attribute(path, h5md.get(), "/h5md", "version");
    if (version.size() != 2 || version[0] != 1)
      throw IoError(fmt::format("{}: unsupported H5MD version (expected 1.x)", path));
  }
  int box_dim = 3;
  {
    Handle box = io_detail::open_group(path, file, "particles/all/box");
    const auto dim = io_detail::read_int_attribute(path, box.get(), "/particles/all/box", "dimension");
    if (dim.size() != 1 || (dim[0] != 2 && dim[0] != 3))
      throw IoError(fmt::format("{}: /particles/all/box dimension must be 2 or 3", path));
    box_dim = static_cast<int>(dim[0]);
  }
  s.dim = box_dim;
  if (io_detail::link_exists(file, "parameters")) {
    Handle params = io_detail::open_group(path, file, "parameters");
    if (io_detail::attribute_exists(params.get(), "dim")) {
      const auto dim = io_detail::read_int_attribute(path, params.get(), "/parameters", "dim");
      if (dim.size() != 1 || (dim[0] != 2 && dim[0] != 3) || dim[0] > box_dim)
        throw IoError(fmt::format("{}: /parameters dim must be 2 or 3 and at most the box dimension", path));
      s.dim = static_cast<int>(dim[0]);
    }
  }
  const std::string base = kParticles;
  const std::string id_name = base + "/id/value";
  Handle id_set = io_detail::open_dataset(path, file, id_name);
  const auto id_dims = io_detail::dataset_dims(path, id_set.get(), id_name);
  if (id_dims.size() != 2 || id_dims[0] != 1)
    throw IoError(fmt::format("{}: dataset '{}' has shape {}, expected (1, N): one frame per file", path, id_name,
                              dims_text(id_dims)));
  id_set.reset();
  const hsize_t n = id_dims[1];

  r.integers<std::int64_t>(id_name, {1, n}, H5T_NATIVE_INT64, s.id);
  s.step = r.integers<std::int64_t>(base + "/position/step", {1}, H5T_NATIVE_INT64)[0];
  s.time = r.doubles(base + "/position/time", {1})[0];
  r.vectors(base + "/position/value", n, box_dim, s.position);
  r.vectors(base + "/velocity/value", n, box_dim, s.velocity);
  if (io_detail::link_exists(file, base + "/angular_velocity"))
    r.doubles(base + "/angular_velocity/value", {1, n, 3}, s.angular_velocity);
  else
    s.angular_velocity.clear();
  r.doubles(base + "/radius/value", {1, n}, s.radius);
  r.doubles(base + "/mass/value", {1, n}, s.mass);
  if (io_detail::link_exists(file, base + "/species"))
    r.integers<std::int32_t>(base + "/species/value", {1, n}, H5T_NATIVE_INT32, s.species);
  else
    s.species.clear();

  s.has_contacts = io_detail::link_exists(file, "contacts");
  auto& p = s.pair_contacts;
  auto& w = s.wall_contacts;
  if (s.has_contacts) {
    const hsize_t m = r.rows("contacts/pair/i");
    r.integers<std::int64_t>("contacts/pair/i", {m}, H5T_NATIVE_INT64, p.i);
    r.integers<std::int64_t>("contacts/pair/j", {m}, H5T_NATIVE_INT64, p.j);
    r.doubles("contacts/pair/force", {m, 3}, p.force);
    r.doubles("contacts/pair/branch", {m, 3}, p.branch);
    const hsize_t k = r.rows("contacts/wall/id");
    r.integers<std::int64_t>("contacts/wall/id", {k}, H5T_NATIVE_INT64, w.id);
    r.integers<std::int32_t>("contacts/wall/wall", {k}, H5T_NATIVE_INT32, w.wall);
    r.doubles("contacts/wall/force", {k, 3}, w.force);
    r.doubles("contacts/wall/point", {k, 3}, w.point);
  } else {
    p.i.clear(), p.j.clear(), p.force.clear(), p.branch.clear();
    w.id.clear(), w.wall.clear(), w.force.clear(), w.point.clear();
  }
  if (meta != nullptr) read_metadata(path, file, *meta);
}

// step number of "snap_<digits>.h5", or -1.
long long step_of_name(const std::string& name) {
  constexpr std::string_view prefix = "snap_", suffix = ".h5";
  if (name.size() <= prefix.size() + suffix.size() || !name.starts_with(prefix) || !name.ends_with(suffix))
    return -1;
  const std::string_view digits(name.data() + prefix.size(), name.size() - prefix.size() - suffix.size());
  long long step = -1;
  auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), step);
  if (ec != std::errc() || ptr != digits.data() + digits.size()) return -1;
  return step;
}

using io_detail::xml_escape;

// A whole (1, N, C) or (1, N) H5MD value dataset. Both ParaView readers take the leading 1 as
// a time axis of length one; the Xdmf3 reader cannot read hyperslabs of these (ParaView 5.11).
std::string whole_dataset(const std::string& file, const std::string& dataset, std::size_t n, int components,
                          const char* number_type) {
  const std::string dims = components > 1 ? fmt::format("1 {} {}", n, components) : fmt::format("1 {}", n);
  return fmt::format("          <DataItem Dimensions=\"{}\" NumberType=\"{}\" Precision=\"8\" Format=\"HDF\">{}:{}</DataItem>\n",
                     dims, number_type, xml_escape(file), dataset);
}

}  // namespace

void write_snapshot_file(const std::string& path, const Snapshot& snap, const SnapshotMetadata& meta, bool durable) {
  validate(path, snap);
  io_detail::SilenceHdf5 quiet;
  const std::string tmp = io_detail::temporary_sibling(path);
  try {
    Handle file = io_detail::create_file(tmp, path);
    write_contents(path, file.get(), snap, meta);
    if (H5Fflush(file.get(), H5F_SCOPE_GLOBAL) < 0 || !file.close()) io_detail::fail(path, "cannot flush the file");
    io_detail::publish(tmp, path, durable);
  } catch (...) {
    io_detail::remove_quietly(tmp);
    throw;
  }
}

Snapshot read_snapshot_file(const std::string& path, SnapshotMetadata* meta) {
  Snapshot s;
  read_snapshot_file(path, s, meta);
  return s;
}

void read_snapshot_file(const std::string& path, Snapshot& into, SnapshotMetadata* meta) {
  io_detail::SilenceHdf5 quiet;
  Handle file = io_detail::open_file_readonly(path);
  read_contents(path, file.get(), into, meta);
}

std::vector<std::string> list_snapshot_files(const std::string& directory) {
  std::error_code ec;
  fs::path dir(directory);
  if (fs::is_directory(dir / "snapshots", ec)) dir /= "snapshots";
  if (!fs::is_directory(dir, ec)) throw IoError(fmt::format("{}: no such directory", directory));
  std::vector<std::pair<long long, std::string>> found;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (!entry.is_regular_file()) continue;
    const long long step = step_of_name(entry.path().filename().string());
    if (step >= 0) found.emplace_back(step, entry.path().string());
  }
  if (ec) throw IoError(fmt::format("{}: cannot list directory: {}", dir.string(), ec.message()));
  std::sort(found.begin(), found.end());
  std::vector<std::string> out;
  out.reserve(found.size());
  for (auto& f : found) out.push_back(std::move(f.second));
  return out;
}

SnapshotHeader read_snapshot_header(const std::string& path) {
  io_detail::SilenceHdf5 quiet;
  Handle file = io_detail::open_file_readonly(path);
  const Reader r{path, file.get()};
  SnapshotHeader out;
  Handle box = io_detail::open_group(path, file.get(), "particles/all/box");
  out.dim = static_cast<int>(io_detail::read_int_attribute(path, box.get(), "/particles/all/box", "dimension").at(0));
  out.n = io_detail::dataset_dims(path, io_detail::open_dataset(path, file.get(), "particles/all/id/value").get(),
                                  "particles/all/id/value")
              .at(1);
  const auto pos = io_detail::dataset_dims(
      path, io_detail::open_dataset(path, file.get(), "particles/all/position/value").get(), "particles/all/position/value");
  out.components = pos.size() == 3 ? static_cast<int>(pos[2]) : 1;
  out.step = r.integers<std::int64_t>("particles/all/position/step", {1}, H5T_NATIVE_INT64)[0];
  out.time = r.doubles("particles/all/position/time", {1})[0];
  out.has_angular_velocity = io_detail::link_exists(file.get(), "particles/all/angular_velocity");
  return out;
}

void write_xdmf_index(const std::string& directory, const std::vector<std::string>& snapshot_files) {
  const fs::path dir = fs::absolute(directory);
  const std::string index_path = (dir / "snapshots.xdmf").string();
  std::string xml =
      "<?xml version=\"1.0\" ?>\n"
      "<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
      "<Xdmf Version=\"2.0\">\n"
      "  <Domain>\n"
      "    <Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const auto& file : snapshot_files) {
    const SnapshotHeader sh = read_snapshot_header(file);
    // Relative links keep the output directory movable.
    const std::string rel = fs::absolute(file).lexically_relative(dir).string();
    const int d = sh.components;
    xml += fmt::format("      <Grid Name=\"step_{}\" GridType=\"Uniform\">\n", sh.step);
    xml += fmt::format("        <Time Value=\"{:.17g}\"/>\n", sh.time);
    xml += fmt::format("        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"{}\" NodesPerElement=\"1\"/>\n",
                       sh.n);
    xml += fmt::format("        <Geometry GeometryType=\"{}\">\n", d == 3 ? "XYZ" : "XY");
    xml += whole_dataset(rel, "/particles/all/position/value", sh.n, d, "Float");
    xml += "        </Geometry>\n";
    auto attribute = [&](const char* name, const char* kind, const std::string& dataset, int components,
                         const char* number_type) {
      xml += fmt::format("        <Attribute Name=\"{}\" AttributeType=\"{}\" Center=\"Node\">\n", name, kind);
      xml += whole_dataset(rel, dataset, sh.n, components, number_type);
      xml += "        </Attribute>\n";
    };
    attribute("velocity", "Vector", "/particles/all/velocity/value", d, "Float");
    if (sh.has_angular_velocity)
      attribute("angular_velocity", "Vector", "/particles/all/angular_velocity/value", 3, "Float");
    attribute("radius", "Scalar", "/particles/all/radius/value", 1, "Float");
    attribute("mass", "Scalar", "/particles/all/mass/value", 1, "Float");
    attribute("id", "Scalar", "/particles/all/id/value", 1, "Int");
    xml += "      </Grid>\n";
  }
  xml += "    </Grid>\n  </Domain>\n</Xdmf>\n";

  const std::string tmp = io_detail::temporary_sibling(index_path);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << xml;
    out.flush();
    if (!out) {
      io_detail::remove_quietly(tmp);
      throw IoError(fmt::format("{}: cannot write the XDMF index", index_path));
    }
  }
  io_detail::publish(tmp, index_path);
}

}  // namespace hourglass
