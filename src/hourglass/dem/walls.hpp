#pragma once
// Walls as closest-point queries. A wall reports the point of its surface nearest to a sphere
// centre; the contact normal runs from that point to the centre and the overlap is radius minus
// distance. Edges come out of the same query: on an open orifice the nearest point of a grain above
// the hole is on the rim circle, so the rim acts as a real circular edge (no ghost plane, no
// falling through the plate); a slit gives two straight edges, a finite rectangle four, a cone its
// two rim circles.
//
// `Wall` is plain data (trivially copyable: a GPU backend can copy an array of them); its name
// lives beside it (dem/wall_set.hpp). A triangle mesh is a wall of kind `mesh` whose triangles are
// in WallSet::meshes[mesh]; it gives several contacts per grain (dem/triangle_mesh.hpp), so
// closest_point() offers nothing for it.
#include <cmath>
#include <cstdint>
#include <type_traits>

#include "hourglass/core/host_device.hpp"

namespace hourglass::dem {

enum class WallKind : std::int32_t {
  plane = 0,          // infinite plane through `origin` with unit normal `normal`
  rectangle = 1,      // axis-aligned rectangle: normal along `axis`, at origin[axis], bounds lo/hi
  cylinder = 2,       // inner side of a vertical cylinder around (origin.x, origin.y), z in [lo.z, hi.z]
  orifice_plane = 3,  // horizontal plane z = origin.z with a circular hole of `hole` radius (when open)
  slit_plane = 4,     // horizontal plane z = origin.z with a slit |x - origin.x| < hole (when open)
  cone = 5,           // inner side of a vertical cone around (origin.x, origin.y): radius `radius` at
                      // z = lo.z, `radius_top` at z = hi.z (a conical hopper: radius < radius_top)
  mesh = 6,           // triangles of WallSet::meshes[mesh]
};

struct Wall {
  WallKind kind = WallKind::plane;
  std::int32_t axis = 2;
  std::int32_t mesh = -1;     // index of the mesh (kind mesh)
  std::int32_t material = 0;  // the wall's material (EngineSettings::materials; 0 with one)
  double origin[3] = {0, 0, 0};
  double normal[3] = {0, 0, 1};
  double lo[3] = {-INFINITY, -INFINITY, -INFINITY};
  double hi[3] = {INFINITY, INFINITY, INFINITY};
  double radius = 0.0;      // cylinder radius; cone radius at lo.z [m]
  double radius_top = 0.0;  // cone radius at hi.z [m]
  double hole = 0.0;        // orifice radius or slit half-width [m]
  bool open = false;        // whether the orifice/slit is open
  double mu = -1.0;         // this wall's Coulomb friction (the slab's plates); < 0: the run's wall value

  // Nearest surface point to (px, py, pz). Returns false when the wall has no point to offer
  // (a grain exactly on the axis of a cylinder, cone or hole is far from every surface point;
  // a mesh answers through its own query).
  HOURGLASS_HD bool closest_point(double px, double py, double pz, double& qx, double& qy, double& qz) const {
    switch (kind) {
      case WallKind::plane: {
        const double d = (px - origin[0]) * normal[0] + (py - origin[1]) * normal[1] + (pz - origin[2]) * normal[2];
        qx = px - d * normal[0]; qy = py - d * normal[1]; qz = pz - d * normal[2];
        return true;
      }
      case WallKind::rectangle: {
        double q[3] = {px, py, pz};
        for (int k = 0; k < 3; ++k) {
          if (k == axis) q[k] = origin[k];
          else q[k] = std::fmin(std::fmax(q[k], lo[k]), hi[k]);
        }
        qx = q[0]; qy = q[1]; qz = q[2];
        return true;
      }
      case WallKind::cylinder: {
        const double dx = px - origin[0], dy = py - origin[1];
        const double rho = std::sqrt(dx * dx + dy * dy);
        if (rho == 0.0) return false;
        qx = origin[0] + radius * dx / rho;
        qy = origin[1] + radius * dy / rho;
        qz = std::fmin(std::fmax(pz, lo[2]), hi[2]);
        return true;
      }
      case WallKind::orifice_plane: {
        qz = origin[2];
        const double dx = px - origin[0], dy = py - origin[1];
        const double rho2 = dx * dx + dy * dy;
        if (!open || rho2 >= hole * hole) { qx = px; qy = py; return true; }
        if (rho2 == 0.0) return false;
        const double s = hole / std::sqrt(rho2);
        qx = origin[0] + s * dx; qy = origin[1] + s * dy;
        return true;
      }
      case WallKind::slit_plane: {
        qz = origin[2];
        qy = py;
        const double dx = px - origin[0];
        if (!open || std::fabs(dx) >= hole) { qx = px; return true; }
        qx = origin[0] + (dx >= 0.0 ? hole : -hole);
        return true;
      }
      case WallKind::cone: {
        // In the meridian half-plane of the point: the nearest point of the segment from
        // (radius, lo.z) to (radius_top, hi.z) to (rho, pz).
        const double dx = px - origin[0], dy = py - origin[1];
        const double rho = std::sqrt(dx * dx + dy * dy);
        if (rho == 0.0) return false;
        const double sr = radius_top - radius, sz = hi[2] - lo[2];
        const double t = std::fmin(std::fmax(((rho - radius) * sr + (pz - lo[2]) * sz) / (sr * sr + sz * sz), 0.0), 1.0);
        const double qr = radius + t * sr;
        qx = origin[0] + qr * dx / rho;
        qy = origin[1] + qr * dy / rho;
        qz = lo[2] + t * sz;
        return true;
      }
      case WallKind::mesh:
        return false;
    }
    return false;
  }
};

// The grain-wall contact constants on wall w: the run's, with the wall's own friction where it has one.
template <class Params>
HOURGLASS_HD_INLINE Params params_on_wall(const Params& pw, const Wall& w) {
  Params p = pw;
  if (w.mu >= 0.0) p.tangential.mu = w.mu;
  return p;
}

static_assert(std::is_trivially_copyable_v<Wall> && std::is_standard_layout_v<Wall>,
              "a Wall must stay plain data (copied as bytes to other devices)");

}  // namespace hourglass::dem
