// The engine on synthetic snapshots: conservation (issue 3, item 1), the exact azimuthal average
// against brute force (item 3), thread-count independence.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "cg_test_util.hpp"
#include "hourglass/cg/accumulator.hpp"

using namespace hourglass;
using namespace hourglass::cg;

namespace {

constexpr double pi = std::numbers::pi;

Settings base_settings(double w, double c, KernelKind k = KernelKind::gaussian) {
  Settings s;
  s.kernel = k;
  s.width = w;
  s.cutoff = c;
  return s;
}

double total_mass(const Snapshot& s) {
  double m = 0.0;
  for (double x : s.mass) m += x;
  return m;
}

Vec3 total_momentum(const Snapshot& s) {
  Vec3 p;
  for (std::size_t i = 0; i < s.size(); ++i) p += s.mass[i] * s.vel(i);
  return p;
}

}  // namespace

// Issue 3, acceptance 1: the integral of rho over a window enclosing the system is the total mass
// to 1e-6, and that of P the total momentum. The integral is the grid's Riemann sum, which is
// spectrally accurate for a smooth kernel: a Gaussian cut at 6 w (the cut's jump is 1.5e-8 of the
// peak) on a grid of spacing w / 2, in 3D, 2D and the axisymmetric (r, z) plane.
TEST(Fields, DensityAndMomentumIntegrateToTotals) {
  const double w = 0.01;
  const Snapshot snap = cgtest::random_snapshot(5, 150, {-0.04, -0.03, 0.0}, {0.04, 0.03, 0.05}, 0.004, 0.0, 0);
  const double mass = total_mass(snap);
  const Vec3 mom = total_momentum(snap);
  const double h = 6 * w, dx = w / 2;
  {
    Settings s = base_settings(w, 6.0);
    s.fields.contact_stress = false;
    s.grid = GridSpec::cartesian(Axis::with_spacing(-0.04 - h, 0.04 + h, dx), Axis::with_spacing(-0.03 - h, 0.03 + h, dx),
                                 Axis::with_spacing(-h, 0.05 + h, dx));
    const FieldSet f = coarse_grain(s, snap);
    double m = 0.0;
    Vec3 p;
    const auto& rho = f.field("density");
    const auto& mo = f.field("momentum_density");
    for (std::size_t k = 0; k < f.grid().size(); ++k) {
      m += rho.at(k);
      p += Vec3{mo.at(k, 0), mo.at(k, 1), mo.at(k, 2)};
    }
    m *= dx * dx * dx;
    p = p * (dx * dx * dx);
    EXPECT_NEAR(m / mass, 1.0, 1e-6);
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(p[a], mom[a], 1e-6 * mass * 1.0) << a;
    // Solid fraction integrates to the particles' volume.
    double vol = 0.0, vol_ref = 0.0;
    for (std::size_t k = 0; k < f.grid().size(); ++k) vol += f.field("solid_fraction").at(k) * dx * dx * dx;
    for (double a : snap.radius) vol_ref += 4.0 / 3.0 * pi * a * a * a;
    EXPECT_NEAR(vol / vol_ref, 1.0, 1e-6);
  }
  {  // planar x-z: mass per area integrates to the mass
    Settings s = base_settings(w, 6.0);
    s.fields.contact_stress = false;
    s.grid = GridSpec::planar(Plane::xz, Axis::with_spacing(-0.04 - h, 0.04 + h, dx), Axis::with_spacing(-h, 0.05 + h, dx));
    const FieldSet f = coarse_grain(s, snap);
    double m = 0.0, pz = 0.0;
    for (std::size_t k = 0; k < f.grid().size(); ++k) {
      m += f.field("density").at(k);
      pz += f.field("momentum_density").at(k, 1);
    }
    EXPECT_NEAR(m * dx * dx / mass, 1.0, 1e-6);
    EXPECT_NEAR(pz * dx * dx, mom.z, 1e-6 * mass);
  }
  {  // axisymmetric: 2 pi r rho dr dz. The integrand f = 2 pi r rho(r) is odd in r, so the
     // trapezoid rule from r = 0 carries the Euler-Maclaurin end terms -dr^2/12 f'(0) and
     // +dr^4/720 f3(0), f'(0) = 2 pi rho(0), f3 = f''' = 6 pi rho''(0); they are added back
     // (rho'' from a difference).
    const double dr = w / 4;
    Settings s = base_settings(w, 6.0);
    s.fields.contact_stress = false;
    s.grid = GridSpec::axisymmetric(Axis::with_spacing(0.0, 0.05 + h, dr), Axis::with_spacing(-h, 0.05 + h, dx));
    const FieldSet f = coarse_grain(s, snap);
    const auto nr = static_cast<std::size_t>(s.grid.axes[0].n);
    double m = 0.0, pz = 0.0;
    for (std::size_t k = 0; k < f.grid().size(); ++k) {
      const double r = f.grid().point(k).x;
      m += 2.0 * pi * r * f.field("density").at(k) * dr;
      pz += 2.0 * pi * r * f.field("momentum_density").at(k, 2) * dr;
      if (k % nr == 0) {
        const double r0 = f.field("density").at(k), r1 = f.field("density").at(k + 1);
        const double p0 = f.field("momentum_density").at(k, 2), p1 = f.field("momentum_density").at(k + 1, 2);
        m += dr * dr / 12.0 * 2.0 * pi * r0 - std::pow(dr, 4) / 720.0 * 6.0 * pi * 2.0 * (r1 - r0) / (dr * dr);
        pz += dr * dr / 12.0 * 2.0 * pi * p0 - std::pow(dr, 4) / 720.0 * 6.0 * pi * 2.0 * (p1 - p0) / (dr * dr);
      }
    }
    EXPECT_NEAR(m * dx / mass, 1.0, 1e-6);
    EXPECT_NEAR(pz * dx, mom.z, 1e-6 * mass);
  }
}

