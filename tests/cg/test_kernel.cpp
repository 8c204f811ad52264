// Kernels: normalisation, the closed-form line integral (issue 3, item 2) and the ring moments.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>
#include <functional>
#include <numbers>

#include "hourglass/cg/kernel.hpp"
#include "hourglass/cg/quadrature.hpp"
#include "hourglass/core/rng.hpp"
#include "hourglass/core/vec3.hpp"

using namespace hourglass;
using namespace hourglass::cg;

namespace {

constexpr double pi = std::numbers::pi;

// Composite Simpson with `n` intervals.
double simpson(const std::function<double(double)>& f, double a, double b, int n) {
  const double hstep = (b - a) / n;
  double sum = f(a) + f(b);
  for (int k = 1; k < n; ++k) sum += f(a + k * hstep) * (k % 2 ? 4.0 : 2.0);
  return sum * hstep / 3.0;
}

// Reference segment integral: the kernel evaluated pointwise, integrated by 1000-interval Simpson
// over each part of [0, 1] inside the support; the support's edges are found by bisection on the
// distance (independently of the closed form's quadratic).
template <class K>
double reference_segment(const K& k, const Vec3& p, const Vec3& a, const Vec3& b) {
  auto dist2 = [&](double s) { return norm2(p - (a + s * (b - a))); };
  auto inside = [&](double s) { return dist2(s) < k.radius2(); };
  // The distance along a line is convex in s: the inside set is one interval around the minimum.
  double lo = 0.0, hi = 1.0;
  for (int it = 0; it < 200; ++it) {  // golden-section for the minimum
    const double m1 = lo + (hi - lo) * 0.381966, m2 = lo + (hi - lo) * 0.618034;
    if (dist2(m1) < dist2(m2)) hi = m2; else lo = m1;
  }
  const double smin = 0.5 * (lo + hi);
  if (!inside(smin)) return 0.0;
  auto edge = [&](double in, double out) {
    if (inside(out)) return out;
    for (int it = 0; it < 200; ++it) {
      const double mid = 0.5 * (in + out);
      (inside(mid) ? in : out) = mid;
    }
    return in;  // the last point known inside, so the integrand there is not cut to zero
  };
  const double s0 = edge(smin, 0.0), s1 = edge(smin, 1.0);
  return simpson([&](double s) { return k.value(dist2(s)); }, s0, s1, 1000);
}

template <class K>
double radial_integral(const K& k) {
  // Integral of phi over R^D by Gauss-Legendre in R on [0, h] (64 points in 8 panels).
  const auto& rule = gauss_legendre(64);
  double sum = 0.0;
  for (int panel = 0; panel < 8; ++panel)
    for (std::size_t q = 0; q < rule.x.size(); ++q) {
      const double r = k.radius() * (panel + rule.x[q]) / 8.0;
      const double shell = k.dim() == 3 ? 4.0 * pi * r * r : (k.dim() == 2 ? 2.0 * pi * r : 2.0);
      sum += rule.w[q] * shell * k.value(r * r) * k.radius() / 8.0;
    }
  return sum;
}

}  // namespace

TEST(Kernel, GaussLegendreIntegratesPolynomialsExactly) {
  for (int n : {1, 2, 5, 16, 64}) {
    const auto& rule = gauss_legendre(n);
    for (int deg = 0; deg < 2 * n; ++deg) {
      double sum = 0.0;
      for (std::size_t k = 0; k < rule.x.size(); ++k) sum += rule.w[k] * std::pow(rule.x[k], deg);
      EXPECT_NEAR(sum, 1.0 / (deg + 1), 1e-14) << "n=" << n << " deg=" << deg;
    }
  }
}

TEST(Kernel, CutKernelsIntegrateToOne) {
  for (int dim : {1, 2, 3})
    for (double c : {1.5, 3.0, 5.0}) {
      EXPECT_NEAR(radial_integral(GaussianKernel(0.01, c, dim)), 1.0, 1e-12) << dim << " " << c;
      EXPECT_NEAR(radial_integral(LucyKernel(0.01, c, dim)), 1.0, 1e-12) << dim << " " << c;
    }
  // The cut Gaussian keeps erf(c/sqrt2) - sqrt(2/pi) c exp(-c^2/2) of the full one in 3D: 97.1% at c = 3.
  EXPECT_NEAR(gaussian_mass_fraction(3.0, 3), 0.97070911346, 1e-9);
}

