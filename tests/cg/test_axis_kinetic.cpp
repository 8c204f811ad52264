// The kinetic stress of the axisymmetric grid (issue 18, item 4): the azimuthal average of Eq. 2,
// v' relative to the velocity field V = P / rho at each point of the ring, against the 3D
// Cartesian kinetic stress averaged over the ring, on a snapshot whose flow varies with angle.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "cg_test_util.hpp"
#include "hourglass/cg/accumulator.hpp"
#include "hourglass/cg/ring_kinetic.hpp"

using namespace hourglass;
using namespace hourglass::cg;

namespace {

constexpr double pi = std::numbers::pi;
constexpr double kAxisX = 0.3, kAxisY = -0.2;  // an off-centre axis

// 4000 grains in a cylinder of radius 6 w (w = 1) about the axis, flowing down fastest on the
// axis, rotating about it, with a lateral flow that varies as cos 2 psi and a downflow that is
// stronger on one side: V varies with angle by ~the mean flow, and the thermal part is 5 % of it.
Snapshot flowing_snapshot() {
  Rng rng(2024);
  Snapshot s;
  for (int i = 0; i < 4000; ++i) {
    const double rho = 6.0 * std::sqrt(rng.uniform()), psi = 2.0 * pi * rng.uniform(), z = rng.uniform(0.0, 8.0);
    const double c = std::cos(psi), sn = std::sin(psi);
    const double vz = -2.0 * (1.0 - rho * rho / 40.0) * (1.0 + 0.4 * c);
    const double vr = 0.5 * std::cos(2.0 * psi) * rho / 6.0, vpsi = 0.3 * rho / 6.0;
    const double vx = vr * c - vpsi * sn, vy = vr * sn + vpsi * c;
    cgtest::add_particle(s, i, kAxisX + rho * c, kAxisY + rho * sn, z, vx + 0.1 * cgtest::gaussian(rng),
                         vy + 0.1 * cgtest::gaussian(rng), vz + 0.1 * cgtest::gaussian(rng), 0.3, rng.uniform(0.5, 1.5));
  }
  return s;
}

Settings axisymmetric_settings(KernelKind kernel) {
  Settings s;
  s.kernel = kernel;
  s.width = 1.0;
  s.cutoff = 3.0;
  s.fields.contact_stress = false;
  s.grid = GridSpec::axisymmetric(Axis{0.0, 6.0, 13}, Axis{3.0, 5.0, 3}, kAxisX, kAxisY);
  return s;
}

// The Cartesian kinetic stress of Eq. 2 (a points grid: the 3D path) at `factor` times the
// engine's angles of every ring, rotated into the (r, theta, z) basis of each angle and averaged.
std::vector<double> cartesian_ring_average(const Settings& axi, const Snapshot& snap, int factor) {
  const auto& g = axi.grid;
  std::vector<Vec3> pts;
  std::vector<int> count;
  for (std::size_t k = 0; k < g.size(); ++k) {
    const double r = g.point(k).x - g.axis_x, z = g.point(k).z;
    const int n = factor * kinetic_ring_angles(r, axi.width);
    count.push_back(n);
    for (int j = 0; j < n; ++j)
      pts.push_back({g.axis_x + r * std::cos(2.0 * pi * j / n), g.axis_y + r * std::sin(2.0 * pi * j / n), z});
  }
  Settings s = axi;
  s.grid = GridSpec::point_list(pts);
  const FieldSet f = coarse_grain(s, snap);
  const auto& ks = f.field("kinetic_stress");
  std::vector<double> out(9 * g.size(), 0.0);
  std::size_t q = 0;
  for (std::size_t k = 0; k < g.size(); ++k)
    for (int j = 0; j < count[k]; ++j, ++q) {
      const double th = 2.0 * pi * j / count[k], c = std::cos(th), sn = std::sin(th);
      const double e[3][3] = {{c, sn, 0.0}, {-sn, c, 0.0}, {0.0, 0.0, 1.0}};  // e_r, e_theta, e_z
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b)
          for (int u = 0; u < 3; ++u)
            for (int v = 0; v < 3; ++v)
              out[9 * k + static_cast<std::size_t>(3 * a + b)] +=
                  e[a][u] * ks.at(q, static_cast<std::size_t>(3 * u + v)) * e[b][v] / count[k];
    }
  return out;
}