// With the default cut at 3 w the renormalised kernel still integrates to one exactly (see
// Kernel.CutKernelsIntegrateToOne); the grid's Riemann sum then carries the cut's jump, which on
// a w / 4 grid costs less than 1e-3.
TEST(Fields, DefaultCutConservesMassOnFineGrid) {
  const double w = 0.01, dx = w / 4, h = 3 * w;
  const Snapshot snap = cgtest::random_snapshot(9, 60, {-0.02, -0.02, 0.0}, {0.02, 0.02, 0.03}, 0.004, 0.0, 0);
  Settings s = base_settings(w, 3.0);
  s.fields.contact_stress = false;
  s.grid = GridSpec::cartesian(Axis::with_spacing(-0.02 - h, 0.02 + h, dx), Axis::with_spacing(-0.02 - h, 0.02 + h, dx),
                               Axis::with_spacing(-h, 0.03 + h, dx));
  const FieldSet f = coarse_grain(s, snap);
  double m = 0.0;
  for (std::size_t k = 0; k < f.grid().size(); ++k) m += f.field("density").at(k) * dx * dx * dx;
  EXPECT_NEAR(m / total_mass(snap), 1.0, 1e-3);
}

namespace {

// The 3D field at the 360 points of each ring (r, z) of an axisymmetric grid, rotated into the
// (r, theta, z) basis and averaged: the brute-force reference for the exact azimuthal average.
struct RingReference {
  std::vector<double> rho, mom, sc, mvv;  // per (r, z) point: 1, 3, 9, 9
};

RingReference brute_force_rings(const Settings& axi, const Snapshot& snap, int n_angles) {
  const auto& g = axi.grid;
  std::vector<Vec3> pts;
  for (std::size_t k = 0; k < g.size(); ++k) {
    const Vec3 p = g.point(k);
    const double r = p.x - g.axis_x;
    for (int t = 0; t < n_angles; ++t) {
      const double th = 2.0 * pi * t / n_angles;
      pts.push_back({g.axis_x + r * std::cos(th), g.axis_y + r * std::sin(th), p.z});
    }
  }
  Settings s = axi;
  s.grid = GridSpec::point_list(pts);
  const FieldSet f = coarse_grain(s, snap);
  RingReference ref;
  const std::size_t n = g.size();
  ref.rho.assign(n, 0.0);
  ref.mom.assign(3 * n, 0.0);
  ref.sc.assign(9 * n, 0.0);
  ref.mvv.assign(9 * n, 0.0);
  for (std::size_t k = 0; k < n; ++k)
    for (int t = 0; t < n_angles; ++t) {
      const std::size_t q = k * static_cast<std::size_t>(n_angles) + static_cast<std::size_t>(t);
      const double th = 2.0 * pi * t / n_angles, c = std::cos(th), sn = std::sin(th);
      const double e[3][3] = {{c, sn, 0.0}, {-sn, c, 0.0}, {0.0, 0.0, 1.0}};  // e_r, e_theta, e_z
      const double rho = f.field("density").at(q);
      double P[3], S[9], M[9];
      for (int a = 0; a < 3; ++a) P[a] = f.field("momentum_density").at(q, static_cast<std::size_t>(a));
      for (int a = 0; a < 9; ++a) {
        S[a] = f.field("contact_stress").at(q, static_cast<std::size_t>(a));
        // sum m v v phi = -sigma^k + P P / rho
        M[a] = -f.field("kinetic_stress").at(q, static_cast<std::size_t>(a)) + (rho > 0 ? P[a / 3] * P[a % 3] / rho : 0.0);
      }
      ref.rho[k] += rho / n_angles;
      for (int a = 0; a < 3; ++a)
        for (int u = 0; u < 3; ++u) ref.mom[3 * k + static_cast<std::size_t>(a)] += e[a][u] * P[u] / n_angles;
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b)
          for (int u = 0; u < 3; ++u)
            for (int v = 0; v < 3; ++v) {
              ref.sc[9 * k + static_cast<std::size_t>(3 * a + b)] += e[a][u] * S[3 * u + v] * e[b][v] / n_angles;
              ref.mvv[9 * k + static_cast<std::size_t>(3 * a + b)] += e[a][u] * M[3 * u + v] * e[b][v] / n_angles;
            }
    }
  return ref;
}

