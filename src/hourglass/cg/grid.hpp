#pragma once
// Where fields are evaluated. Four kinds of grid share one engine:
//   cartesian     regular 3D box (x, y, z); 3D kernel; Cartesian components
//   planar        regular 2D grid in the x-z plane (slabs, gravity along -z) or the x-y plane
//                 (tracking data with dim == 2); 2D kernel on the in-plane coordinates; in-plane
//                 components only
//   axisymmetric  regular (r, z) grid about an axis parallel to z through (axis_x, axis_y); the
//                 exact azimuthal average of the 3D kernel; components in the (r, theta, z) basis
//   points        any list of points, e.g. a 1D profile along a line (GridSpec::line); 3D kernel
//                 (or 2D in `plane` when points_dim == 2); Cartesian components
// A regular axis with n == 1 is a single coordinate `lo` (a 1D profile along z at r = 0 is an
// axisymmetric grid with r = {0}).
//
// Point ordering (and the layout of every field array): the first axis varies fastest, i.e.
// index = i0 + n0 * (i1 + n1 * i2), components innermost. For axisymmetric grids axis 0 is r and
// axis 1 is z; for planar grids axis 0 / 1 are the plane's two coordinates (x, z) or (x, y).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include "hourglass/core/vec3.hpp"

namespace hourglass::cg {

enum class GridKind { cartesian, planar, axisymmetric, points };
enum class Plane { xz, xy };

std::string to_string(GridKind k);
std::string to_string(Plane p);

struct Axis {
  double lo = 0.0, hi = 0.0;  // [m]; hi == lo when n == 1
  int n = 1;                  // number of points, lo and hi included
  double at(int k) const { return n == 1 ? lo : lo + (hi - lo) * static_cast<double>(k) / (n - 1); }
  double spacing() const { return n == 1 ? 0.0 : (hi - lo) / (n - 1); }
  // Indices [first, last] of the points between x_lo and x_hi; empty if first > last.
  void indices_within(double x_lo, double x_hi, int& first, int& last) const {
    if (n == 1) {
      first = (lo > x_lo && lo < x_hi) ? 0 : 1;
      last = 0;
      return;
    }
    const double dx = spacing();
    const double f = std::ceil((x_lo - lo) / dx);
    const double l = std::floor((x_hi - lo) / dx);
    first = static_cast<int>(std::max(0.0, std::min(f, static_cast<double>(n))));
    last = static_cast<int>(std::min(static_cast<double>(n - 1), std::max(l, -1.0)));
  }
  // An axis from lo to hi with the given spacing (hi is rounded to a whole number of steps).
  static Axis with_spacing(double lo, double hi, double spacing);
};

struct GridSpec {
  GridKind kind = GridKind::cartesian;
  std::array<Axis, 3> axes{};  // cartesian: x, y, z; planar: 2 in-plane; axisymmetric: r, z
  Plane plane = Plane::xz;     // planar grids, and points with points_dim == 2
  double axis_x = 0.0, axis_y = 0.0;  // axisymmetric: the axis (parallel to z) [m]
  std::vector<Vec3> points;    // points grids [m]
  int points_dim = 3;

  static GridSpec cartesian(Axis x, Axis y, Axis z);
  static GridSpec planar(Plane plane, Axis first, Axis second);
  static GridSpec axisymmetric(Axis r, Axis z, double axis_x = 0.0, double axis_y = 0.0);
  static GridSpec point_list(std::vector<Vec3> pts, int dim = 3, Plane plane = Plane::xz);
  // n points evenly from a to b inclusive (a 1D profile along a line).
  static GridSpec line(const Vec3& a, const Vec3& b, int n, int dim = 3, Plane plane = Plane::xz);

  std::size_t size() const;         // number of field points
  int kernel_dim() const;           // D of the kernel: 3, or 2 for planar / 2D points
  int vector_dim() const;           // components of a vector field: 3, or 2 in a plane
  int regular_axes() const;         // 3 cartesian, 2 planar/axisymmetric, 0 points
  std::vector<std::string> component_names() const;  // vector components, e.g. {"r","theta","z"}
  std::vector<std::string> axis_names() const;       // e.g. {"r","z"}
  // Cartesian position of field point `index` (for axisymmetric grids, at azimuth 0: x = axis_x + r).
  Vec3 point(std::size_t index) const;
  // Throws hourglass::ConfigError when the spec is inconsistent (n < 1, hi < lo, r < 0 ...).
  void validate() const;
};

}  // namespace hourglass::cg
