// Coarse-graining bindings: the cg/ engine on numpy arrays. A snapshot is a dict shaped like
// hourglass.read_snapshot()'s (position, velocity (N, 3), radius, mass, id, optional
// pair_contacts / wall_contacts dicts), so any particle data, from any code or experiment, can be
// coarse-grained from a notebook.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <memory>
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


py::object required(const py::dict& d, const char* key, const char* what) {
  if (!d.contains(key)) throw Error(std::string(what) + ": '" + key + "' is required");
  return d[key];
}

cg::Axis axis_of(const py::handle& spec, const char* name) {
  // (lo, hi, n) or a single number (one coordinate).
  if (py::isinstance<py::float_>(spec) || py::isinstance<py::int_>(spec)) {
    cg::Axis a;
    a.lo = a.hi = spec.cast<double>();
    a.n = 1;
    return a;
  }
  const auto t = spec.cast<std::vector<double>>();
  if (t.size() != 3) throw Error(std::string("grid axis '") + name + "': give (min, max, points) or one number");
  cg::Axis a;
  a.lo = t[0];
  a.hi = t[1];
  a.n = static_cast<int>(t[2]);
  return a;
}

cg::GridSpec grid_of(const py::dict& g) {
  const std::string kind = g.contains("kind") ? g["kind"].cast<std::string>() : "";
  if (kind == "cartesian") return cg::GridSpec::cartesian(axis_of(g["x"], "x"), axis_of(g["y"], "y"), axis_of(g["z"], "z"));
  if (kind == "axisymmetric") {
    const double ax = g.contains("axis_x") ? g["axis_x"].cast<double>() : 0.0;
    const double ay = g.contains("axis_y") ? g["axis_y"].cast<double>() : 0.0;
    return cg::GridSpec::axisymmetric(axis_of(g["r"], "r"), axis_of(g["z"], "z"), ax, ay);
  }
  if (kind == "planar") {
    const std::string plane = g.contains("plane") ? g["plane"].cast<std::string>() : "xz";
    if (plane == "xz") return cg::GridSpec::planar(cg::Plane::xz, axis_of(g["x"], "x"), axis_of(g["z"], "z"));
    if (plane == "xy") return cg::GridSpec::planar(cg::Plane::xy, axis_of(g["x"], "x"), axis_of(g["y"], "y"));
    throw Error("planar grid: plane must be 'xz' or 'xy', not '" + plane + "'");
  }
  if (kind == "points") {
    const Doubles pts = vector_rows(required(g, "points", "points grid"), -1, "grid 'points'");
    std::vector<Vec3> v;
    for (py::ssize_t k = 0; k + 2 < pts.size(); k += 3) v.emplace_back(pts.data()[k], pts.data()[k + 1], pts.data()[k + 2]);
    const int dim = g.contains("dim") ? g["dim"].cast<int>() : 3;
    return cg::GridSpec::point_list(std::move(v), dim);
  }
  throw Error("grid: 'kind' must be cartesian, axisymmetric, planar or points, not '" + kind + "'");
}

template <class T>
std::vector<T> copy_of(const py::array_t<T, py::array::c_style | py::array::forcecast>& a) {
  return std::vector<T>(a.data(), a.data() + a.size());
}

}  // namespace

// Shapes and dtypes are checked here (positions (N, 3), never (3, N)); finiteness and signs of the
// values by the engine, as for any snapshot.
Snapshot snapshot_of(const py::dict& d) {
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
    const Int64s i = integers(required(c, "i", "pair_contacts"), -1, "pair_contacts 'i'");
    const py::ssize_t m = i.shape(0);
    s.pair_contacts.i = copy_of(i);
    s.pair_contacts.j = copy_of(integers(required(c, "j", "pair_contacts"), m, "pair_contacts 'j'"));
    s.pair_contacts.force = copy_of(vector_rows(required(c, "force", "pair_contacts"), m, "pair_contacts 'force'"));
    s.pair_contacts.branch = copy_of(vector_rows(required(c, "branch", "pair_contacts"), m, "pair_contacts 'branch'"));
    s.has_contacts = true;
  }
  if (d.contains("wall_contacts")) {
    const py::dict c = d["wall_contacts"].cast<py::dict>();
    const Int64s id = integers(required(c, "id", "wall_contacts"), -1, "wall_contacts 'id'");
    const py::ssize_t m = id.shape(0);
    s.wall_contacts.id = copy_of(id);
    const auto walls = copy_of(integers(required(c, "wall", "wall_contacts"), m, "wall_contacts 'wall'"));
    s.wall_contacts.wall.assign(walls.begin(), walls.end());
    s.wall_contacts.force = copy_of(vector_rows(required(c, "force", "wall_contacts"), m, "wall_contacts 'force'"));
    s.wall_contacts.point = copy_of(vector_rows(required(c, "point", "wall_contacts"), m, "wall_contacts 'point'"));
    s.has_contacts = true;
  }
  return s;
}

