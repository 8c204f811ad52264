#include "hourglass/cg/grid.hpp"

#include <cmath>

#include <fmt/format.h>

#include "hourglass/core/error.hpp"

namespace hourglass::cg {

std::string to_string(GridKind k) {
  switch (k) {
    case GridKind::cartesian: return "cartesian";
    case GridKind::planar: return "planar";
    case GridKind::axisymmetric: return "axisymmetric";
    default: return "points";
  }
}

std::string to_string(Plane p) { return p == Plane::xz ? "xz" : "xy"; }

Axis Axis::with_spacing(double lo, double hi, double spacing) {
  if (!(spacing > 0.0) || !(hi >= lo)) throw ConfigError("axis needs max >= min and a positive spacing");
  const double steps = std::round((hi - lo) / spacing);
  if (steps > 1e7) throw ConfigError("axis has more than 1e7 points");
  Axis a;
  a.lo = lo;
  a.n = static_cast<int>(steps) + 1;
  a.hi = lo + steps * spacing;
  return a;
}

GridSpec GridSpec::cartesian(Axis x, Axis y, Axis z) {
  GridSpec g;
  g.kind = GridKind::cartesian;
  g.axes = {x, y, z};
  return g;
}

GridSpec GridSpec::planar(Plane plane, Axis first, Axis second) {
  GridSpec g;
  g.kind = GridKind::planar;
  g.plane = plane;
  g.axes = {first, second, Axis{}};
  return g;
}

GridSpec GridSpec::axisymmetric(Axis r, Axis z, double axis_x, double axis_y) {
  GridSpec g;
  g.kind = GridKind::axisymmetric;
  g.axes = {r, z, Axis{}};
  g.axis_x = axis_x;
  g.axis_y = axis_y;
  return g;
}

GridSpec GridSpec::point_list(std::vector<Vec3> pts, int dim, Plane plane) {
  GridSpec g;
  g.kind = GridKind::points;
  g.points = std::move(pts);
  g.points_dim = dim;
  g.plane = plane;
  return g;
}

GridSpec GridSpec::line(const Vec3& a, const Vec3& b, int n, int dim, Plane plane) {
  if (n < 1) throw ConfigError("a line profile needs at least one point");
  std::vector<Vec3> pts;
  pts.reserve(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    const double s = n == 1 ? 0.0 : static_cast<double>(k) / (n - 1);
    pts.push_back(a + s * (b - a));
  }
  return point_list(std::move(pts), dim, plane);
}

std::size_t GridSpec::size() const {
  switch (kind) {
    case GridKind::cartesian:
      return static_cast<std::size_t>(axes[0].n) * static_cast<std::size_t>(axes[1].n) *
             static_cast<std::size_t>(axes[2].n);
    case GridKind::planar:
    case GridKind::axisymmetric:
      return static_cast<std::size_t>(axes[0].n) * static_cast<std::size_t>(axes[1].n);
    default: return points.size();
  }
}

int GridSpec::kernel_dim() const {
  if (kind == GridKind::planar) return 2;
  if (kind == GridKind::points) return points_dim;
  return 3;
}

int GridSpec::vector_dim() const { return kernel_dim(); }

int GridSpec::regular_axes() const {
  switch (kind) {
    case GridKind::cartesian: return 3;
    case GridKind::points: return 0;
    default: return 2;
  }
}

std::vector<std::string> GridSpec::component_names() const {
  if (kind == GridKind::axisymmetric) return {"r", "theta", "z"};
  if (kernel_dim() == 2) return plane == Plane::xz ? std::vector<std::string>{"x", "z"} : std::vector<std::string>{"x", "y"};
  return {"x", "y", "z"};
}

std::vector<std::string> GridSpec::axis_names() const {
  switch (kind) {
    case GridKind::cartesian: return {"x", "y", "z"};
    case GridKind::axisymmetric: return {"r", "z"};
    case GridKind::planar: return component_names();
    default: return {};
  }
}

Vec3 GridSpec::point(std::size_t index) const {
  switch (kind) {
    case GridKind::cartesian: {
      const auto n0 = static_cast<std::size_t>(axes[0].n), n1 = static_cast<std::size_t>(axes[1].n);
      const auto i0 = static_cast<int>(index % n0), i1 = static_cast<int>((index / n0) % n1),
                 i2 = static_cast<int>(index / (n0 * n1));
      return {axes[0].at(i0), axes[1].at(i1), axes[2].at(i2)};
    }
    case GridKind::planar: {
      const auto n0 = static_cast<std::size_t>(axes[0].n);
      const double u = axes[0].at(static_cast<int>(index % n0)), v = axes[1].at(static_cast<int>(index / n0));
      return plane == Plane::xz ? Vec3{u, 0.0, v} : Vec3{u, v, 0.0};
    }
    case GridKind::axisymmetric: {
      const auto n0 = static_cast<std::size_t>(axes[0].n);
      return {axis_x + axes[0].at(static_cast<int>(index % n0)), axis_y, axes[1].at(static_cast<int>(index / n0))};
    }
    default: return points[index];
  }
}

void GridSpec::validate() const {
  const auto names = axis_names();
  for (int a = 0; a < regular_axes(); ++a) {
    const Axis& ax = axes[static_cast<std::size_t>(a)];
    const auto& nm = names[static_cast<std::size_t>(a)];
    if (ax.n < 1) throw ConfigError(fmt::format("grid axis '{}' needs at least 1 point (got {})", nm, ax.n));
    if (!std::isfinite(ax.lo) || !std::isfinite(ax.hi))
      throw ConfigError(fmt::format("grid axis '{}' has a non-finite bound", nm));
    if (ax.n > 1 && !(ax.hi > ax.lo))
      throw ConfigError(fmt::format("grid axis '{}': max ({:g} m) must exceed min ({:g} m) when it has {} points",
                                    nm, ax.hi, ax.lo, ax.n));
  }
  if (kind == GridKind::axisymmetric && axes[0].lo < 0.0)
    throw ConfigError(fmt::format("axisymmetric grid: r_min must be >= 0 (got {:g} m)", axes[0].lo));
  if (kind == GridKind::points) {
    if (points.empty()) throw ConfigError("points grid has no points");
    if (points_dim != 2 && points_dim != 3) throw ConfigError("points grid dimension must be 2 or 3");
  }
  if (size() > 200'000'000) throw ConfigError(fmt::format("grid has {} points (limit 2e8)", size()));
}

}  // namespace hourglass::cg