// Issue 3, acceptance 2: the closed-form Gaussian line integral equals a 1000-point quadrature to
// 1e-10, including segments that cross the cut-off (and ones entirely inside or outside).
TEST(Kernel, GaussianSegmentMatchesQuadrature) {
  Rng rng(7);
  int crossing = 0, inside = 0, outside = 0;
  for (int dim : {2, 3}) {
    const GaussianKernel k(1.0, 3.0, dim);
    for (int trial = 0; trial < 400; ++trial) {
      auto rnd = [&](double s) { return Vec3{rng.uniform(-s, s), rng.uniform(-s, s), dim == 3 ? rng.uniform(-s, s) : 0.0}; };
      const Vec3 p{0.0, 0.0, 0.0};
      const Vec3 a = rnd(4.0);
      const Vec3 b = a + rnd(trial % 4 == 0 ? 8.0 : 2.5);
      const Vec3 q = p - a, d = b - a;
      const double got = k.segment(dot(q, d), norm2(q), norm2(d));
      const double want = reference_segment(k, p, a, b);
      EXPECT_NEAR(got, want, 1e-10 * k.norm()) << "dim " << dim << " trial " << trial;
      const bool ain = norm2(a) < k.radius2(), bin = norm2(b) < k.radius2();
      if (ain && bin) ++inside; else if (ain != bin) ++crossing; else if (want == 0.0) ++outside;
    }
  }
  EXPECT_GT(crossing, 100);
  EXPECT_GT(inside, 20);
  EXPECT_GT(outside, 20);
  // A degenerate (zero-length) segment is the kernel at that point.
  const GaussianKernel k3(1.0, 3.0, 3);
  EXPECT_DOUBLE_EQ(k3.segment(0.0, 1.7, 0.0), k3.value(1.7));
}

TEST(Kernel, LucySegmentMatchesQuadrature) {
  Rng rng(11);
  const LucyKernel k(1.0, 3.0, 3);
  for (int trial = 0; trial < 300; ++trial) {
    const Vec3 a{rng.uniform(-4, 4), rng.uniform(-4, 4), rng.uniform(-4, 4)};
    const Vec3 b = a + Vec3{rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-3, 3)};
    const Vec3 q = -a, d = b - a;
    EXPECT_NEAR(k.segment(dot(q, d), norm2(q), norm2(d)), reference_segment(k, Vec3{}, a, b), 1e-10 * k.norm());
  }
}

// Ring moments against a brute-force average over azimuths: the arc inside the cut is found by
// bisection and integrated by 20000-interval Simpson; agreement to 1e-8 of the peak (the tabulated far-axis moments are
// interpolated to ~2e-9).
TEST(Kernel, RingMomentsMatchBruteForceAverage) {
  Rng rng(3);
  const GaussianKernel g(1.0, 3.0, 3);
  const LucyKernel l(1.0, 3.0, 3);
  for (int trial = 0; trial < 300; ++trial) {
    const double r = trial < 20 ? 0.0 : rng.uniform(0.0, trial % 3 == 0 ? 40.0 : 5.0);
    const double rho = rng.uniform(std::max(0.0, r - 3.0), r + 3.0);
    const double dz = rng.uniform(-3.0, 3.0);
    const double dm2 = (r - rho) * (r - rho) + dz * dz;
    auto r2_at = [&](double th) { return dm2 + 2.0 * r * rho * (1.0 - std::cos(th)); };
    double t_in = 0.0, t_out = pi;
    if (r2_at(0.0) >= g.radius2()) t_out = 0.0;
    else if (r2_at(pi) < g.radius2()) t_in = pi;
    else
      for (int it = 0; it < 200; ++it) {
        const double mid = 0.5 * (t_in + t_out);
        (r2_at(mid) < g.radius2() ? t_in : t_out) = mid;
      }
    for (int which = 0; which < 2; ++which) {
      auto f = [&](double th, int n) {
        const double v = which == 0 ? g.value(r2_at(th)) : l.value(r2_at(th));
        return v * std::cos(n * th) / pi;
      };
      const double m0 = t_in > 0 ? simpson([&](double t) { return f(t, 0); }, 0.0, t_in, 20000) : 0.0;
      const double m1 = t_in > 0 ? simpson([&](double t) { return f(t, 1); }, 0.0, t_in, 20000) : 0.0;
      const double m2 = t_in > 0 ? simpson([&](double t) { return f(t, 2); }, 0.0, t_in, 20000) : 0.0;
      const RingMoments m = which == 0 ? g.ring(dm2, r * rho) : l.ring(dm2, r * rho);
      const double peak = which == 0 ? g.norm() : l.norm();
      EXPECT_NEAR(m.m0, m0, 1e-9 * peak) << "trial " << trial << " r " << r << " rho " << rho << " dz " << dz;
      EXPECT_NEAR(m.m1, m1, 1e-9 * peak) << "trial " << trial;
      EXPECT_NEAR(m.m2, m2, 1e-9 * peak) << "trial " << trial;
    }
  }
}

