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
#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <cmath>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

namespace hourglass::cg {

enum class KernelKind { gaussian, lucy };

std::string to_string(KernelKind k);

// exp(x) for x <= 0 to ~1 ulp, in a form the compiler vectorises (glibc's vector exp is only
// declared under -ffast-math): x = k ln2 + r with |r| <= ln2 / 2 (Cody-Waite split of ln2),
// exp(r) by its Taylor polynomial of degree 11 (truncation < 1e-14 relative), 2^k written into
// the exponent bits. Valid for -700 <= x <= 0 (callers clamp: a clamp in here would be turned
// into a branch and stop the vectorisation).
inline double exp_nonpositive(double x) {
  // nearest integer to x / ln2 (x <= 0: truncating x / ln2 - 0.5 rounds it)
  const double k = static_cast<double>(static_cast<std::int64_t>(x * 1.4426950408889634 - 0.5));
  const double r = (x - k * 6.93147180369123816490e-01) - k * 1.90821492927058770002e-10;
  double p = 1.0 / 39916800.0;  // 1/11!
  p = p * r + 1.0 / 3628800.0;
  p = p * r + 1.0 / 362880.0;
  p = p * r + 1.0 / 40320.0;
  p = p * r + 1.0 / 5040.0;
  p = p * r + 1.0 / 720.0;
  p = p * r + 1.0 / 120.0;
  p = p * r + 1.0 / 24.0;
  p = p * r + 1.0 / 6.0;
  p = p * r + 0.5;
  p = p * r + 1.0;
  p = p * r + 1.0;
  const auto bits = static_cast<std::uint64_t>(static_cast<std::int64_t>(k) + 1023) << 52;
  return p * std::bit_cast<double>(bits);
}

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
  // An analytic profile: Gauss rules on it converge geometrically with the order.
  static constexpr bool analytic = true;
  GaussianKernel(double width, double cutoff, int dim);
  double width() const { return w_; }
  double cutoff() const { return c_; }
  int dim() const { return dim_; }
  double radius() const { return h_; }
  double radius2() const { return h2_; }
  double norm() const { return norm_; }
  double value(double r2) const { return r2 < h2_ ? norm_ * std::exp(-r2 * inv_2w2_) : 0.0; }
  // out[i] = value(r2[i]) to ~1 ulp, vectorised (exp_nonpositive).
  void values(std::size_t n, const double* r2, double* out) const;
  // The profile without the cut (at the cut's edge: the size of the kernel's jump there).
  double value_continued(double r2) const { return norm_ * std::exp(-r2 * inv_2w2_); }
  // Closed form: N exp(-perp^2 / 2w^2) sqrt(pi/2) w / L [erf(...) - erf(...)], clipped to the
  // part of the segment inside the cut-off sphere.
  double segment(double q_dot_d, double q2, double l2) const;
  RingMoments ring(double dm2, double rr) const {
    if (dm2 >= h2_) return {};
    if (rr < c_ * c_ * w_ * w_ || !table_) return ring_direct(dm2, rr);
    const double e = w_ * w_ / rr;  // 1 / kappa
    const double u = std::sqrt((h2_ - dm2) * inv_2w2_);
    const double scale = norm_ * std::exp(-dm2 * inv_2w2_) * std::sqrt(e);
    RingMoments m = table_->at(u, e);
    m.m0 *= scale;
    m.m1 *= scale;
    m.m2 *= scale;
    return m;
  }
  // ring() split for loops over a grid column: what depends only on r rho and (r - rho)^2 is
  // computed once per column (column()), what depends on dz once per row (z_factor()).
  struct Column {
    double rr = 0.0, dr2 = 0.0, scale = 0.0, fe = 0.0;
    int ie = 0;
    double we[3] = {0, 0, 0};
    bool table = false;
  };
  Column column(double rr, double dr2) const {
    Column c;
    c.rr = rr;
    c.dr2 = dr2;
    c.table = table_ && rr >= c_ * c_ * w_ * w_;
    if (c.table) {
      const double e = w_ * w_ / rr;
      c.scale = norm_ * std::exp(-dr2 * inv_2w2_) * std::sqrt(e);
      c.fe = e * table_->inv_de;
      c.ie = RingTable::e_index(c.fe);
      RingTable::lagrange3(c.fe - c.ie, c.we);
    }
    return c;
  }
  double z_factor(double dz2) const { return std::exp(-dz2 * inv_2w2_); }
  RingMoments ring(const Column& c, double dz2, double zf) const {
    const double dm2 = c.dr2 + dz2;
    if (dm2 >= h2_) return {};
    if (!c.table) return ring_direct(dm2, c.rr);
    const double u = std::sqrt((h2_ - dm2) * inv_2w2_);
    RingMoments m = table_->at(u, c.ie, c.we);
    const double scale = c.scale * zf;
    m.m0 *= scale;
    m.m1 *= scale;
    m.m2 *= scale;
    return m;
  }
  // The same, evaluated directly (series far from the axis, quadrature near it); ring() uses a
  // table of this far from the axis (interpolation error ~2e-9 of the peak).
  RingMoments ring_direct(double dm2, double rr) const;
  // ring() for n points at once: (dm2[i], rr[i]) -> m0[i], m1[i], m2[i], equal to ring() to
  // round-off. gauss[i], when given, is the point's N exp(-dm2 / 2w^2) (callers that can factor it
  // into a row's and a column's part), else it is computed here. The index and weight arithmetic
  // runs in vector registers over chunks of points, then the table reads one point at a time.
  void ring_batch(std::size_t n, const double* dm2, const double* rr, const double* gauss, double* m0, double* m1,
                  double* m2) const;
  // out[i] = scale exp(-d2[i] / 2w^2), vectorised; d2 beyond h^2 counts as h^2 (out of reach).
  void gauss_factors(std::size_t n, const double* d2, double* out, double scale) const;

