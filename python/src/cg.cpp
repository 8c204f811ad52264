// Coarse-graining bindings: the cg/ engine on numpy arrays. A snapshot is a dict shaped like
// hourglass.read_snapshot()'s, so any particle data, from any code or experiment, can be
// coarse-grained from a notebook. Every dict is checked for unknown keys (a typo must not fall
// back to a default), and every default is the TOML deck's (docs/cg.md).
// Layout of every field array: indexed in the grid's axis order, field[i_x, i_y, i_z] /
// field[i_r, i_z] / field[i_x, i_z] / field[i_point], components last (numpy's
// meshgrid(..., indexing="ij")), the same as analysis.json's maps and hourglass.read_cg_fields.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "arrays.hpp"
#include "bindings.hpp"
#include "hourglass/cg/accumulator.hpp"
#include "hourglass/core/error.hpp"
#include "hourglass/core/snapshot.hpp"

namespace py = pybind11;
using namespace pybind11::literals;

namespace hourglass::python {
namespace {

using Keys = std::vector<std::string>;

std::string join(const Keys& keys) {
  std::string out;
  for (const auto& k : keys) out += (out.empty() ? "" : ", ") + k;
  return out;
}

// Every key of `d` must be one of `valid`: a typo names itself and the keys that exist.
void check_keys(const py::dict& d, const Keys& valid, const std::string& what) {
  for (const auto& item : d) {
    const std::string key = py::str(item.first);
    bool known = false;
    for (const auto& v : valid) known = known || key == v;
    if (!known) throw ConfigError(what + ": unknown key '" + key + "' (valid keys: " + join(valid) + ")");
  }
}

py::object required(const py::dict& d, const char* key, const std::string& what) {
  if (!d.contains(key)) throw ConfigError(what + ": the key '" + key + "' is required");
  return d[key];
}

std::string text(const py::dict& d, const char* key, const std::string& fallback, const Keys& allowed,
                 const std::string& what) {
  const std::string v = d.contains(key) ? d[key].cast<std::string>() : fallback;
  for (const auto& a : allowed)
    if (v == a) return v;
  throw ConfigError(what + ": '" + key + "' must be one of " + join(allowed) + ", not '" + v + "'");
}

cg::Plane plane_of(const py::dict& g, const std::string& what) {
  return text(g, "plane", "xz", {"xz", "xy"}, what) == "xz" ? cg::Plane::xz : cg::Plane::xy;
}

// An axis: (min, max, points) in m, or one number (a single coordinate).
cg::Axis axis_of(const py::dict& g, const char* name) {
  const py::object spec = required(g, name, "grid");
  cg::Axis a;
  if (py::isinstance<py::float_>(spec) || py::isinstance<py::int_>(spec)) {
    a.lo = a.hi = spec.cast<double>();
    a.n = 1;
    return a;
  }
  const auto t = spec.cast<std::vector<double>>();
  if (t.size() != 3) throw ConfigError(std::string("grid axis '") + name + "': give (min, max, points) in m or one number");
  if (!(t[2] >= 1) || t[2] != static_cast<double>(static_cast<long long>(t[2])) || t[2] > 1e6)
    throw ConfigError(std::string("grid axis '") + name + "': the number of points must be an integer in [1, 1e6]");
  if (t[1] < t[0]) throw ConfigError(std::string("grid axis '") + name + "': max must be >= min");
  a.lo = t[0];
  a.hi = t[1];
  a.n = static_cast<int>(t[2]);
  return a;
}

Vec3 point_of(const py::dict& g, const char* key) {
  const auto v = required(g, key, "grid").cast<std::vector<double>>();
  if (v.size() != 3) throw ConfigError(std::string("grid: '") + key + "' must be [x, y, z] in m");
  return {v[0], v[1], v[2]};
}

int dim_of(const py::dict& g) {
  const int dim = g.contains("dim") ? g["dim"].cast<int>() : 3;
  if (dim != 2 && dim != 3) throw ConfigError("grid: 'dim' must be 2 or 3");
  return dim;
}

cg::GridSpec grid_of(const py::dict& g) {
  const std::string kind =
      text(g, "kind", "", {"cartesian", "axisymmetric", "planar", "points", "line"}, "grid");
  if (kind == "cartesian") {
    check_keys(g, {"kind", "x", "y", "z"}, "grid (cartesian)");
    return cg::GridSpec::cartesian(axis_of(g, "x"), axis_of(g, "y"), axis_of(g, "z"));
  }
  if (kind == "axisymmetric") {
    check_keys(g, {"kind", "r", "z", "axis_x", "axis_y"}, "grid (axisymmetric)");
    const double ax = g.contains("axis_x") ? g["axis_x"].cast<double>() : 0.0;
    const double ay = g.contains("axis_y") ? g["axis_y"].cast<double>() : 0.0;
    return cg::GridSpec::axisymmetric(axis_of(g, "r"), axis_of(g, "z"), ax, ay);
  }
  if (kind == "planar") {
    const cg::Plane p = plane_of(g, "grid (planar)");
    const char* second = p == cg::Plane::xz ? "z" : "y";
    check_keys(g, {"kind", "plane", "x", second}, "grid (planar, plane " + std::string(p == cg::Plane::xz ? "xz" : "xy") + ")");
    return cg::GridSpec::planar(p, axis_of(g, "x"), axis_of(g, second));
  }
  if (kind == "line") {
    check_keys(g, {"kind", "start", "end", "points", "dim", "plane"}, "grid (line)");
    const int n = g.contains("points") ? g["points"].cast<int>() : 2;
    if (n < 1 || n > 1'000'000) throw ConfigError("grid (line): 'points' must be in [1, 1e6]");
    return cg::GridSpec::line(point_of(g, "start"), point_of(g, "end"), n, dim_of(g), plane_of(g, "grid (line)"));
  }
  check_keys(g, {"kind", "points", "dim", "plane"}, "grid (points)");
  const Doubles pts = required(g, "points", "grid (points)").cast<Doubles>();
  if (pts.ndim() != 2 || pts.shape(1) != 3) throw ConfigError("grid (points): 'points' must be an (n, 3) array in m");
  std::vector<Vec3> v;
  for (py::ssize_t k = 0; k < pts.shape(0); ++k) v.emplace_back(pts.at(k, 0), pts.at(k, 1), pts.at(k, 2));
  return cg::GridSpec::point_list(std::move(v), dim_of(g), plane_of(g, "grid (points)"));
}

template <class T>
std::vector<T> copy_of(const py::array_t<T, py::array::c_style | py::array::forcecast>& a) {
  return std::vector<T>(a.data(), a.data() + a.size());
}

const Keys kSnapshotKeys = {"position", "velocity", "angular_velocity", "radius", "mass", "id",
                            "time", "step", "dim", "pair_contacts", "wall_contacts"};

}  // namespace

// A snapshot dict (hourglass.read_snapshot's keys). Keys, shapes and dtypes are checked here
// (positions (N, 3), never (3, N): arrays.hpp); finiteness and signs of the values by the engine,
// as for any snapshot. Velocity defaults to zero (snapshot_for says when it may not).
Snapshot snapshot_of(const py::dict& d) {
  check_keys(d, kSnapshotKeys, "snapshot");
  Snapshot s;
  const Doubles pos = vector_rows(required(d, "position", "snapshot"), -1, "snapshot 'position'");
  const py::ssize_t n = pos.shape(0);
  s.position = copy_of(pos);
  s.velocity = d.contains("velocity") ? copy_of(vector_rows(d["velocity"], n, "snapshot 'velocity'"))
                                      : std::vector<double>(3 * static_cast<std::size_t>(n), 0.0);
  if (d.contains("angular_velocity"))
    s.angular_velocity = copy_of(vector_rows(d["angular_velocity"], n, "snapshot 'angular_velocity'"));
  s.radius = copy_of(values(required(d, "radius", "snapshot"), n, "snapshot 'radius'"));
  s.mass = copy_of(values(required(d, "mass", "snapshot"), n, "snapshot 'mass'"));
  if (d.contains("id")) s.id = copy_of(integers(d["id"], n, "snapshot 'id'"));
  else for (py::ssize_t k = 0; k < n; ++k) s.id.push_back(static_cast<std::int64_t>(k));
  s.time = d.contains("time") ? d["time"].cast<double>() : 0.0;
  if (!std::isfinite(s.time)) throw Error("snapshot 'time' must be finite");
  s.step = d.contains("step") ? d["step"].cast<std::int64_t>() : 0;
  s.dim = d.contains("dim") ? d["dim"].cast<int>() : 3;
  if (s.dim != 2 && s.dim != 3) throw Error("snapshot 'dim' must be 2 or 3, not " + std::to_string(s.dim));
  if (d.contains("pair_contacts")) {
    const py::dict c = d["pair_contacts"].cast<py::dict>();
    const std::string what = "snapshot['pair_contacts']";
    check_keys(c, {"i", "j", "force", "branch"}, what);
    const Int64s i = integers(required(c, "i", what), -1, "pair_contacts 'i'");
    const py::ssize_t m = i.shape(0);
    s.pair_contacts.i = copy_of(i);
    s.pair_contacts.j = copy_of(integers(required(c, "j", what), m, "pair_contacts 'j'"));
    s.pair_contacts.force = copy_of(vector_rows(required(c, "force", what), m, "pair_contacts 'force'"));
    s.pair_contacts.branch = copy_of(vector_rows(required(c, "branch", what), m, "pair_contacts 'branch'"));
    s.has_contacts = true;
  }
  if (d.contains("wall_contacts")) {
    const py::dict c = d["wall_contacts"].cast<py::dict>();
    const std::string what = "snapshot['wall_contacts']";
    check_keys(c, {"id", "wall", "force", "point"}, what);
    const Int64s id = integers(required(c, "id", what), -1, "wall_contacts 'id'");
    const py::ssize_t m = id.shape(0);
    s.wall_contacts.id = copy_of(id);
    const auto walls = copy_of(integers(required(c, "wall", what), m, "wall_contacts 'wall'"));
    s.wall_contacts.wall.assign(walls.begin(), walls.end());
    s.wall_contacts.force = copy_of(vector_rows(required(c, "force", what), m, "wall_contacts 'force'"));
    s.wall_contacts.point = copy_of(vector_rows(required(c, "point", what), m, "wall_contacts 'point'"));
    s.has_contacts = true;
  }
  return s;
}

namespace {

// The snapshot for settings `s`: velocity is required when momentum or kinetic stress is asked
// for, contacts when contact stress is.
Snapshot snapshot_for(const py::dict& d, const cg::Settings& settings) {
  check_keys(d, kSnapshotKeys, "snapshot");  // a typo is named before what it left out
  if (!d.contains("velocity") && settings.fields.momentum)
    throw ConfigError("snapshot: the key 'velocity' (N, 3) is required for momentum and kinetic stress "
                      "(pass momentum=False, kinetic_stress=False for density alone)");
  Snapshot s = snapshot_of(d);
  if (settings.fields.contact_stress && !s.has_contacts)
    throw ConfigError("snapshot: contact stress is asked for (contact_stress=True, the default, as in the TOML) but "
                      "the snapshot has no 'pair_contacts' or 'wall_contacts': pass contact_stress=False for "
                      "particle data without contacts");
  return s;
}

// The keyword arguments both entry points share, with the TOML's defaults (cg/config.cpp).
struct Options {
  double width = 0.0, cutoff = 3.0;
  std::string kernel = "gaussian";
  bool momentum = true, kinetic_stress = true, contact_stress = true;
  std::string contact_integral = "exact";
  std::optional<int> segment_order;
  std::size_t block_size = 1;
  int threads = 0;
};

cg::Settings settings_of(const py::dict& grid, const Options& o) {
  cg::Settings s;
  if (o.kernel == "gaussian") s.kernel = cg::KernelKind::gaussian;
  else if (o.kernel == "lucy") s.kernel = cg::KernelKind::lucy;
  else throw ConfigError("kernel must be 'gaussian' or 'lucy', not '" + o.kernel + "'");
  if (o.contact_integral == "exact") s.contact_integral = cg::ContactIntegral::exact;
  else if (o.contact_integral == "nodes") s.contact_integral = cg::ContactIntegral::nodes;
  else throw ConfigError("contact_integral must be 'exact' or 'nodes', not '" + o.contact_integral + "'");
  s.segment_order = o.segment_order.value_or(s.contact_integral == cg::ContactIntegral::nodes ? 3 : 6);
  s.width = o.width;
  s.cutoff = o.cutoff;
  s.grid = grid_of(grid);
  s.fields.momentum = o.momentum || o.kinetic_stress;
  s.fields.kinetic_stress = o.kinetic_stress;
  s.fields.contact_stress = o.contact_stress;
  s.block_size = o.block_size;
  s.threads = o.threads;
  s.validate();
  return s;
}

// Values of a field (FieldSet order: axis 0 fastest, components innermost) in axis order:
// shape (n0[, n1[, n2]][, ncomp]), element [i0, i1, i2, c].
py::array_t<double> axis_ordered(const std::vector<double>& v, const std::vector<py::ssize_t>& n, std::size_t nc) {
  std::vector<py::ssize_t> shape = n;
  if (nc > 1) shape.push_back(static_cast<py::ssize_t>(nc));
  py::array_t<double> out(shape);
  double* o = out.mutable_data();
  const std::size_t n0 = static_cast<std::size_t>(n[0]), n1 = n.size() > 1 ? static_cast<std::size_t>(n[1]) : 1,
                    n2 = n.size() > 2 ? static_cast<std::size_t>(n[2]) : 1;
  for (std::size_t i0 = 0; i0 < n0; ++i0)
    for (std::size_t i1 = 0; i1 < n1; ++i1)
      for (std::size_t i2 = 0; i2 < n2; ++i2)
        for (std::size_t c = 0; c < nc; ++c)
          o[((i0 * n1 + i1) * n2 + i2) * nc + c] = v[((i2 * n1 + i1) * n0 + i0) * nc + c];
  return out;
}

py::dict result_of(const cg::FieldSet& fs_) {
  const cg::GridSpec& g = fs_.grid();
  std::vector<py::ssize_t> n;
  if (g.kind == cg::GridKind::points) n = {static_cast<py::ssize_t>(g.size())};
  else
    for (int a = 0; a < g.regular_axes(); ++a) n.push_back(g.axes[static_cast<std::size_t>(a)].n);
  py::dict fields;
  for (const auto& f : fs_.fields)
    fields[f.name.c_str()] = py::dict("mean"_a = axis_ordered(f.mean, n, f.ncomp()),
                                      "stderr"_a = axis_ordered(f.stderr_, n, f.ncomp()), "unit"_a = f.unit,
                                      "components"_a = f.components, "description"_a = f.description);
  py::dict axes;
  const auto names = g.axis_names();
  for (int a = 0; a < g.regular_axes() && a < static_cast<int>(names.size()); ++a) {
    std::vector<double> c;
    for (int k = 0; k < g.axes[static_cast<std::size_t>(a)].n; ++k) c.push_back(g.axes[static_cast<std::size_t>(a)].at(k));
    axes[names[static_cast<std::size_t>(a)].c_str()] = py::array_t<double>(static_cast<py::ssize_t>(c.size()), c.data());
  }
  if (g.kind == cg::GridKind::points) {
    py::array_t<double> pts({static_cast<py::ssize_t>(g.size()), py::ssize_t{3}});
    for (std::size_t k = 0; k < g.size(); ++k)
      for (int a = 0; a < 3; ++a) pts.mutable_at(static_cast<py::ssize_t>(k), a) = g.points[k][a];
    axes["points"] = pts;
  }
  return py::dict("fields"_a = fields, "axes"_a = axes, "snapshots"_a = fs_.snapshots, "blocks"_a = fs_.blocks,
                  "metadata"_a = fs_.metadata);
}

const char* kCoarseGrainerDoc = R"(Time-averaged Goldhirsch fields of a series of snapshots, added one at a time.

Parameters (defaults are the TOML deck's, docs/cg.md):
  grid: dict, the field points (lengths in m; an axis is (min, max, points) or one number):
    {"kind": "axisymmetric", "r": (0, 0.5, 65), "z": (0, 1, 129), "axis_x": 0.0, "axis_y": 0.0}
    {"kind": "cartesian", "x": (...), "y": (...), "z": (...)}
    {"kind": "planar", "plane": "xz", "x": (...), "z": (...)}   (or "plane": "xy" with "x", "y")
    {"kind": "points", "points": (n, 3) array, "dim": 3, "plane": "xz"}
    {"kind": "line", "start": [x, y, z], "end": [x, y, z], "points": 2, "dim": 3, "plane": "xz"}
    Unknown keys are errors.
  width: kernel width w [m] (the Gaussian's standard deviation; Lucy's support is cutoff * w).
  cutoff: support radius in widths, [1, 10] (3).   kernel: "gaussian" or "lucy".
  momentum, kinetic_stress, contact_stress: which fields (all True; contact stress needs snapshots
    with contacts, as in the TOML: pass contact_stress=False for particle data alone).
  contact_integral: "exact" or "nodes" (axisymmetric grids); segment_order: None = 6 (nodes: 3).
  block_size: snapshots per block for the standard errors (1; the TOML's statistics.blocks needs
    the snapshot count up front, which a stream has not).
  threads: OpenMP threads, 0 = default (results do not depend on it).

result() returns {"fields": {name: {"mean", "stderr", "unit", "components", "description"}},
"axes": {name: coordinates [m]} (points grids: "points" (n, 3)), "snapshots", "blocks",
"metadata"}. Every array is indexed in the grid's axis order, components last:
cartesian (nx, ny, nz[, c]), axisymmetric (nr, nz[, c]), planar (nx, nz[, c]) or (nx, ny[, c]),
points and line (n[, c]); i.e. field[i, j] sits at (axes[first][i], axes[second][j]), as
numpy.meshgrid(..., indexing="ij"). Units: density kg/m^3 (2D: kg/m^2), velocity m/s, stresses
and pressures Pa (2D: N/m); pressure = -trace(sigma).)";

const char* kAddDoc = R"(Adds one snapshot: a dict with the keys of hourglass.read_snapshot():
position (N, 3) [m], velocity (N, 3) [m/s] (required unless momentum and kinetic_stress are off),
radius (N,) [m], mass (N,) [kg], and optionally id (N,) int, time [s], step, dim (2 or 3),
angular_velocity (N, 3) [1/s], pair_contacts {i, j (M,) ids, force (M, 3) [N] on i from j,
branch (M, 3) [m] = r_i - r_j}, wall_contacts {id (K,), wall (K,), force (K, 3) [N] on the
particle, point (K, 3) [m] on the wall}. Unknown keys are errors.)";

const char* kCoarseGrainDoc = R"(Fields of one snapshot on a grid: CoarseGrainer(grid, width, ...) fed this
snapshot alone (see CoarseGrainer and CoarseGrainer.add for the keys, defaults, layout and units).)";

}  // namespace