namespace {

cg::Settings settings_of(const py::dict& grid, double width, double cutoff, const std::string& kernel, bool momentum,
                         bool kinetic, bool contact, int threads) {
  cg::Settings s;
  if (kernel == "gaussian") s.kernel = cg::KernelKind::gaussian;
  else if (kernel == "lucy") s.kernel = cg::KernelKind::lucy;
  else throw Error("kernel must be 'gaussian' or 'lucy', not '" + kernel + "'");
  s.width = width;
  s.cutoff = cutoff;
  s.grid = grid_of(grid);
  s.fields.momentum = momentum || kinetic;
  s.fields.kinetic_stress = kinetic;
  s.fields.contact_stress = contact;
  s.threads = threads;
  return s;
}

// Field arrays shaped by the grid, slowest axis first: cartesian (nz, ny, nx[, c]), planar and
// axisymmetric (n1, n0[, c]) i.e. (nz, nx) / (nz, nr), points (n[, c]).
py::dict result_of(const cg::FieldSet& fs_) {
  const cg::GridSpec& g = fs_.grid();
  std::vector<py::ssize_t> shape;
  if (g.kind == cg::GridKind::cartesian) shape = {g.axes[2].n, g.axes[1].n, g.axes[0].n};
  else if (g.kind == cg::GridKind::points) shape = {static_cast<py::ssize_t>(g.size())};
  else shape = {g.axes[1].n, g.axes[0].n};
  py::dict fields;
  for (const auto& f : fs_.fields) {
    auto s = shape;
    if (f.ncomp() > 1) s.push_back(static_cast<py::ssize_t>(f.ncomp()));
    py::array_t<double> mean(s), err(s);
    std::copy(f.mean.begin(), f.mean.end(), mean.mutable_data());
    std::copy(f.stderr_.begin(), f.stderr_.end(), err.mutable_data());
    fields[f.name.c_str()] = py::dict("mean"_a = mean, "stderr"_a = err, "unit"_a = f.unit, "components"_a = f.components,
                                      "description"_a = f.description);
  }
  py::dict axes;
  const auto names = g.axis_names();
  for (int a = 0; a < g.regular_axes() && a < static_cast<int>(names.size()); ++a) {
    std::vector<double> c;
    for (int k = 0; k < g.axes[static_cast<std::size_t>(a)].n; ++k) c.push_back(g.axes[static_cast<std::size_t>(a)].at(k));
    axes[names[static_cast<std::size_t>(a)].c_str()] = py::array_t<double>(static_cast<py::ssize_t>(c.size()), c.data());
  }
  return py::dict("fields"_a = fields, "axes"_a = axes, "snapshots"_a = fs_.snapshots, "blocks"_a = fs_.blocks,
                  "metadata"_a = fs_.metadata);
}

}  // namespace

void bind_cg(py::module_& m) {
  m.attr("HAS_CG") = true;
  py::class_<cg::Accumulator>(m, "CoarseGrainer",
                              "Time-averaged Goldhirsch fields of a series of snapshots (add one at a time).")
      .def(py::init([](const py::dict& grid, double width, double cutoff, const std::string& kernel, bool momentum,
                       bool kinetic_stress, bool contact_stress, std::size_t block_size, int threads) {
             auto s = settings_of(grid, width, cutoff, kernel, momentum, kinetic_stress, contact_stress, threads);
             s.block_size = block_size;
             return std::make_unique<cg::Accumulator>(s);
           }),
           "grid"_a, "width"_a, "cutoff"_a = 3.0, "kernel"_a = "gaussian", "momentum"_a = true,
           "kinetic_stress"_a = true, "contact_stress"_a = false, "block_size"_a = 1, "threads"_a = 0,
           "grid: dict, e.g. {'kind': 'axisymmetric', 'r': (0, 0.5, 65), 'z': (0, 1, 129)}; width w [m]")
      .def("add", [](cg::Accumulator& acc, const py::dict& snap) { acc.add(snapshot_of(snap)); }, "snapshot"_a)
      .def_property_readonly("snapshots", &cg::Accumulator::snapshots)
      .def("result", [](const cg::Accumulator& acc) { return result_of(acc.result()); });

  m.def(
      "coarse_grain",
      [](const py::dict& snap, const py::dict& grid, double width, double cutoff, const std::string& kernel,
         bool contact_stress, int threads) {
        const auto s = settings_of(grid, width, cutoff, kernel, true, true, contact_stress, threads);
        return result_of(cg::coarse_grain(s, snapshot_of(snap)));
      },
      "snapshot"_a, "grid"_a, "width"_a, "cutoff"_a = 3.0, "kernel"_a = "gaussian", "contact_stress"_a = false,
      "threads"_a = 0, "Fields of one snapshot (dict as from hourglass.read_snapshot) on a grid.");
}

}  // namespace hourglass::python
