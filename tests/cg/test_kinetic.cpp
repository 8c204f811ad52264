// Kinetic stress (issue 3, item 5): a uniform gas with a known velocity distribution, and a gas
// whose mean velocity changes in time (the two V conventions).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "cg_test_util.hpp"
#include "hourglass/cg/accumulator.hpp"
#include "hourglass/cg/kernel.hpp"

using namespace hourglass;
using namespace hourglass::cg;

namespace {

constexpr double kMass = 2.0e-3;
const Vec3 kSigma{0.5, 1.0, 2.0};  // thermal standard deviation per component [m/s]

struct Gas {
  Snapshot base;  // positions; velocities replaced per snapshot
  Settings settings;
  std::vector<double> s1, s2;  // sum phi, sum phi^2 at every grid point
};

Gas make_gas() {
  Gas g;
  Rng rng(41);
  for (int i = 0; i < 20000; ++i)
    cgtest::add_particle(g.base, i, rng.uniform(), rng.uniform(), rng.uniform(), 0, 0, 0, 0.002, kMass);
  g.settings.width = 0.05;
  g.settings.fields.contact_stress = false;
  g.settings.grid = GridSpec::cartesian(Axis{0.3, 0.7, 5}, Axis{0.3, 0.7, 5}, Axis{0.3, 0.7, 5});
  const GaussianKernel k(0.05, 3.0, 3);
  for (std::size_t q = 0; q < g.settings.grid.size(); ++q) {
    const Vec3 p = g.settings.grid.point(q);
    double a = 0.0, b = 0.0;
    for (std::size_t i = 0; i < g.base.size(); ++i) {
      const double phi = k.value(norm2(p - g.base.pos(i)));
      a += phi;
      b += phi * phi;
    }
    g.s1.push_back(a);
    g.s2.push_back(b);
  }
  return g;
}

Snapshot with_velocities(const Snapshot& base, Rng& rng, const Vec3& mean, double time) {
  Snapshot s = base;
  s.time = time;
  for (std::size_t i = 0; i < s.size(); ++i) {
    s.velocity[3 * i] = mean.x + kSigma.x * cgtest::gaussian(rng);
    s.velocity[3 * i + 1] = mean.y + kSigma.y * cgtest::gaussian(rng);
    s.velocity[3 * i + 2] = mean.z + kSigma.z * cgtest::gaussian(rng);
  }
  return s;
}

}  // namespace

// sigma^k_ab = -sum m v'_a v'_b phi with v' relative to V of the same snapshot. For velocities
// drawn independently of the positions its expectation is -rho sigma_a^2 (1 - 1/N_eff) delta_ab,
// N_eff = (sum phi)^2 / sum phi^2 (the local mean is estimated from the same grains); every
// component of every point agrees with it within 5 standard errors (block errors over 40
// snapshots), and the ratio to -rho sigma_a^2 is 1 - 1/N_eff.
TEST(KineticStress, UniformGasMatchesVelocityVariance) {
  const Gas g = make_gas();
  Settings s = g.settings;
  s.block_size = 1;
  Accumulator acc(s);
  Rng rng(99);
  for (int k = 0; k < 40; ++k) acc.add(with_velocities(g.base, rng, Vec3{3.0, -1.0, 0.5}, 0.01 * k));
  const FieldSet f = acc.result();
  ASSERT_EQ(f.blocks, 40u);
  const auto& ks = f.field("kinetic_stress");
  double ratio_sum[3] = {0, 0, 0}, expected_sum = 0.0;
  int worst_sigmas_over_3 = 0;
  for (std::size_t q = 0; q < s.grid.size(); ++q) {
    const double rho = f.field("density").at(q);
    EXPECT_NEAR(rho, kMass * g.s1[q], 1e-9 * rho);
    const double n_eff = g.s1[q] * g.s1[q] / g.s2[q];
    for (std::size_t a = 0; a < 3; ++a)
      for (std::size_t b = 0; b < 3; ++b) {
        const double expect = a == b ? -kMass * kSigma[static_cast<int>(a)] * kSigma[static_cast<int>(a)] * (g.s1[q] - g.s2[q] / g.s1[q]) : 0.0;
        const double got = ks.at(q, 3 * a + b), err = ks.err(q, 3 * a + b);
        ASSERT_GT(err, 0.0);
        EXPECT_LT(std::abs(got - expect), 5.0 * err) << "point " << q << " component " << a << b;
        worst_sigmas_over_3 += std::abs(got - expect) > 3.0 * err;
        if (a == b) ratio_sum[a] += got / (-rho * kSigma[static_cast<int>(a)] * kSigma[static_cast<int>(a)]);
      }
    expected_sum += 1.0 - 1.0 / n_eff;
  }
  EXPECT_LT(worst_sigmas_over_3, 12);  // of 1125: ~3 expected for Gaussian errors
  const double n = static_cast<double>(s.grid.size());
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(ratio_sum[a] / n, expected_sum / n, 0.01) << a;
  std::printf("  <sigma^k_aa / (-rho sigma_a^2)> = %.4f %.4f %.4f, 1 - 1/N_eff = %.4f\n", ratio_sum[0] / n,
              ratio_sum[1] / n, ratio_sum[2] / n, expected_sum / n);
}

