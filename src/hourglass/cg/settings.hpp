#pragma once
// Everything that defines a coarse-graining: kernel, width, cut-off, grid, fields, statistics.
#include <cstddef>
#include <string>

#include "hourglass/cg/grid.hpp"
#include "hourglass/cg/kernel.hpp"

namespace hourglass::cg {

// Which groups of fields to compute. Density (and solid fraction) is always computed: every other
// field needs it. Kinetic stress needs momentum and is computed in both V conventions (below).
struct FieldSelection {
  bool momentum = true;        // momentum density and velocity V = P / rho
  bool kinetic_stress = true;  // implies momentum
  bool contact_stress = true;  // needs snapshots with contacts (else an error)
};

// How the contact stress's line integral is evaluated on axisymmetric grids (Cartesian, planar
// and points grids always use the closed forms).
enum class ContactIntegral {
  exact,  // ring moments integrated along the branch, split where the reach of the field point
          // begins or ends (agrees with brute force to ~4e-5 of the field's maximum at order 6)
  nodes,  // approximate: segment_order Gauss-Legendre point sources along each branch, no
          // splitting (faster; error measured in tests/cg and docs/cg.md)
};
std::string to_string(ContactIntegral c);

// The kinetic stress on axisymmetric grids (other grids evaluate Eq. 2 at the field point).
enum class AxisymmetricKinetic {
  exact,          // the azimuthal average of Eq. 2: v' = v - V with V = P / rho of the 3D field at
                  // each point of the ring (a quadrature over the ring's angles, see
                  // ring_kinetic.hpp)
  ring_velocity,  // v' relative to the ring's velocity P_ring / rho_ring: cheaper, and adds
                  // rho Var_theta(V), the azimuthal variance of the snapshot's velocity field
};
std::string to_string(AxisymmetricKinetic k);

struct Settings {
  KernelKind kernel = KernelKind::gaussian;
  double width = 0.0;   // w [m]: the Gaussian's standard deviation (Lucy: support h = cutoff * w)
  double cutoff = 3.0;  // c: support radius h = c w, in units of w
  GridSpec grid;
  FieldSelection fields;
  // Temporal statistics: consecutive snapshots are grouped in blocks of this many; the standard
  // error of every time-averaged field is the sample standard deviation of its block means
  // divided by sqrt(number of complete blocks) (NaN with fewer than two complete blocks).
  // Snapshots of an unfinished last block count in the mean but not in the error.
  std::size_t block_size = 1;
  // Gauss-Legendre points per piece of a contact's branch segment where no closed form applies
  // (axisymmetric grids; Lucy kernel in Cartesian grids).
  int segment_order = 6;
  ContactIntegral contact_integral = ContactIntegral::exact;
  AxisymmetricKinetic axisymmetric_kinetic = AxisymmetricKinetic::exact;
  // OpenMP threads (0: the OpenMP default). Results do not depend on it: each field point sums
  // its contributions in particle order whatever the thread count.
  int threads = 0;

  void validate() const;  // throws ConfigError naming the bad setting
};

// Why the kernel cannot resolve the grid, or "" when it can: the support c w must reach a grid
// point from anywhere inside a grid cell (half the cell's diagonal over the regular axes with more
// than one point, or half the step of a line's evenly spaced points; other point lists are not
// checked), or grains there touch no field point and their mass is lost (all of it: zero fields
// for 1e-9 m on a mm grid).
std::string kernel_resolution_problem(const Settings& settings);

}  // namespace hourglass::cg
