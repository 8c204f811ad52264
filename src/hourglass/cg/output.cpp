#include "hourglass/cg/output.hpp"

#include <hdf5.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include <fmt/format.h>

#include "hourglass/core/error.hpp"

namespace hourglass::cg {

namespace {

// Owns an HDF5 identifier.
class H5 {
 public:
  using Closer = herr_t (*)(hid_t);
  H5(hid_t id, Closer c) : id_(id), close_(c) {}
  ~H5() {
    if (id_ >= 0) close_(id_);
  }
  H5(const H5&) = delete;
  H5& operator=(const H5&) = delete;
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_;
  Closer close_;
};

// HDF5 prints its error stack by default; errors here become IoError with the path.
class Quiet {
 public:
  Quiet() {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~Quiet() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }
  Quiet(const Quiet&) = delete;
  Quiet& operator=(const Quiet&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

void check(bool ok, const std::string& path, const std::string& what) {
  if (!ok) throw IoError(fmt::format("{}: {}", path, what));
}

void put_string_attr(hid_t obj, const std::string& name, const std::string& value, const std::string& path) {
  H5 type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), std::max<std::size_t>(1, value.size()));
  H5Tset_strpad(type.get(), H5T_STR_NULLPAD);
  H5 space(H5Screate(H5S_SCALAR), H5Sclose);
  H5 attr(H5Acreate2(obj, name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  check(attr.ok(), path, "cannot create attribute " + name);
  const std::string v = value.empty() ? std::string(1, '\0') : value;
  check(H5Awrite(attr.get(), type.get(), v.data()) >= 0, path, "cannot write attribute " + name);
}

void put_double_attr(hid_t obj, const std::string& name, double value, const std::string& path) {
  H5 space(H5Screate(H5S_SCALAR), H5Sclose);
  H5 attr(H5Acreate2(obj, name.c_str(), H5T_NATIVE_DOUBLE, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  check(attr.ok(), path, "cannot create attribute " + name);
  check(H5Awrite(attr.get(), H5T_NATIVE_DOUBLE, &value) >= 0, path, "cannot write attribute " + name);
}

hid_t put_dataset(hid_t loc, const std::string& name, const std::vector<hsize_t>& dims, const void* data,
                  const std::string& path, hid_t type = H5T_NATIVE_DOUBLE) {
  H5 space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
  const hid_t ds = H5Dcreate2(loc, name.c_str(), type, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  check(ds >= 0, path, "cannot create dataset " + name);
  check(H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) >= 0, path, "cannot write dataset " + name);
  return ds;
}

bool has_attr(hid_t obj, const std::string& name) { return H5Aexists(obj, name.c_str()) > 0; }

std::string get_string_attr(hid_t obj, const std::string& name, const std::string& path) {
  H5 attr(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose);
  check(attr.ok(), path, "missing attribute " + name);
  H5 type(H5Aget_type(attr.get()), H5Tclose);
  check(H5Tget_class(type.get()) == H5T_STRING && !H5Tis_variable_str(type.get()), path,
        "attribute " + name + " is not a fixed-length string");
  const std::size_t n = H5Tget_size(type.get());
  std::string s(n, '\0');
  check(H5Aread(attr.get(), type.get(), s.data()) >= 0, path, "cannot read attribute " + name);
  while (!s.empty() && s.back() == '\0') s.pop_back();
  return s;
}

double get_double_attr(hid_t obj, const std::string& name, const std::string& path) {
  H5 attr(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Aclose);
  check(attr.ok(), path, "missing attribute " + name);
  double v = 0.0;
  check(H5Aread(attr.get(), H5T_NATIVE_DOUBLE, &v) >= 0, path, "cannot read attribute " + name);
  return v;
}

std::vector<double> get_dataset(hid_t loc, const std::string& name, const std::string& path,
                                std::vector<hsize_t>* dims_out = nullptr) {
  H5 ds(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), H5Dclose);
  check(ds.ok(), path, "missing dataset " + name);
  H5 space(H5Dget_space(ds.get()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  check(rank >= 1 && rank <= 4, path, "dataset " + name + " has an unexpected rank");
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  std::size_t n = 1;
  for (hsize_t d : dims) n *= d;
  std::vector<double> v(n);
  if (n > 0) check(H5Dread(ds.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) >= 0, path, "cannot read " + name);
  if (dims_out) *dims_out = dims;
  return v;
}

std::string join(const std::vector<std::string>& v, const char* sep) {
  std::string s;
  for (std::size_t k = 0; k < v.size(); ++k) s += (k ? sep : "") + v[k];
  return s;
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  std::string w;
  while (in >> w) out.push_back(w);
  return out;
}

// The three rectilinear coordinate arrays ParaView sees (x, y, z) for a regular grid, and the
// (n2, n1, n0) shape of its blocks. Axisymmetric: x = r, y = {0}, z = z. Planar xz: x, {0}, z.
void paraview_axes(const GridSpec& g, std::vector<double> xyz[3], hsize_t shape[3]) {
  auto coords = [](const Axis& a) {
    std::vector<double> v(static_cast<std::size_t>(a.n));
    for (int k = 0; k < a.n; ++k) v[static_cast<std::size_t>(k)] = a.at(k);
    return v;
  };
  const Axis single{0.0, 0.0, 1};
  if (g.kind == GridKind::cartesian) {
    for (int a = 0; a < 3; ++a) xyz[a] = coords(g.axes[static_cast<std::size_t>(a)]);
  } else if (g.kind == GridKind::axisymmetric || (g.kind == GridKind::planar && g.plane == Plane::xz)) {
    xyz[0] = coords(g.axes[0]);
    xyz[1] = coords(single);
    xyz[2] = coords(g.axes[1]);
  } else {
    xyz[0] = coords(g.axes[0]);
    xyz[1] = coords(g.axes[1]);
    xyz[2] = coords(single);
  }
  shape[0] = xyz[2].size();
  shape[1] = xyz[1].size();
  shape[2] = xyz[0].size();
}

// Field values padded to 3 (vectors) or 9 (tensors) ParaView components for 2D grids.
std::vector<double> padded(const Field& f, const GridSpec& g, bool stderr_values, std::size_t& ncomp_out) {
  const auto& src = stderr_values ? f.stderr_ : f.mean;
  const std::size_t nc = f.ncomp(), n = g.size();
  if (g.kernel_dim() == 3 || nc == 1) {
    ncomp_out = nc;
    return src;
  }
  // In-plane component k goes to ParaView axis map[k].
  const int map[2] = {0, g.plane == Plane::xz ? 2 : 1};
  const std::size_t out_nc = nc == 2 ? 3 : 9;
  std::vector<double> out(n * out_nc, 0.0);
  for (std::size_t p = 0; p < n; ++p) {
    if (nc == 2) {
      for (int a = 0; a < 2; ++a) out[p * 3 + static_cast<std::size_t>(map[a])] = src[p * 2 + static_cast<std::size_t>(a)];
    } else {
      for (int a = 0; a < 2; ++a)
        for (int b = 0; b < 2; ++b)
          out[p * 9 + static_cast<std::size_t>(map[a] * 3 + map[b])] = src[p * 4 + static_cast<std::size_t>(a * 2 + b)];
    }
  }
  ncomp_out = out_nc;
  return out;
}

}  // namespace

void write_fields(const FieldSet& fs, const std::string& path) {
  const GridSpec& g = fs.grid();
  const Settings& s = fs.settings;
  const std::string tmp = path + ".tmp";
  {
    Quiet quiet;
    H5 file(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
    check(file.ok(), path, "cannot create file");
    const hid_t root = file.get();
    put_string_attr(root, "creator", "hourglass cg", path);
    put_string_attr(root, "kernel", to_string(s.kernel), path);
    put_double_attr(root, "width", s.width, path);
    put_string_attr(root, "width_unit", "m", path);
    put_double_attr(root, "cutoff", s.cutoff, path);
    put_double_attr(root, "kernel_dimension", g.kernel_dim(), path);
    put_string_attr(root, "grid_kind", to_string(g.kind), path);
    put_string_attr(root, "plane", to_string(g.plane), path);
    put_double_attr(root, "axis_x", g.axis_x, path);
    put_double_attr(root, "axis_y", g.axis_y, path);
    put_double_attr(root, "block_size", static_cast<double>(s.block_size), path);
    put_double_attr(root, "segment_order", s.segment_order, path);
    put_string_attr(root, "contact_integral", to_string(s.contact_integral), path);
    put_string_attr(root, "axisymmetric_kinetic", to_string(s.axisymmetric_kinetic), path);
    put_double_attr(root, "snapshots", static_cast<double>(fs.snapshots), path);
    put_double_attr(root, "blocks", static_cast<double>(fs.blocks), path);
    put_double_attr(root, "time_first", fs.time_first, path);
    put_double_attr(root, "time_last", fs.time_last, path);
    put_string_attr(root, "vector_components", join(g.component_names(), " "), path);
    for (const auto& [k, v] : fs.metadata) put_string_attr(root, "meta:" + k, v, path);
    H5 grid(H5Gcreate2(root, "grid", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
    H5 fields(H5Gcreate2(root, "fields", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
    check(grid.ok() && fields.ok(), path, "cannot create groups");
    std::vector<hsize_t> shape;
    if (g.kind == GridKind::points) {
      std::vector<double> pts;
      for (const Vec3& p : g.points) pts.insert(pts.end(), {p.x, p.y, p.z});
      H5 ds(put_dataset(grid.get(), "points", {g.points.size(), 3}, pts.data(), path), H5Dclose);
      put_string_attr(ds.get(), "unit", "m", path);
      put_double_attr(grid.get(), "points_dim", g.points_dim, path);
      shape = {g.points.size()};
    } else {
      const auto names = g.axis_names();
      for (int a = 0; a < g.regular_axes(); ++a) {
        const Axis& ax = g.axes[static_cast<std::size_t>(a)];
        std::vector<double> c(static_cast<std::size_t>(ax.n));
        for (int k = 0; k < ax.n; ++k) c[static_cast<std::size_t>(k)] = ax.at(k);
        H5 ds(put_dataset(grid.get(), names[static_cast<std::size_t>(a)], {c.size()}, c.data(), path), H5Dclose);
        put_string_attr(ds.get(), "unit", "m", path);
        put_double_attr(ds.get(), "axis_index", a, path);
      }
      std::vector<double> xyz[3];
      hsize_t sh[3];
      paraview_axes(g, xyz, sh);
      const char* pv[3] = {"paraview_x", "paraview_y", "paraview_z"};
      for (int a = 0; a < 3; ++a) H5 ds(put_dataset(grid.get(), pv[a], {xyz[a].size()}, xyz[a].data(), path), H5Dclose);
      shape = {sh[0], sh[1], sh[2]};
    }
    for (const Field& f : fs.fields) {
      for (int e = 0; e < 2; ++e) {
        std::vector<hsize_t> dims = shape;
        if (f.ncomp() > 1) dims.push_back(f.ncomp());
        const std::string name = e == 0 ? f.name : f.name + "_stderr";
        H5 ds(put_dataset(fields.get(), name, dims, e == 0 ? f.mean.data() : f.stderr_.data(), path), H5Dclose);
        put_string_attr(ds.get(), "unit", f.unit, path);
        put_string_attr(ds.get(), "description", e == 0 ? f.description : "standard error (block averages) of " + f.name, path);
        put_string_attr(ds.get(), "components", join(f.components, " "), path);
      }
    }
    // ParaView needs 3-component vectors and 9-component tensors: 2D grids get padded copies.
    // Points grids need their vertex cells listed (0 .. n-1), or the Xdmf3 reader gives none.
    if (g.kernel_dim() == 2 || g.kind == GridKind::points) {
      H5 pvg(H5Gcreate2(root, "paraview", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
      check(pvg.ok(), path, "cannot create group paraview");
      if (g.kind == GridKind::points) {
        std::vector<std::int64_t> ids(g.points.size());
        for (std::size_t k = 0; k < ids.size(); ++k) ids[k] = static_cast<std::int64_t>(k);
        H5 ds(put_dataset(pvg.get(), "vertices", {ids.size()}, ids.data(), path, H5T_NATIVE_INT64), H5Dclose);
      }
      for (const Field& f : fs.fields) {
        if (f.ncomp() == 1 || g.kernel_dim() != 2) continue;
        std::size_t nc = 0;
        const auto v = padded(f, g, false, nc);
        std::vector<hsize_t> dims = shape;
        dims.push_back(nc);
        H5 ds(put_dataset(pvg.get(), f.name, dims, v.data(), path), H5Dclose);
      }
    }
    check(H5Fflush(root, H5F_SCOPE_GLOBAL) >= 0, path, "cannot flush");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw IoError(fmt::format("{}: cannot rename from {}: {}", path, tmp, ec.message()));

  // XDMF sidecar.
  const std::string h5name = std::filesystem::path(path).filename().string();
  std::ostringstream x;
  x << "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n<Xdmf Version=\"2.0\">\n <Domain>\n"
    << "  <Grid Name=\"cg\" GridType=\"Uniform\">\n";
  std::string dims_str;
  if (g.kind == GridKind::points) {
    const std::size_t n = g.points.size();
    dims_str = std::to_string(n);
    x << "   <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n << "\" NodesPerElement=\"1\">\n"
      << "    <DataItem Dimensions=\"" << n << "\" NumberType=\"Int\" Precision=\"8\" Format=\"HDF\">" << h5name
      << ":/paraview/vertices</DataItem>\n   </Topology>\n"
      << "   <Geometry GeometryType=\"XYZ\">\n    <DataItem Dimensions=\"" << n
      << " 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << h5name << ":/grid/points</DataItem>\n   </Geometry>\n";
  } else {
    std::vector<double> xyz[3];
    hsize_t sh[3];
    paraview_axes(g, xyz, sh);
    dims_str = fmt::format("{} {} {}", sh[0], sh[1], sh[2]);
    // Every regular grid is uniform: an image (3DCoRectMesh) with origin and spacing in z y x
    // order. (ParaView's XDMF readers misread VXVYVZ rectilinear coordinates from HDF5.)
    auto step = [](const std::vector<double>& c) { return c.size() > 1 ? c[1] - c[0] : 1.0; };
    x << "   <Topology TopologyType=\"3DCoRectMesh\" Dimensions=\"" << dims_str << "\"/>\n"
      << "   <Geometry GeometryType=\"ORIGIN_DXDYDZ\">\n"
      << fmt::format("    <DataItem Dimensions=\"3\" NumberType=\"Float\" Precision=\"8\" Format=\"XML\">{:.17g} {:.17g} {:.17g}</DataItem>\n",
                     xyz[2][0], xyz[1][0], xyz[0][0])
      << fmt::format("    <DataItem Dimensions=\"3\" NumberType=\"Float\" Precision=\"8\" Format=\"XML\">{:.17g} {:.17g} {:.17g}</DataItem>\n",
                     step(xyz[2]), step(xyz[1]), step(xyz[0]))
      << "   </Geometry>\n";
  }
  for (const Field& f : fs.fields) {
    std::size_t nc = f.ncomp();
    std::string where = "/fields/" + f.name;
    if (g.kernel_dim() == 2 && nc > 1) {
      nc = nc == 2 ? 3 : 9;
      where = "/paraview/" + f.name;
    }
    const std::string d = nc > 1 ? fmt::format("{} {}", dims_str, nc) : dims_str;
    x << "   <Attribute Name=\"" << f.name << "\" AttributeType=\"" << (nc == 1 ? "Scalar" : nc == 3 ? "Vector" : "Tensor")
      << "\" Center=\"Node\">\n    <DataItem Dimensions=\"" << d << "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">"
      << h5name << ":" << where << "</DataItem>\n   </Attribute>\n";
    if (f.ncomp() == 1)
      x << "   <Attribute Name=\"" << f.name << "_stderr\" AttributeType=\"Scalar\" Center=\"Node\">\n    <DataItem Dimensions=\""
        << dims_str << "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << h5name << ":/fields/" << f.name
        << "_stderr</DataItem>\n   </Attribute>\n";
  }
  x << "  </Grid>\n </Domain>\n</Xdmf>\n";
  const std::string xpath = path + ".xdmf", xtmp = xpath + ".tmp";
  {
    std::ofstream out(xtmp);
    out << x.str();
    out.close();
    if (!out) throw IoError(fmt::format("{}: cannot write", xpath));
  }
  std::filesystem::rename(xtmp, xpath, ec);
  if (ec) throw IoError(fmt::format("{}: cannot rename from {}: {}", xpath, xtmp, ec.message()));
}

FieldSet read_fields(const std::string& path) {
  Quiet quiet;
  if (!std::filesystem::exists(path)) throw IoError(fmt::format("{}: no such file", path));
  H5 file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  check(file.ok(), path, "not an HDF5 file (or unreadable)");
  const hid_t root = file.get();
  check(has_attr(root, "creator") && get_string_attr(root, "creator", path) == "hourglass cg", path,
        "not a coarse-graining file written by hourglass cg");
  FieldSet fs;
  Settings& s = fs.settings;
  const std::string kernel = get_string_attr(root, "kernel", path);
  check(kernel == "gaussian" || kernel == "lucy", path, "unknown kernel '" + kernel + "'");
  s.kernel = kernel == "gaussian" ? KernelKind::gaussian : KernelKind::lucy;
  s.width = get_double_attr(root, "width", path);
  s.cutoff = get_double_attr(root, "cutoff", path);
  s.block_size = static_cast<std::size_t>(get_double_attr(root, "block_size", path));
  s.segment_order = static_cast<int>(get_double_attr(root, "segment_order", path));
  if (has_attr(root, "contact_integral"))
    s.contact_integral = get_string_attr(root, "contact_integral", path) == "nodes" ? ContactIntegral::nodes : ContactIntegral::exact;
  // Files written before the key existed hold the ring-velocity variant.
  s.axisymmetric_kinetic = has_attr(root, "axisymmetric_kinetic") &&
                                   get_string_attr(root, "axisymmetric_kinetic", path) == "exact"
                               ? AxisymmetricKinetic::exact
                               : AxisymmetricKinetic::ring_velocity;
  fs.snapshots = static_cast<std::size_t>(get_double_attr(root, "snapshots", path));
  fs.blocks = static_cast<std::size_t>(get_double_attr(root, "blocks", path));
  fs.time_first = get_double_attr(root, "time_first", path);
  fs.time_last = get_double_attr(root, "time_last", path);
  GridSpec& g = s.grid;
  const std::string kind = get_string_attr(root, "grid_kind", path);
  const std::string plane = get_string_attr(root, "plane", path);
  g.plane = plane == "xy" ? Plane::xy : Plane::xz;
  g.axis_x = get_double_attr(root, "axis_x", path);
  g.axis_y = get_double_attr(root, "axis_y", path);
  H5 grid(H5Gopen2(root, "grid", H5P_DEFAULT), H5Gclose);
  check(grid.ok(), path, "missing group /grid");
  if (kind == "points") {
    g.kind = GridKind::points;
    g.points_dim = static_cast<int>(get_double_attr(grid.get(), "points_dim", path));
    const auto pts = get_dataset(grid.get(), "points", path);
    for (std::size_t k = 0; k + 2 < pts.size(); k += 3) g.points.push_back({pts[k], pts[k + 1], pts[k + 2]});
  } else {
    if (kind == "cartesian") g.kind = GridKind::cartesian;
    else if (kind == "planar") g.kind = GridKind::planar;
    else if (kind == "axisymmetric") g.kind = GridKind::axisymmetric;
    else throw IoError(fmt::format("{}: unknown grid kind '{}'", path, kind));
    const auto names = g.axis_names();
    for (int a = 0; a < g.regular_axes(); ++a) {
      const auto c = get_dataset(grid.get(), names[static_cast<std::size_t>(a)], path);
      check(!c.empty(), path, "empty axis " + names[static_cast<std::size_t>(a)]);
      g.axes[static_cast<std::size_t>(a)] = Axis{c.front(), c.back(), static_cast<int>(c.size())};
    }
  }
  H5 fields(H5Gopen2(root, "fields", H5P_DEFAULT), H5Gclose);
  check(fields.ok(), path, "missing group /fields");
  s.fields.momentum = false;
  s.fields.kinetic_stress = false;
  s.fields.contact_stress = false;
  const std::vector<std::string> names{"density", "solid_fraction", "momentum_density", "velocity", "contact_stress",
                                       "kinetic_stress", "kinetic_stress_mean_flow", "contact_pressure",
                                       "kinetic_pressure", "kinetic_pressure_mean_flow"};
  for (const auto& name : names) {
    if (H5Lexists(fields.get(), name.c_str(), H5P_DEFAULT) <= 0) continue;
    Field f;
    f.name = name;
    f.mean = get_dataset(fields.get(), name, path);
    f.stderr_ = get_dataset(fields.get(), name + "_stderr", path);
    {
      H5 ds(H5Dopen2(fields.get(), name.c_str(), H5P_DEFAULT), H5Dclose);
      f.unit = get_string_attr(ds.get(), "unit", path);
      f.description = get_string_attr(ds.get(), "description", path);
      f.components = split(get_string_attr(ds.get(), "components", path));
    }
    check(f.mean.size() == g.size() * f.ncomp() && f.stderr_.size() == f.mean.size(), path,
          "field " + name + " does not match the grid");
    if (name == "momentum_density") s.fields.momentum = true;
    if (name == "kinetic_stress") s.fields.kinetic_stress = true;
    if (name == "contact_stress") s.fields.contact_stress = true;
    fs.fields.push_back(std::move(f));
  }
  check(fs.has("density"), path, "no density field");
  // Metadata attributes.
  std::vector<std::string> names_found;
  auto collect = [](hid_t, const char* name, const H5A_info_t*, void* data) -> herr_t {
    static_cast<std::vector<std::string>*>(data)->push_back(name);
    return 0;
  };
  hsize_t idx = 0;
  H5Aiterate2(root, H5_INDEX_NAME, H5_ITER_INC, &idx, collect, &names_found);
  for (const auto& nm : names_found)
    if (nm.rfind("meta:", 0) == 0) fs.metadata[nm.substr(5)] = get_string_attr(root, nm, path);
  return fs;
}

void write_profile_csv(const FieldSet& fs, const std::string& path) {
  const GridSpec& g = fs.grid();
  if (g.kind != GridKind::points) {
    int count = 0;
    for (int a = 0; a < g.regular_axes(); ++a) count += g.axes[static_cast<std::size_t>(a)].n > 1;
    if (count > 1)
      throw Error(fmt::format("{}: a CSV profile needs a 1D grid (one axis with more than one point, or a line); this "
                              "grid has {} such axes",
                              path, count));
  }
  const std::string tmp = path + ".tmp";
  std::ofstream out(tmp);
  if (!out) throw IoError(fmt::format("{}: cannot write", path));
  out.precision(12);
  out << "# hourglass cg profile\n# kernel = " << to_string(fs.settings.kernel) << ", width = " << fs.settings.width
      << " m, cutoff = " << fs.settings.cutoff << " widths\n# grid = " << to_string(g.kind) << "\n# snapshots = " << fs.snapshots
      << ", blocks = " << fs.blocks << ", time " << fs.time_first << " .. " << fs.time_last << " s\n";
  for (const auto& [k, v] : fs.metadata) out << "# " << k << ": " << v << "\n";
  for (const Field& f : fs.fields) out << "# " << f.name << " [" << f.unit << "]: " << f.description << "\n";
  std::vector<std::string> cols;
  if (g.kind == GridKind::points) cols = {"x", "y", "z"};
  else for (const auto& n : g.axis_names()) cols.push_back(n);
  for (const Field& f : fs.fields)
    for (const auto& c : f.components) {
      const std::string base = c == "scalar" ? f.name : f.name + "_" + c;
      cols.push_back(base);
      cols.push_back(base + "_stderr");
    }
  for (std::size_t k = 0; k < cols.size(); ++k) out << (k ? "," : "") << cols[k];
  out << "\n";
  for (std::size_t p = 0; p < g.size(); ++p) {
    const Vec3 x = g.point(p);
    if (g.kind == GridKind::points) out << x.x << "," << x.y << "," << x.z;
    else if (g.kind == GridKind::cartesian) out << x.x << "," << x.y << "," << x.z;
    else if (g.kind == GridKind::axisymmetric) out << x.x - g.axis_x << "," << x.z;
    else out << x.x << "," << (g.plane == Plane::xz ? x.z : x.y);
    // An undefined value (NaN: V where no mass, an error from fewer than two blocks) is an empty
    // cell, CSV's null, never the text "nan".
    auto cell = [&](double v) {
      out << ",";
      if (std::isfinite(v)) out << v;
    };
    for (const Field& f : fs.fields)
      for (std::size_t c = 0; c < f.ncomp(); ++c) {
        cell(f.at(p, c));
        cell(f.err(p, c));
      }
    out << "\n";
  }
  out.close();
  if (!out) throw IoError(fmt::format("{}: cannot write", path));
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw IoError(fmt::format("{}: cannot rename from {}: {}", path, tmp, ec.message()));
}

}  // namespace hourglass::cg