double max_abs(const std::vector<double>& v) {
  double m = 0.0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

double worst_difference(const std::vector<double>& a, const std::vector<double>& b) {
  double m = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) m = std::max(m, std::abs(a[k] - b[k]));
  return m / max_abs(b);
}

// The engine against the Cartesian ring average at 8 times its angles: that plain average of the
// cut Gaussian converges only as 1 / n (the cut's jump), to ~2e-5 here; Lucy has no jump.
void check_exact(KernelKind kernel, double tol) {
  const Snapshot snap = flowing_snapshot();
  const Settings s = axisymmetric_settings(kernel);
  const FieldSet f = coarse_grain(s, snap);
  const std::vector<double>& exact = f.field("kinetic_stress").mean;
  const std::vector<double> fine = cartesian_ring_average(s, snap, 8);
  const double d_fine = worst_difference(exact, fine);
  std::printf("  worst |axisymmetric - Cartesian ring average at 8x the angles| / max = %.2e\n", d_fine);
  EXPECT_LT(d_fine, tol);
  // The off-diagonal components in the cylindrical basis are there (a frame error would show).
  EXPECT_GT(std::abs(exact[9 * 21 + 1]) + std::abs(exact[9 * 21 + 5]), 1e-3 * max_abs(fine));  // (4, 4): r theta, theta z
  if (kernel == KernelKind::lucy) {
    // No jump to correct: at the engine's own angles it is the same quadrature of the same field.
    const double d_same = worst_difference(exact, cartesian_ring_average(s, snap, 1));
    std::printf("  worst |axisymmetric - Cartesian ring average at its angles| / max = %.2e\n", d_same);
    EXPECT_LT(d_same, 1e-10);
  }
}

}  // namespace

// Issue 18's acceptance: equal to the azimuthal average of the 3D kinetic stress of Eq. 2 to 1e-4
// of its maximum (measured: Gaussian 4.6e-5, Lucy 5e-8).
TEST(AxisKinetic, ExactMatchesCartesianRingAverageGaussian) { check_exact(KernelKind::gaussian, 1e-4); }
TEST(AxisKinetic, ExactMatchesCartesianRingAverageLucy) { check_exact(KernelKind::lucy, 1e-6); }

// The ring-velocity variant is -(sum m v v phi - P P / rho) of the ring-averaged fields (what the
// engine gave before the exact average): it also holds rho Var_theta(V), here 0.56 of the maximum.
TEST(AxisKinetic, RingVelocityVariantKeepsTheRingFormula) {
  const Snapshot snap = flowing_snapshot();
  Settings s = axisymmetric_settings(KernelKind::gaussian);
  s.axisymmetric_kinetic = AxisymmetricKinetic::ring_velocity;
  const FieldSet f = coarse_grain(s, snap);
  const auto& ring = f.field("kinetic_stress");
  // With one snapshot the mean-flow variant is the ring formula too (V = P_ring / rho_ring).
  EXPECT_EQ(ring.mean, f.field("kinetic_stress_mean_flow").mean);
  // The exact setting changes kinetic_stress only.
  s.axisymmetric_kinetic = AxisymmetricKinetic::exact;
  const FieldSet e = coarse_grain(s, snap);
  EXPECT_EQ(e.field("kinetic_stress_mean_flow").mean, f.field("kinetic_stress_mean_flow").mean);
  EXPECT_EQ(e.field("density").mean, f.field("density").mean);
  const std::vector<double>& exact = e.field("kinetic_stress").mean;
  const double d = worst_difference(ring.mean, exact);
  std::printf("  ring-velocity variant: worst |ring - exact| / max = %.2e\n", d);
  EXPECT_GT(d, 0.05);
  // The difference, <P><P>/<rho> - <P P / rho> over the ring, is minus rho Var_theta(V) (Jensen):
  // the ring variant's diagonal is the more negative at every node.
  for (std::size_t k = 0; k < s.grid.size(); ++k)
    for (std::size_t a : {0u, 4u, 8u}) EXPECT_LE(ring.at(k, a), exact[9 * k + a] + 1e-4 * max_abs(exact)) << k << " " << a;
}