  // Far from the axis (kappa = r rho / w^2 >= c^2) the ring moments, scaled as
  //   T_n(u, e) = sqrt(kappa) J_n,   u = sqrt(Q) = sqrt((h^2 - dm^2) / 2w^2),  e = 1 / kappa,
  // (J_n the moments of exp(-kappa (1 - cos t)) over the arc inside the cut) are smooth on the
  // rectangle [0, c/sqrt2] x [0, 1/c^2]; at e = 0 they tend to erf(u) / sqrt(2 pi). They are
  // tabulated once per cut-off and interpolated with Lagrange polynomials through 4 (u) x 3 (e)
  // nodes (in e they are smooth enough for a parabola: 3.4e-10 of the peak against 2.8e-10), which
  // replaces an erf, an exp and a series per call.
  struct RingTable {
    static constexpr int nu = 128, ne = 48;
    double c = 3.0, u_max = 0.0, e_max = 0.0, du = 0.0, de = 0.0, inv_du = 0.0, inv_de = 0.0;
    std::vector<double> t;  // ((iu * (ne + 1) + ie) * 4 + n), n = 3 is padding

    explicit RingTable(double cutoff);
    RingMoments at(double u, double e) const {
      const double fe = e * inv_de;
      const int ie = e_index(fe);
      double we[3];
      lagrange3(fe - ie, we);
      return at(u, ie, we);
    }
    RingMoments at(double u, int ie, const double* we) const {
      const double fu = u * inv_du;
      int iu = static_cast<int>(fu) - 1;
      iu = iu < 0 ? 0 : (iu > nu - 3 ? nu - 3 : iu);
      double wu[4];
      lagrange4(fu - iu, wu);
      // Entries are padded to four doubles (one 256-bit load in ring_batch).
      double m[4] = {0, 0, 0, 0};
      for (int a = 0; a < 4; ++a) {
        const double* row = &t[(static_cast<std::size_t>(iu + a) * (ne + 1) + static_cast<std::size_t>(ie)) * 4];
        double s[4];
        for (int n = 0; n < 4; ++n) s[n] = (we[0] * row[n] + we[1] * row[4 + n]) + we[2] * row[8 + n];
        for (int n = 0; n < 4; ++n) m[n] += wu[a] * s[n];
      }
      return {m[0], m[1], m[2]};
    }
    // The first of the three e nodes about fe = e / de (the nearest one in the middle).
    static int e_index(double fe) {
      const int ie = static_cast<int>(fe + 0.5) - 1;
      return ie < 0 ? 0 : (ie > ne - 2 ? ne - 2 : ie);
    }
    // Weights of the parabola through nodes 0, 1, 2 at x (in [0, 2]).
    static void lagrange3(double x, double* w) {
      w[0] = (x - 1.0) * (x - 2.0) * 0.5;
      w[1] = -x * (x - 2.0);
      w[2] = x * (x - 1.0) * 0.5;
    }
    // Weights of the cubic through nodes 0, 1, 2, 3 at x (in [0, 3]).
    static void lagrange4(double x, double* w) {
      const double x1 = x - 1.0, x2 = x - 2.0, x3 = x - 3.0;
      w[0] = -x1 * x2 * x3 * (1.0 / 6.0);
      w[1] = x * x2 * x3 * 0.5;
      w[2] = -x * x1 * x3 * 0.5;
      w[3] = x * x1 * x2 * (1.0 / 6.0);
    }
  };