double max_abs(const std::vector<double>& v) {
  double m = 0.0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

void compare_rings(KernelKind kernel, double cutoff, double tol, int n_angles = 360, Axis ar = Axis{0.0, 4.0, 9},
                   Axis az = Axis{1.5, 4.5, 7}, int order = Settings{}.segment_order) {
  const double w = 1.0;
  // Particles around (and across) the axis, an off-centre axis, pair and wall contacts.
  Snapshot snap = cgtest::random_snapshot(21, 160, {-5.0, -5.0, 0.0}, {5.0, 5.0, 6.0}, 0.5, 1.6, 40);
  for (std::size_t i = 0; i < snap.size(); ++i) {
    snap.position[3 * i] += 0.3;
    snap.position[3 * i + 1] -= 0.2;
  }
  for (std::size_t k = 0; k < snap.wall_contacts.size(); ++k) {
    snap.wall_contacts.point[3 * k] += 0.3;
    snap.wall_contacts.point[3 * k + 1] -= 0.2;
  }
  Settings s = base_settings(w, cutoff, kernel);
  s.grid = GridSpec::axisymmetric(ar, az, 0.3, -0.2);
  s.segment_order = order;
  const FieldSet f = coarse_grain(s, snap);
  const RingReference ref = brute_force_rings(s, snap, n_angles);
  const std::size_t n = s.grid.size();
  std::vector<double> rho(n), mom(3 * n), sc(9 * n), mvv(9 * n);
  for (std::size_t k = 0; k < n; ++k) {
    rho[k] = f.field("density").at(k);
    double P[3];
    for (std::size_t a = 0; a < 3; ++a) mom[3 * k + a] = P[a] = f.field("momentum_density").at(k, a);
    for (std::size_t a = 0; a < 9; ++a) {
      sc[9 * k + a] = f.field("contact_stress").at(k, a);
      // (one snapshot: the mean-flow kinetic stress is -(sum m v v phi - P P / rho) of the rings)
      mvv[9 * k + a] = -f.field("kinetic_stress_mean_flow").at(k, a) + (rho[k] > 0 ? P[a / 3] * P[a % 3] / rho[k] : 0.0);
    }
  }
  auto check = [&](const char* what, const std::vector<double>& got, const std::vector<double>& want) {
    const double scale = max_abs(want);
    ASSERT_GT(scale, 0.0) << what;
    double worst = 0.0;
    for (std::size_t k = 0; k < got.size(); ++k) worst = std::max(worst, std::abs(got[k] - want[k]) / scale);
    EXPECT_LT(worst, tol) << what << ": worst difference relative to the field's maximum";
    std::printf("  %-16s worst |exact - brute force| / max = %.2e\n", what, worst);
  };
  check("density", rho, ref.rho);
  check("momentum", mom, ref.mom);
  check("sum m v v phi", mvv, ref.mvv);
  check("contact stress", sc, ref.sc);
  // The theta-theta and r-theta components are where a sloppy rotation shows: they must be there.
  EXPECT_GT(max_abs(std::vector<double>{sc[4], sc[1], sc[3]}), 0.0);
}

}  // namespace