// A gas whose mean velocity oscillates in time, U(t_k) = U0 + A sin(2 pi k / 40) along x: the
// instantaneous convention (Eq. 2) still sees only the thermal motion; the mean-flow convention
// adds the variance of U over the window, -rho A^2 / 2 in xx (plus the thermal noise of P, a
// fraction 1/N_eff of it), within 4 standard deviations of its scatter (~1%), and nothing elsewhere.
TEST(KineticStress, TimeDependentMeanFlowSeparatesConventions) {
  const Gas g = make_gas();
  Settings s = g.settings;
  s.block_size = 4;
  Accumulator acc(s);
  Rng rng(7);
  const double amp = 5.0;
  const int n_snap = 40;
  for (int k = 0; k < n_snap; ++k)
    acc.add(with_velocities(g.base, rng, Vec3{1.0 + amp * std::sin(2.0 * std::numbers::pi * k / n_snap), 0.0, 0.0}, 0.01 * k));
  const FieldSet f = acc.result();
  const auto& inst = f.field("kinetic_stress");
  const auto& mean_flow = f.field("kinetic_stress_mean_flow");
  for (std::size_t q = 0; q < s.grid.size(); ++q) {
    const double rho = f.field("density").at(q);
    const double thermal = kMass * kSigma.x * kSigma.x * g.s2[q] / g.s1[q] * (n_snap - 1.0) / n_snap;
    const double expect_xx = -(rho * amp * amp / 2.0 + thermal);
    // Its scatter: the covariance of U(t) with the thermal noise of P, std 2 sqrt(A^2/2 Var(P_th) / S).
    const double spread = 2.0 * std::sqrt(amp * amp / 2.0 * kMass * kMass * kSigma.x * kSigma.x * g.s2[q] / n_snap);
    EXPECT_NEAR(mean_flow.at(q, 0) - inst.at(q, 0), expect_xx, 4.0 * spread) << q;
    EXPECT_LT(4.0 * spread, 0.05 * std::abs(expect_xx));
    // yy, zz: only the thermal noise of P (a fraction 1/N_eff of the thermal stress) differs.
    for (std::size_t a : {4u, 8u}) {
      const double sig = a == 4 ? kSigma.y : kSigma.z;
      const double th = kMass * sig * sig * g.s2[q] / g.s1[q];
      EXPECT_LT(std::abs(mean_flow.at(q, a) - inst.at(q, a)), 3.0 * th) << q;
      EXPECT_GT(mean_flow.at(q, a) - inst.at(q, a), -3.0 * th) << q;
    }
    // The instantaneous convention: the thermal value, within 5% (40 snapshots).
    const double thermal_xx = -kMass * kSigma.x * kSigma.x * (g.s1[q] - g.s2[q] / g.s1[q]);
    EXPECT_NEAR(inst.at(q, 0), thermal_xx, 5.0 * inst.err(q, 0) + 1e-12) << q;
    // Pressures are minus the traces.
    EXPECT_NEAR(f.field("kinetic_pressure").at(q), -(inst.at(q, 0) + inst.at(q, 4) + inst.at(q, 8)), 1e-9 * rho);
    EXPECT_NEAR(f.field("kinetic_pressure_mean_flow").at(q),
                -(mean_flow.at(q, 0) + mean_flow.at(q, 4) + mean_flow.at(q, 8)), 1e-9 * rho);
  }
  // The velocity field is the mass-weighted time average of V: U0 (+ thermal noise).
  for (std::size_t q = 0; q < s.grid.size(); ++q) EXPECT_NEAR(f.field("velocity").at(q, 0), 1.0, 0.05);
}
