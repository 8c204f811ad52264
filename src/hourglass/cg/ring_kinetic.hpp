#pragma once
// The kinetic stress of Eq. 2 exactly averaged over the azimuth of an axisymmetric grid
// (AxisymmetricKinetic::exact). Eq. 2 is not linear in the particle data (P P / rho), so the ring
// moments that make density, momentum and the stresses' linear parts exact do not apply: on each
// ring (r, z) the 3D fields rho, P and sum m v v phi are evaluated at the angles
// theta_j = 2 pi j / n, sum m v' v' phi = sum m v v phi - P P / rho is rotated into the
// (r, theta, z) basis of theta_j there, and the mean over j is the ring's value. The trapezoid
// rule in theta is corrected at the ends of each grain's arc for the cut kernel's jump
// (docs/cg.md, "The azimuthal average of the kinetic stress").
#include <cstddef>
#include <cstdint>
#include <vector>

#include "hourglass/cg/grid.hpp"

namespace hourglass::cg {

// The number n of angles on a ring of radius r [m] for kernel width w [m]: one per w / 8 of arc,
// at least 8 (the quadrature's error falls as 1 / n^2; docs/cg.md says how 8 was chosen).
int kinetic_ring_angles(double r, double width);

// The angles of every ring of an r axis: ring k has n[k] of them, from off[k] in x, y (the ring's
// points relative to the axis [m]) and cs, sn (cos and sin of the angle).
struct RingAngles {
  std::vector<int> n;
  std::vector<std::size_t> off;
  std::vector<double> x, y, cs, sn;
  void make(const Axis& r_axis, double width);
};

// Particles in the frame of the axis: positions and velocities (3 per particle, Cartesian),
// masses, distances from the axis and azimuths.
struct RingParticles {
  const double *pos, *vel, *mass, *rho, *psi;
};

// sigma^k of rows z_first .. z_last from the particles `items` (those within reach of the rows),
// written to out[(kr + n_r kz) * stride + c], c = 0 .. 8 ((r, theta, z) components, row-major).
template <class Kernel>
void ring_kinetic_rows(const Kernel& k, const Axis& r_axis, const Axis& z_axis, const RingAngles& at,
                       const RingParticles& p, const std::vector<std::uint32_t>& items, int z_first, int z_last,
                       double* out, std::size_t stride);

}  // namespace hourglass::cg