// Issue 3, acceptance 3: the exact azimuthal average equals the brute-force 3D field averaged over
// 360 angles to 1e-4 (of the field's maximum), for the scalar density, the vector momentum and the
// tensors sum m v v phi and sigma^c, in the cylindrical basis. Measured: Lucy 5e-9 (particle
// fields) and 1.8e-6 (contact stress); Gaussian cut at 5 w, 3e-8 and 2.3e-6.
TEST(Fields, AzimuthalAverageMatchesBruteForceLucy) { compare_rings(KernelKind::lucy, 3.0, 1e-5); }
TEST(Fields, AzimuthalAverageMatchesBruteForceGaussianWideCut) { compare_rings(KernelKind::gaussian, 5.0, 1e-5); }
// The default Gaussian (cut at 3 w) jumps by exp(-4.5) = 1% of its peak at the cut, and a 360-angle
// mean of a jumping integrand is itself only good to ~2e-4 (measured), so this case is checked
// against 3600 angles (measured: 1e-5 particle fields, 3.6e-5 contact stress).
TEST(Fields, AzimuthalAverageMatchesBruteForceGaussian) {
  compare_rings(KernelKind::gaussian, 3.0, 1e-4, 3600, Axis{0.0, 4.0, 5}, Axis{1.5, 4.5, 4});
}

TEST(Fields, ResultsDoNotDependOnThreadCount) {
  Snapshot snap = cgtest::random_snapshot(2, 300, {-5.0, -5.0, 0.0}, {5.0, 5.0, 10.0}, 0.5, 1.4, 30);
  for (GridKind kind : {GridKind::cartesian, GridKind::axisymmetric, GridKind::planar}) {
    Settings s = base_settings(1.0, 3.0);
    if (kind == GridKind::cartesian) s.grid = GridSpec::cartesian(Axis{-6, 6, 13}, Axis{-6, 6, 13}, Axis{-1, 11, 25});
    if (kind == GridKind::axisymmetric) s.grid = GridSpec::axisymmetric(Axis{0, 7, 15}, Axis{-1, 11, 25});
    if (kind == GridKind::planar) s.grid = GridSpec::planar(Plane::xz, Axis{-6, 6, 25}, Axis{-1, 11, 25});
    s.threads = 1;
    const FieldSet one = coarse_grain(s, snap);
    s.threads = 2;
    const FieldSet two = coarse_grain(s, snap);
    s.threads = 3;
    const FieldSet three = coarse_grain(s, snap);
    for (std::size_t q = 0; q < one.fields.size(); ++q) {
      for (std::size_t k = 0; k < one.fields[q].mean.size(); ++k) {
        const double a = one.fields[q].mean[k];
        if (std::isnan(a)) continue;
        ASSERT_EQ(a, two.fields[q].mean[k]) << one.fields[q].name;
        ASSERT_EQ(a, three.fields[q].mean[k]) << one.fields[q].name;
      }
    }
  }
}

// The approximate contact integral (point sources along each branch) against the exact one, on
// the same synthetic data as the brute-force comparison: its error is what docs/cg.md quotes.
TEST(Fields, NodesContactIntegralIsCloseToExact) {
  Snapshot snap = cgtest::random_snapshot(21, 160, {-5.0, -5.0, 0.0}, {5.0, 5.0, 6.0}, 0.5, 1.6, 40);
  Settings s = base_settings(1.0, 3.0);
  s.grid = GridSpec::axisymmetric(Axis{0.0, 4.0, 9}, Axis{1.5, 4.5, 7});
  const FieldSet exact = coarse_grain(s, snap);
  s.contact_integral = ContactIntegral::nodes;
  for (int order : {2, 3, 4}) {
    s.segment_order = order;
    const FieldSet approx = coarse_grain(s, snap);
    const auto& a = approx.field("contact_stress").mean;
    const auto& e = exact.field("contact_stress").mean;
    double scale = 0.0, worst = 0.0;
    for (double x : e) scale = std::max(scale, std::abs(x));
    for (std::size_t k = 0; k < e.size(); ++k) worst = std::max(worst, std::abs(a[k] - e[k]) / scale);
    std::printf("  nodes, order %d: worst |nodes - exact| / max = %.2e\n", order, worst);
    EXPECT_LT(worst, order == 2 ? 2e-2 : 1e-2);  // measured 7.8e-3, 3.3e-3, 3.0e-3 (order 2, 3, 4)
    EXPECT_EQ(approx.field("density").mean, exact.field("density").mean);
  }
}