// The series used far from the axis and the quadrature used near it agree where they meet, and
// the table that replaces the series agrees with it.
TEST(Kernel, GaussianRingBranchesAgree) {
  const double w = 1.0, c = 3.0;
  const GaussianKernel g(w, c, 3);
  for (double dm2 : {0.0, 1.0, 4.0, 8.9}) {
    const double rr = c * c * w * w;
    const RingMoments lo = g.ring_direct(dm2, rr * (1.0 - 1e-12)), hi = g.ring_direct(dm2, rr);
    EXPECT_NEAR(lo.m0, hi.m0, 1e-12 * g.norm());
    EXPECT_NEAR(lo.m1, hi.m1, 1e-12 * g.norm());
    EXPECT_NEAR(lo.m2, hi.m2, 1e-12 * g.norm());
  }
  Rng rng(5);
  double worst = 0.0;
  for (int k = 0; k < 20000; ++k) {
    const double rr = c * c * std::exp(rng.uniform(0.0, 8.0));
    const double dm2 = rng.uniform(0.0, c * c);
    const RingMoments a = g.ring(dm2, rr), b = g.ring_direct(dm2, rr);
    worst = std::max({worst, std::abs(a.m0 - b.m0), std::abs(a.m1 - b.m1), std::abs(a.m2 - b.m2)});
  }
  EXPECT_LT(worst, 1e-9 * g.norm());
}

// The batched ring moments (the exact contact integral's inner loop) against ring(), one point
// at a time: table and near-axis points, points out of reach, with and without the caller's
// Gaussian factor, batch sizes that are not multiples of the vector width.
TEST(Kernel, RingBatchMatchesRing) {
  const double w = 0.7, c = 3.0;
  const GaussianKernel g(w, c, 3);
  Rng rng(11);
  for (std::size_t n : {1u, 6u, 13u, 64u, 150u}) {
    std::vector<double> dm2(n), rr(n), gauss(n), m0(n), m1(n), m2(n);
    for (std::size_t i = 0; i < n; ++i) {
      dm2[i] = rng.uniform(0.0, 1.1) * c * c * w * w;                       // some beyond reach
      rr[i] = w * w * (i % 5 == 0 ? rng.uniform(0.0, c * c) : c * c * std::exp(rng.uniform(0.0, 6.0)));
    }
    g.gauss_factors(n, dm2.data(), gauss.data(), g.norm());
    for (bool given : {false, true}) {
      g.ring_batch(n, dm2.data(), rr.data(), given ? gauss.data() : nullptr, m0.data(), m1.data(), m2.data());
      for (std::size_t i = 0; i < n; ++i) {
        const RingMoments m = g.ring(dm2[i], rr[i]);
        EXPECT_NEAR(m0[i], m.m0, 1e-13 * g.norm()) << "n " << n << " point " << i;
        EXPECT_NEAR(m1[i], m.m1, 1e-13 * g.norm()) << "n " << n << " point " << i;
        EXPECT_NEAR(m2[i], m.m2, 1e-13 * g.norm()) << "n " << n << " point " << i;
        if (dm2[i] >= c * c * w * w) {
          EXPECT_EQ(m0[i], 0.0);
        }
      }
    }
  }
}

// The vectorisable exponential of the batched path, over the range the kernels use and beyond.
TEST(Kernel, ExpNonpositiveIsExpToRoundOff) {
  double worst = 0.0;
  for (int k = 0; k <= 200000; ++k) {
    const double x = -700.0 * k / 200000.0;
    worst = std::max(worst, std::abs(exp_nonpositive(x) / std::exp(x) - 1.0));
  }
  EXPECT_LT(worst, 1e-14);
  EXPECT_EQ(exp_nonpositive(0.0), 1.0);
}
