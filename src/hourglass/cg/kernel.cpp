#include "hourglass/cg/kernel.hpp"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <numbers>
#include <utility>

#include "hourglass/cg/quadrature.hpp"
#include "hourglass/core/error.hpp"

namespace hourglass::cg {

namespace {

constexpr double pi = std::numbers::pi;
constexpr int kRingOrder = 16;     // Gauss-Legendre points over the arc (kernels without a series)

// Four doubles in one 256-bit register (GCC/Clang vector extension): one ring-table entry. The
// table is read through v4_in, the same type at the alignment of a double, which may alias the
// doubles it overlays; no function takes or returns a vector (that would change the ABI when AVX
// is off, -Wpsabi).
using v4 = double __attribute__((vector_size(32)));
using v4_in = double __attribute__((vector_size(32), aligned(8), may_alias));

// erf(b) - erf(a) for a <= b, without the cancellation of two values near +-1.
double erf_difference(double a, double b) {
  if (a >= 0.0) return std::erfc(a) - std::erfc(b);
  if (b <= 0.0) return std::erfc(-b) - std::erfc(-a);
  return std::erf(b) - std::erf(a);
}

// Half-width t_max of the arc of a ring within reach h of a source: R^2 = dm2 + 2 rr (1 - cos t) < h2.
double arc_half_width(double dm2, double rr, double h2) {
  if (rr <= 0.0) return pi;
  const double one_minus_cos = (h2 - dm2) / (2.0 * rr);  // 1 - cos t_max
  return one_minus_cos < 2.0 ? 2.0 * std::asin(std::sqrt(0.5 * one_minus_cos)) : pi;
}

// Azimuthal moments by Gauss-Legendre over |t| < t_max of profile(R^2), R^2 = dm2 + 2 rr (1 - cos t).
template <class Profile>
RingMoments ring_by_quadrature(double dm2, double rr, double h2, const Profile& profile) {
  RingMoments m;
  if (dm2 >= h2) return m;
  const double t_max = arc_half_width(dm2, rr, h2);
  const auto& rule = gauss_legendre(kRingOrder);
  for (std::size_t k = 0; k < rule.x.size(); ++k) {
    const double t = t_max * rule.x[k];
    const double half_sin = std::sin(0.5 * t);
    const double omc = 2.0 * half_sin * half_sin;  // 1 - cos t, accurate for small t
    const double c = 1.0 - omc;
    const double f = rule.w[k] * profile(dm2 + 2.0 * rr * omc);
    m.m0 += f;
    m.m1 += f * c;
    m.m2 += f * (2.0 * c * c - 1.0);
  }
  const double scale = t_max / pi;
  m.m0 *= scale;
  m.m1 *= scale;
  m.m2 *= scale;
  return m;
}

// The arc moments J_n = (1/pi) int_0^t_max exp(-kappa (1 - cos t)) cos(n t) dt for kappa >= c^2,
// where kappa (1 - cos t_max) = Q.
RingMoments gaussian_arc_series(double q, double kappa) {
  RingMoments m;
  // Far from the axis the arc is short: with x = sin(t/2), 1 - cos t = 2 x^2 and
  //   m_n = (2/pi) int_0^xm exp(-2 kappa x^2) P_n(x^2) (1 - x^2)^(-1/2) dx,
  // P_0 = 1, P_1 = 1 - 2y, P_2 = 1 - 8y + 8y^2, xm^2 = Q / (2 kappa) <= 1/4 (Q = (h^2 - dm^2)/2w^2).
  // Expanding (1 - y)^(-1/2) = sum a_k y^k turns it into the moments
  //   G_k = int_0^xm x^2k exp(-beta x^2) dx,  G_0 = sqrt(pi/beta)/2 erf(sqrt Q),
  //   G_k = ((2k-1) G_(k-1) - xm^(2k-1) exp(-Q)) / (2 beta),
  // a recursion whose errors shrink in absolute size since (2k-1)/(2 beta) < 1 here.
  const double beta = 2.0 * kappa;
  const double xm2 = q / beta;
  const double xm = std::sqrt(xm2);
  const double eq = std::exp(-q);
  double g = 0.5 * std::sqrt(pi / beta) * std::erf(std::sqrt(q));
  double a_prev2 = 0.0, a_prev = 0.0, a = 1.0;
  double s0 = g, s1 = g, s2 = g;  // k = 0 terms: c0 = c1 = c2 = 1
  double xpow = xm;               // xm^(2k-1) for the next k
  double bound = 1.0;             // xm^(2k): G_k <= bound * G_0
  for (int k = 1; k < 60; ++k) {
    g = ((2.0 * k - 1.0) * g - xpow * eq) / (2.0 * beta);
    xpow *= xm2;
    a_prev2 = a_prev;
    a_prev = a;
    a = a * (2.0 * k - 1.0) / (2.0 * k);
    s0 += a * g;
    s1 += (a - 2.0 * a_prev) * g;
    s2 += (a - 8.0 * a_prev + 8.0 * a_prev2) * g;
    bound *= xm2;
    if (bound * (1.0 + 16.0 * a_prev) < 1e-17) break;
  }
  m.m0 = s0 * (2.0 / pi);
  m.m1 = s1 * (2.0 / pi);
  m.m2 = s2 * (2.0 / pi);
  return m;
}

void check_kernel_args(double width, double cutoff, int dim) {
  if (!(width > 0.0) || !std::isfinite(width)) throw ConfigError("kernel width must be positive and finite");
  if (!(cutoff >= 1.0 && cutoff <= 10.0)) throw ConfigError("kernel cutoff must be in [1, 10] (units of the width)");
  if (dim < 1 || dim > 3) throw ConfigError("kernel dimension must be 1, 2 or 3");
}

}  // namespace

std::string to_string(KernelKind k) { return k == KernelKind::gaussian ? "gaussian" : "lucy"; }

double gaussian_mass_fraction(double cutoff, int dim) {
  const double c = cutoff;
  switch (dim) {
    case 1: return std::erf(c / std::numbers::sqrt2);
    case 2: return -std::expm1(-0.5 * c * c);
    default: return std::erf(c / std::numbers::sqrt2) - std::sqrt(2.0 / pi) * c * std::exp(-0.5 * c * c);
  }
}

// ---- Gaussian ----------------------------------------------------------------------------------

// The far-axis table (kernel.hpp): values from the series, on the nodes of a regular grid.
GaussianKernel::RingTable::RingTable(double cutoff) : c(cutoff) {
  u_max = cutoff / std::numbers::sqrt2;
  e_max = 1.0 / (cutoff * cutoff);
  du = u_max / nu;
  de = e_max / ne;
  inv_du = 1.0 / du;
  inv_de = 1.0 / de;
  t.assign(static_cast<std::size_t>((nu + 1) * (ne + 1) * 4), 0.0);
  for (int iu = 0; iu <= nu; ++iu)
    for (int ie = 0; ie <= ne; ++ie) {
      const double u = iu * du, e = ie * de, q = u * u;
      double v[3];
      if (ie == 0) {
        v[0] = v[1] = v[2] = std::erf(u) / std::sqrt(2.0 * pi);
      } else {
        const double kappa = 1.0 / e;
        const RingMoments j = gaussian_arc_series(q, kappa);
        const double f = std::sqrt(kappa);
        v[0] = f * j.m0;
        v[1] = f * j.m1;
        v[2] = f * j.m2;
      }
      for (int n = 0; n < 3; ++n)
        t[(static_cast<std::size_t>(iu) * (ne + 1) + static_cast<std::size_t>(ie)) * 4 + static_cast<std::size_t>(n)] = v[n];
    }
}

namespace {
std::shared_ptr<const GaussianKernel::RingTable> ring_table_for(double cutoff) {
  static std::mutex mutex;
  static std::vector<std::pair<double, std::shared_ptr<const GaussianKernel::RingTable>>> cache;
  std::lock_guard<std::mutex> lock(mutex);
  for (const auto& [c, t] : cache)
    if (c == cutoff) return t;
  auto t = std::make_shared<const GaussianKernel::RingTable>(cutoff);
  cache.emplace_back(cutoff, t);
  return t;
}
}  // namespace

GaussianKernel::GaussianKernel(double width, double cutoff, int dim) : w_(width), c_(cutoff), dim_(dim) {
  check_kernel_args(width, cutoff, dim);
  h_ = c_ * w_;
  h2_ = h_ * h_;
  inv_2w2_ = 0.5 / (w_ * w_);
  norm_ = 1.0 / (std::pow(2.0 * pi * w_ * w_, 0.5 * dim_) * gaussian_mass_fraction(c_, dim_));
  if (dim_ == 3) table_ = ring_table_for(c_);
}



double GaussianKernel::segment(double qd, double q2, double l2) const {
  if (l2 <= 1e-24 * h2_) return value(q2);
  const double s0 = qd / l2;
  const double perp2 = std::max(0.0, q2 - qd * s0);
  if (perp2 >= h2_) return 0.0;
  const double len = std::sqrt(l2);
  const double half = std::sqrt(h2_ - perp2) / len;
  const double lo = std::max(0.0, s0 - half);
  const double hi = std::min(1.0, s0 + half);
  if (hi <= lo) return 0.0;
  const double k = len / (std::numbers::sqrt2 * w_);
  const double diff = erf_difference((lo - s0) * k, (hi - s0) * k);
  return norm_ * std::exp(-perp2 * inv_2w2_) * 0.5 * std::sqrt(pi) / k * diff;
}

RingMoments GaussianKernel::ring_direct(double dm2, double rr) const {
  RingMoments m;
  if (dm2 >= h2_) return m;
  const double kappa = rr / (w_ * w_);
  const double pre = norm_ * std::exp(-dm2 * inv_2w2_);
  if (kappa < c_ * c_) {
    // ring_by_quadrature's rule, written out so that the 16 nodes run in vector lanes: sin by
    // its Taylor polynomial (argument <= pi/2, truncation < 1e-17), exp by exp_nonpositive.
    const double t_max = arc_half_width(dm2, rr, h2_);
    const auto& rule = gauss_legendre(kRingOrder);
    const double* xs = rule.x.data();
    const double* ws = rule.w.data();
    double s0 = 0.0, s1 = 0.0, s2 = 0.0;
#pragma omp simd reduction(+ : s0, s1, s2)
    for (int k = 0; k < kRingOrder; ++k) {
      const double x = 0.5 * t_max * xs[k], x2 = x * x;
      double p = -1.0 / 51090942171709440000.0;  // -1/21!
      p = p * x2 + 1.0 / 121645100408832000.0;
      p = p * x2 - 1.0 / 355687428096000.0;
      p = p * x2 + 1.0 / 1307674368000.0;
      p = p * x2 - 1.0 / 6227020800.0;
      p = p * x2 + 1.0 / 39916800.0;
      p = p * x2 - 1.0 / 362880.0;
      p = p * x2 + 1.0 / 5040.0;
      p = p * x2 - 1.0 / 120.0;
      p = p * x2 + 1.0 / 6.0;
      const double half_sin = x - x * x2 * p;  // sin(t / 2) = x - x^3/3! + x^5/5! - ...
      const double omc = 2.0 * half_sin * half_sin;  // 1 - cos t, accurate for small t
      const double c = 1.0 - omc;
      const double f = ws[k] * exp_nonpositive(-kappa * omc);
      s0 += f;
      s1 += f * c;
      s2 += f * (2.0 * c * c - 1.0);
    }
    const double scale = t_max / pi;
    m = {s0 * scale, s1 * scale, s2 * scale};
  } else {
    m = gaussian_arc_series((h2_ - dm2) * inv_2w2_, kappa);
  }
  m.m0 *= pre;
  m.m1 *= pre;
  m.m2 *= pre;
  return m;
}

void GaussianKernel::values(std::size_t n, const double* r2, double* out) const {
#pragma omp simd
  for (std::size_t i = 0; i < n; ++i) {
    const double d2 = r2[i];
    // (a product with the cut's indicator: a select here is not vectorised)
    out[i] = norm_ * exp_nonpositive(-std::min(d2, h2_) * inv_2w2_) * static_cast<double>(d2 < h2_);
  }
}

void GaussianKernel::gauss_factors(std::size_t n, const double* d2, double* out, double scale) const {
#pragma omp simd
  for (std::size_t i = 0; i < n; ++i) out[i] = scale * exp_nonpositive(-std::min(d2[i], h2_) * inv_2w2_);
}

void GaussianKernel::ring_batch(std::size_t n, const double* dm2, const double* rr, const double* gauss, double* m0,
                                double* m1, double* m2) const {
  constexpr int chunk = 64;
  constexpr int nu = RingTable::nu, ne = RingTable::ne;
  const double rr_table = c_ * c_ * w_ * w_, w2 = w_ * w_;
  const double inv_du = table_ ? table_->inv_du : 0.0, inv_de = table_ ? table_->inv_de : 0.0;
  alignas(64) double wu[4][chunk], we[3][chunk], scale[chunk];
  alignas(64) std::int64_t offset[chunk];
  for (std::size_t first = 0; first < n; first += chunk) {
    const int len = static_cast<int>(std::min<std::size_t>(chunk, n - first));
    const double* x_dm2 = dm2 + first;
    const double* x_rr = rr + first;
    const double* x_gauss = gauss ? gauss + first : nullptr;
    bool direct = !table_;
    if (!x_gauss) gauss_factors(static_cast<std::size_t>(len), x_dm2, scale, norm_);
    const double* x_factor = x_gauss ? x_gauss : scale;  // (read and written at the same index only)
    if (table_) {
      int n_direct = 0;
#pragma omp simd reduction(+ : n_direct)
      for (int i = 0; i < len; ++i) {
        const double d2 = std::min(x_dm2[i], h2_);
        n_direct += (x_rr[i] < rr_table) & (x_dm2[i] < h2_);
        const double e = w2 / std::max(x_rr[i], rr_table);
        const double fe = e * inv_de;
        // (fe, fu >= 0: truncation is floor, and unlike floor it vectorises without -fno-trapping-math)
        const double fie =
            std::min(std::max(static_cast<double>(static_cast<std::int64_t>(fe + 0.5)) - 1.0, 0.0), static_cast<double>(ne - 2));
        const double fu = std::sqrt((h2_ - d2) * inv_2w2_) * inv_du;
        const double fiu =
            std::min(std::max(static_cast<double>(static_cast<std::int64_t>(fu)) - 1.0, 0.0), static_cast<double>(nu - 3));
        // RingTable::lagrange3 and lagrange4, written straight into the lane arrays (through
        // calls with a local array, GCC no longer vectorises this loop)
        double x = fe - fie, x1 = x - 1.0, x2 = x - 2.0;
        we[0][i] = x1 * x2 * 0.5;
        we[1][i] = -x * x2;
        we[2][i] = x * x1 * 0.5;
        x = fu - fiu, x1 = x - 1.0, x2 = x - 2.0;
        const double x3 = x - 3.0;
        wu[0][i] = -x1 * x2 * x3 * (1.0 / 6.0);
        wu[1][i] = x * x2 * x3 * 0.5;
        wu[2][i] = -x * x1 * x3 * 0.5;
        wu[3][i] = x * x1 * x2 * (1.0 / 6.0);
        scale[i] = x_factor[i] * std::sqrt(e);
        offset[i] = (static_cast<std::int64_t>(fiu) * (ne + 1) + static_cast<std::int64_t>(fie)) * 4;
      }
      direct = n_direct > 0;
    }
    for (int i = 0; i < len; ++i) {
      const std::size_t o = first + static_cast<std::size_t>(i);
      if (x_dm2[i] >= h2_) {
        m0[o] = m1[o] = m2[o] = 0.0;
      } else if (direct && (!table_ || x_rr[i] < rr_table)) {
        const RingMoments m = ring_direct(x_dm2[i], x_rr[i]);
        m0[o] = m.m0;
        m1[o] = m.m1;
        m2[o] = m.m2;
      } else {
        // The 4 (u) x 3 (e) stencil in 256-bit registers (an entry's three moments and its
        // padding), summed as pairs for short dependency chains: 12 loads, 12 multiply-adds.
        const double* base = table_->t.data() + offset[i];
        const double e0 = we[0][i], e1 = we[1][i], e2 = we[2][i];
        v4 rs[4];
        for (int a = 0; a < 4; ++a) {
          const double* row = base + static_cast<std::ptrdiff_t>(a) * (ne + 1) * 4;
          const auto* entry = reinterpret_cast<const v4_in*>(row);
          rs[a] = (e0 * entry[0] + e1 * entry[1]) + e2 * entry[2];
        }
        const v4 m = scale[i] * ((wu[0][i] * rs[0] + wu[1][i] * rs[1]) + (wu[2][i] * rs[2] + wu[3][i] * rs[3]));
        m0[o] = m[0];
        m1[o] = m[1];
        m2[o] = m[2];
      }
    }
  }
}

// ---- Lucy --------------------------------------------------------------------------------------

LucyKernel::LucyKernel(double width, double cutoff, int dim) : w_(width), c_(cutoff), dim_(dim) {
  check_kernel_args(width, cutoff, dim);
  h_ = c_ * w_;
  h2_ = h_ * h_;
  inv_h_ = 1.0 / h_;
  switch (dim_) {
    case 1: norm_ = 5.0 / (4.0 * h_); break;
    case 2: norm_ = 5.0 / (pi * h2_); break;
    default: norm_ = 105.0 / (16.0 * pi * h2_ * h_); break;
  }
}

double LucyKernel::segment(double qd, double q2, double l2) const {
  if (l2 <= 1e-24 * h2_) return value(q2);
  const double s0 = qd / l2;
  const double perp2 = std::max(0.0, q2 - qd * s0);
  if (perp2 >= h2_) return 0.0;
  const double len = std::sqrt(l2);
  const double half = std::sqrt((h2_ - perp2) / l2);
  const double lo = std::max(0.0, s0 - half);
  const double hi = std::min(1.0, s0 + half);
  if (hi <= lo) return 0.0;
  // phi = N (1 - 6 q^2 + 8 q^3 - 3 q^4) with q^2 = (d^2 + x^2) / h^2 along the line (x the
  // distance from the closest approach): polynomial in x but for the q^3 term, whose primitive is
  // int (x^2 + d^2)^(3/2) dx = x (2x^2 + 5d^2) sqrt(x^2 + d^2) / 8 + 3 d^4 asinh(x / d) / 8.
  const double d2 = perp2, d = std::sqrt(perp2);
  const double ih2 = inv_h_ * inv_h_, ih3 = ih2 * inv_h_, ih4 = ih2 * ih2;
  auto primitive = [&](double x) {  // odd in x
    const double x2 = x * x, x3 = x2 * x;
    const double root = std::sqrt(x2 + d2);
    const double cube = x * (2.0 * x2 + 5.0 * d2) * root / 8.0 + (d > 0.0 ? 3.0 * d2 * d2 * std::asinh(x / d) / 8.0 : 0.0);
    return x - 6.0 * ih2 * (d2 * x + x3 / 3.0) + 8.0 * ih3 * cube -
           3.0 * ih4 * (d2 * d2 * x + 2.0 * d2 * x3 / 3.0 + x3 * x2 / 5.0);
  };
  return norm_ * (primitive(len * (hi - s0)) - primitive(len * (lo - s0))) / len;
}

RingMoments LucyKernel::ring(double dm2, double rr) const {
  return ring_by_quadrature(dm2, rr, h2_, [this](double r2) { return value(r2); });
}

}  // namespace hourglass::cg