void bind_cg(py::module_& m) {
  m.attr("HAS_CG") = true;
  py::class_<cg::Accumulator>(m, "CoarseGrainer", kCoarseGrainerDoc)
      .def(py::init([](const py::dict& grid, double width, double cutoff, const std::string& kernel, bool momentum,
                       bool kinetic_stress, bool contact_stress, const std::string& contact_integral,
                       std::optional<int> segment_order, std::size_t block_size, int threads) {
             const Options o{width, cutoff, kernel, momentum, kinetic_stress, contact_stress, contact_integral,
                             segment_order, block_size, threads};
             return std::make_unique<cg::Accumulator>(settings_of(grid, o));
           }),
           "grid"_a, "width"_a, "cutoff"_a = 3.0, "kernel"_a = "gaussian", "momentum"_a = true,
           "kinetic_stress"_a = true, "contact_stress"_a = true, "contact_integral"_a = "exact",
           "segment_order"_a = py::none(), "block_size"_a = 1, "threads"_a = 0)
      .def(
          "add", [](cg::Accumulator& acc, const py::dict& snap) { acc.add(snapshot_for(snap, acc.settings())); },
          "snapshot"_a, kAddDoc)
      .def_property_readonly("snapshots", &cg::Accumulator::snapshots, "Number of snapshots added.")
      .def(
          "result", [](const cg::Accumulator& acc) { return result_of(acc.result()); },
          "Time averages and standard errors of everything added so far (see the class docstring).");

  m.def(
      "coarse_grain",
      [](const py::dict& snap, const py::dict& grid, double width, double cutoff, const std::string& kernel,
         bool momentum, bool kinetic_stress, bool contact_stress, const std::string& contact_integral,
         std::optional<int> segment_order, int threads) {
        const Options o{width, cutoff, kernel, momentum, kinetic_stress, contact_stress, contact_integral,
                        segment_order, 1, threads};
        const cg::Settings s = settings_of(grid, o);
        return result_of(cg::coarse_grain(s, snapshot_for(snap, s)));
      },
      "snapshot"_a, "grid"_a, "width"_a, "cutoff"_a = 3.0, "kernel"_a = "gaussian", "momentum"_a = true,
      "kinetic_stress"_a = true, "contact_stress"_a = true, "contact_integral"_a = "exact",
      "segment_order"_a = py::none(), "threads"_a = 0, kCoarseGrainDoc);
}

}  // namespace hourglass::python