 private:
  double w_, c_, h_, h2_, inv_2w2_, norm_;
  int dim_;
  std::shared_ptr<const RingTable> table_;
};

// Lucy's polynomial phi(R) = N (1 + 3 R/h)(1 - R/h)^3 for R < h, with support radius h = c w
// (`width` w and `cutoff` c as for the Gaussian, so the same settings select the same reach).
class LucyKernel {
 public:
  // Its third derivative jumps at R = 0: Gauss rules converge only algebraically.
  static constexpr bool analytic = false;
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
  void values(std::size_t n, const double* r2, double* out) const {
    for (std::size_t i = 0; i < n; ++i) out[i] = value(r2[i]);
  }
  // Continuous at h: the continuation past it is zero.
  double value_continued(double r2) const { return value(r2); }
  // Closed form (a polynomial plus an asinh term) on the part of the segment inside the support.
  double segment(double q_dot_d, double q2, double l2) const;
  RingMoments ring(double dm2, double rr) const;
  struct Column {
    double rr = 0.0, dr2 = 0.0;
  };
  Column column(double rr, double dr2) const { return {rr, dr2}; }
  double z_factor(double) const { return 1.0; }
  RingMoments ring(const Column& c, double dz2, double) const { return ring(c.dr2 + dz2, c.rr); }
  // The batched interface of GaussianKernel, here a plain loop over ring() (gauss is ignored).
  void ring_batch(std::size_t n, const double* dm2, const double* rr, const double*, double* m0, double* m1,
                  double* m2) const {
    for (std::size_t i = 0; i < n; ++i) {
      const RingMoments m = ring(dm2[i], rr[i]);
      m0[i] = m.m0;
      m1[i] = m.m1;
      m2[i] = m.m2;
    }
  }
  void gauss_factors(std::size_t n, const double*, double* out, double) const { std::fill(out, out + n, 1.0); }

 private:
  double w_, c_, h_, h2_, inv_h_, norm_;
  int dim_;
};

// Integral of a D-dimensional cut Gaussian's unnormalised profile exp(-R^2/2w^2) over the ball
// of radius c w, divided by (2 pi w^2)^(D/2): the fraction of the full Gaussian kept by the cut.
double gaussian_mass_fraction(double cutoff, int dim);

}  // namespace hourglass::cg
