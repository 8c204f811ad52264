#pragma once
// Coarse-graining kernels phi(R): normalised weight functions of the distance R between a field
// point and a particle (or a point of a contact's branch segment). The engine is written once
// against the small interface below; a kernel is a template parameter, never a copy of the engine.
//
// Every kernel provides, in D = 1, 2 or 3 dimensions:
//   radius()                 support radius h [m]: phi = 0 for R >= h
//   value(R2)                phi at squared distance R2 [m^-D]
//   segment(q, d, L2)        integral over s in [0, 1] of phi(|q - s d|), q = field point minus the
//                            segment start, d = segment end minus start, L2 = |d|^2  [m^-D]
//   ring(dm2, rr)            the exact azimuthal (ring) average of the 3D kernel, see RingMoments
#include <array>
#include <cmath>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

namespace hourglass::cg {

enum class KernelKind { gaussian, lucy };

std::string to_string(KernelKind k);

// The ring moments of a 3D kernel about an axis. A particle at distance rho from the axis and a
// field ring of radius r in the same or another horizontal plane, with meridional distance
// dm = |(r - rho, z - z_p)|, see the particle at 3D distance R(t)^2 = dm^2 + 2 r rho (1 - cos t),
// t = azimuth difference. Then
//   m0 = <phi>,  m1 = <phi cos t>,  m2 = <phi cos 2t>,   <.> = (1 / 2 pi) integral over t in [-pi, pi]
// (the sine moments vanish by symmetry). These are all the azimuthal average of scalars, vectors
// and tensors in the cylindrical basis needs. For the uncut Gaussian they are exp(-(r^2+rho^2+dz^2)
// / 2w^2) times I0, I1, I2 of r rho / w^2; the cut at R = h restricts t to |t| < t_max, and the
// moments here are those of the cut kernel, evaluated to ~1e-12 relative.
struct RingMoments {
  double m0 = 0.0, m1 = 0.0, m2 = 0.0;
};

// Gaussian phi(R) = N exp(-R^2 / 2 w^2) for R < c w, renormalised so it integrates to one over
// the D-ball of radius c w.
class GaussianKernel {
 public:
  GaussianKernel(double width, double cutoff, int dim);
  double width() const { return w_; }
  double cutoff() const { return c_; }
  int dim() const { return dim_; }
  double radius() const { return h_; }
  double radius2() const { return h2_; }
  double norm() const { return norm_; }
  double value(double r2) const { return r2 < h2_ ? norm_ * std::exp(-r2 * inv_2w2_) : 0.0; }
  // Closed form: N exp(-perp^2 / 2w^2) sqrt(pi/2) w / L [erf(...) - erf(...)], clipped to the
  // part of the segment inside the cut-off sphere.
  double segment(double q_dot_d, double q2, double l2) const;
  RingMoments ring(double dm2, double rr) const;
  // The same, evaluated directly (series far from the axis, quadrature near it); ring() uses a
  // table of this far from the axis (interpolation error ~2e-9 of the peak).
  RingMoments ring_direct(double dm2, double rr) const;

  struct RingTable;

 private:
  double w_, c_, h_, h2_, inv_2w2_, norm_;
  int dim_;
  std::shared_ptr<const RingTable> table_;
};

// Lucy's polynomial phi(R) = N (1 + 3 R/h)(1 - R/h)^3 for R < h, with support radius h = c w
// (`width` w and `cutoff` c as for the Gaussian, so the same settings select the same reach).
class LucyKernel {
 public:
  LucyKernel(double width, double cutoff, int dim);
  double width() const { return w_; }
  double cutoff() const { return c_; }
  int dim() const { return dim_; }
  double radius() const { return h_; }
  double radius2() const { return h2_; }
  double norm() const { return norm_; }
  double value(double r2) const {
    if (r2 >= h2_) return 0.0;
    const double q = std::sqrt(r2) * inv_h_;
    const double a = 1.0 - q;
    return norm_ * (1.0 + 3.0 * q) * a * a * a;
  }
  // Closed form (a polynomial plus an asinh term) on the part of the segment inside the support.
  double segment(double q_dot_d, double q2, double l2) const;
  RingMoments ring(double dm2, double rr) const;

 private:
  double w_, c_, h_, h2_, inv_h_, norm_;
  int dim_;
};

// Integral of a D-dimensional cut Gaussian's unnormalised profile exp(-R^2/2w^2) over the ball
// of radius c w, divided by (2 pi w^2)^(D/2): the fraction of the full Gaussian kept by the cut.
double gaussian_mass_fraction(double cutoff, int dim);

}  // namespace hourglass::cg
