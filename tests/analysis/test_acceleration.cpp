#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "hourglass/analysis/acceleration.hpp"
#include "hourglass/core/error.hpp"

using namespace hourglass::analysis;

namespace {
constexpr double g = 9.81;

// Self-similar acceleration profile F(h) = a/g with ∫_0^∞ F dh = gamma exactly.
double profile_f(double h, double gamma) { return std::exp(-h / gamma); }

struct PairOfSnapshots {
  std::vector<std::int64_t> id_a, id_b;
  std::vector<double> pos_a, vel_a, pos_b, vel_b;
};

// Grains spread over the axial column, each moving down and accelerating by g F(z_mid / R) plus a
// collisional noise; a few are re-inserted at the top between the two snapshots.
PairOfSnapshots make_pair_of_snapshots(std::mt19937_64& gen, double R, double gamma, double width, double dt,
                                       int n, double noise_sd, int dim) {
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  std::uniform_real_distribution<double> height(0.0, 8.0 * R);
  std::normal_distribution<double> noise(0.0, noise_sd);
  PairOfSnapshots s;
  for (int k = 0; k < n; ++k) {
    const double x = 3.0 * width * u(gen), y = (dim == 3 ? 3.0 * width * u(gen) : 0.2 * u(gen));
    const double zmid = height(gen);
    const double a = g * profile_f(zmid / R, gamma) + noise(gen);
    const double vmid = -std::sqrt(2.0 * g * std::max(zmid, 0.0) * 0.1) - 0.05;
    const double va = vmid + 0.5 * a * dt, vb = vmid - 0.5 * a * dt;
    const double za = zmid - 0.5 * vmid * dt;
    const double zb = za + 0.5 * (va + vb) * dt;
    s.id_a.push_back(k);
    s.pos_a.insert(s.pos_a.end(), {x, y, za});
    s.vel_a.insert(s.vel_a.end(), {0.0, 0.0, va});
    const bool reinserted = k % 97 == 0;
    s.id_b.push_back(k);
    s.pos_b.insert(s.pos_b.end(), {x, y, reinserted ? 20.0 * R : zb});
    s.vel_b.insert(s.vel_b.end(), {0.0, 0.0, reinserted ? 0.0 : vb});
  }
  // A grain only in the second snapshot (never matched).
  s.id_b.push_back(n + 5);
  s.pos_b.insert(s.pos_b.end(), {0.0, 0.0, R});
  s.vel_b.insert(s.vel_b.end(), {0.0, 0.0, -1.0});
  return s;
}
}  // namespace

TEST(Gamma, ExactProfileOnFineGrid) {
  const double gamma = 1.09;
  std::vector<double> h, f, s;
  for (int i = 0; i < 400; ++i) {
    h.push_back(0.0125 + 0.025 * i);
    f.push_back(profile_f(h.back(), gamma));
    s.push_back(1e-3);
  }
  const auto r = integrate_gamma(h, f, s);
  // The constant hold over [0, h_0] misses F's slope there (~h_0^2 / 2 gamma); the tail beyond the
  // cut (F < 1e-3, the default one sigma) holds ~gamma * 1e-3.
  EXPECT_NEAR(r.gamma, gamma, 2e-3);
  EXPECT_LT(r.gamma, gamma);
  EXPECT_NEAR(r.h_cut, -gamma * std::log(1e-3), 0.06);
  // Error is the quadrature of the bin errors: sqrt(sum w^2) * 1e-3 ~ sqrt(h_cut * dh) * 1e-3.
  EXPECT_NEAR(r.error, std::sqrt(r.h_cut * 0.025) * 1e-3, 2e-4);
}

TEST(Gamma, HeavisideGivesOne) {
  // The free-fall-arch picture: a/g = 1 below h = 1, 0 above; gamma = 1 (up to one half bin).
  std::vector<double> h, f, s;
  for (int i = 0; i < 80; ++i) {
    h.push_back(0.025 + 0.05 * i);
    f.push_back(h.back() < 1.0 ? 1.0 : 0.0);
    s.push_back(0.01);
  }
  const auto r = integrate_gamma(h, f, s);
  EXPECT_NEAR(r.gamma, 1.0, 0.026);
  EXPECT_NEAR(r.h_cut, 1.025, 1e-12);
}

// Issue 22: bins out of height order were sorted silently (here h reversed but a/g not would give
// 2.0 for a profile whose integral is 2.4); now they are an error naming the offending bin.
TEST(Gamma, BinsOutOfOrderAreAnError) {
  const std::vector<double> h = {0.5, 1.5, 2.5, 3.5}, f = {1.0, 0.8, 0.5, 0.2}, s(4, 0.01);
  GammaOptions all;
  all.n_sigma = 0.0;  // no cut: the whole profile
  EXPECT_NEAR(integrate_gamma(h, f, s, all).gamma, 0.5 + 0.9 + 0.65 + 0.35, 1e-12);
  auto message = [&](std::vector<double> hh) {
    try {
      integrate_gamma(hh, f, s, all);
    } catch (const hourglass::Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message({3.5, 2.5, 1.5, 0.5}).find("h must increase strictly (h[1] = 2.5 after h[0] = 3.5)"), std::string::npos);
  EXPECT_NE(message({0.5, 2.5, 1.5, 3.5}).find("h[2] = 1.5"), std::string::npos);
  EXPECT_NE(message({0.5, 1.5, 1.5, 3.5}).find("increase strictly"), std::string::npos);
  EXPECT_NE(message({0.5, std::nan(""), 2.5, 3.5}).find("h[1] = nan is not finite"), std::string::npos);
}

TEST(Gamma, NoiseTailIsCut) {
  std::vector<double> h, f, s;
  std::mt19937_64 gen(1);
  std::normal_distribution<double> noise(0.0, 0.05);
  for (int i = 0; i < 60; ++i) {
    h.push_back(0.05 + 0.1 * i);
    f.push_back(profile_f(h.back(), 1.0) + (h.back() > 3 ? noise(gen) : 0.0));
    s.push_back(0.05);
  }
  GammaOptions two_sigma;
  two_sigma.n_sigma = 2.0;
  two_sigma.consecutive = 2;
  const auto r = integrate_gamma(h, f, s, two_sigma);
  EXPECT_LT(r.h_cut, 3.0);
  EXPECT_GT(r.h_cut, 1.5);
  EXPECT_NEAR(r.gamma, 1.0 - std::exp(-r.h_cut), 0.03);
}

TEST(Acceleration, KnownProfileFromSyntheticParticles) {
  const double R = 0.125, rp = R / 8, width = 2 * rp, dt = 0.0798 / 8, gamma = 1.09;
  AxialBinning bins;
  bins.bin_width = width;
  bins.n_bins = 30;  // 7.5 R of the 8 R the grains fill
  AxialAccelerationAccumulator acc(bins);
  std::mt19937_64 gen(2024);
  for (int pair = 0; pair < 80; ++pair) {
    const auto s = make_pair_of_snapshots(gen, R, gamma, width, dt, 3000, 0.5 * g, 3);
    acc.add_pair(s.id_a, s.pos_a, s.vel_a, s.id_b, s.pos_b, s.vel_b, dt);
  }
  EXPECT_EQ(acc.pairs(), 80u);
  EXPECT_GT(acc.rejected(), 0u);
  const auto p = acc.profile();
  // About 3000 / 9 / 32 grains per bin per pair: every bin is well filled and unbiased.
  std::vector<double> h, f, s;
  int within = 0, checked = 0;
  for (std::size_t b = 0; b < p.z.size(); ++b) {
    ASSERT_GT(p.count[b], 50u);
    const double expected = profile_f(p.z[b] / R, gamma);
    // Bin average of exp over its width differs from the centre value by ~ (w/R)^2/24/gamma^2.
    if (std::abs(p.mean[b] / g - expected) < 2.0 * p.error[b] / g + 0.004) ++within;
    ++checked;
    h.push_back(p.z[b] / R);
    f.push_back(p.mean[b] / g);
    s.push_back(p.error[b] / g);
  }
  EXPECT_GE(within, static_cast<int>(0.9 * checked));
  const auto r = integrate_gamma(h, f, s);
  EXPECT_NEAR(r.gamma, gamma, 3.0 * r.error + 0.02);
  EXPECT_GT(r.error, 0.002);
  EXPECT_LT(r.error, 0.05);
}

TEST(Acceleration, OnlyTheAxialColumnCounts) {
  AxialBinning bins;
  bins.bin_width = 0.1;
  bins.n_bins = 2;
  AxialAccelerationAccumulator acc(bins);
  // Grain 1 on the axis at z = 0.05 (bin 0); grain 2 off axis in y (excluded in 3D); grain 3 at z = 0.15.
  const std::vector<std::int64_t> ids = {1, 2, 3};
  const std::vector<double> pa = {0.0, 0.0, 0.05, 0.0, 0.07, 0.05, 0.02, -0.03, 0.15};
  const std::vector<double> va = {0, 0, -1.0, 0, 0, -1.0, 0, 0, -0.5};
  const std::vector<double> vb = {0, 0, -1.1, 0, 0, -1.1, 0, 0, -0.52};
  const double dt = 0.01;
  std::vector<double> pb = pa;
  for (int k = 0; k < 3; ++k) pb[3 * k + 2] += 0.5 * (va[3 * k + 2] + vb[3 * k + 2]) * dt;
  EXPECT_EQ(acc.add_pair(ids, pa, va, ids, pb, vb, dt), 2u);
  auto p = acc.profile();
  EXPECT_EQ(p.count[0], 1u);
  EXPECT_EQ(p.count[1], 1u);
  EXPECT_NEAR(p.mean[0], 10.0, 1e-9);
  EXPECT_NEAR(p.mean[1], 2.0, 1e-9);
  EXPECT_TRUE(std::isnan(p.error[0]));
  // The slab: y is the depth and does not select.
  bins.dim = 2;
  AxialAccelerationAccumulator slab(bins);
  EXPECT_EQ(slab.add_pair(ids, pa, va, ids, pb, vb, dt), 3u);
}

TEST(OutletVelocity, PredictionAndGammaFit) {
  const auto p = predicted_outlet_velocity(1.09, 0.02, g, 0.125);
  EXPECT_NEAR(p.v, std::sqrt(2 * 1.09 * g * 0.125), 1e-12);
  EXPECT_NEAR(p.error, p.v * 0.01 / 1.09, 1e-12);
  std::vector<double> radius = {0.0625, 0.09375, 0.125, 0.15625}, v, ve;
  for (double R : radius) v.push_back(std::sqrt(2 * 1.2 * g * R)), ve.push_back(0.01);
  const auto fit = gamma_from_outlet_velocities(radius, v, ve, g);
  EXPECT_NEAR(fit.gamma, 1.2, 1e-9);
  EXPECT_GT(fit.error, 0.0);
  EXPECT_LT(fit.error, 0.05);
}

// The snapshot pairs of a stream: the partner is the kept snapshot closest to dt before (within
// 10 %), and snapshots older than 1.5 dt are dropped.
TEST(Acceleration, SnapshotPairingPicksTheClosestWithinTenPercent) {
  SnapshotPairing pairs(0.01);
  for (double t : {0.0, 0.004, 0.0089, 0.0107}) pairs.keep({t, {}, {}, {}});
  EXPECT_EQ(pairs.partner(0.003), nullptr);                // nothing 0.01 before
  ASSERT_NE(pairs.partner(0.0195), nullptr);
  EXPECT_EQ(pairs.partner(0.0195)->time, 0.0089);          // 0.0106 beats 0.0155 and 0.0088
  ASSERT_NE(pairs.partner(0.0108), nullptr);
  EXPECT_EQ(pairs.partner(0.0108)->time, 0.0);             // 0.0108 apart: within 10 %
  EXPECT_EQ(pairs.partner(0.0115), nullptr);               // 0.0115 and 0.0075 apart: outside
  pairs.keep({0.02, {}, {}, {}});                          // drops what is older than 0.005
  ASSERT_EQ(pairs.kept().size(), 3u);
  EXPECT_EQ(pairs.kept().front().time, 0.0089);
}

// The sums behind a profile, restored (also into fewer bins: the lower part of a taller stack).
TEST(Acceleration, RestoredSumsGiveTheSameProfile) {
  std::mt19937_64 gen(5);
  AxialBinning b;
  b.bin_width = 0.02;
  b.n_bins = 12;
  AxialAccelerationAccumulator acc(b);
  for (int k = 0; k < 3; ++k) {
    const auto s = make_pair_of_snapshots(gen, 0.1, 1.0, b.bin_width, 0.005, 4000, 1.0, 3);
    acc.add_pair(s.id_a, s.pos_a, s.vel_a, s.id_b, s.pos_b, s.vel_b, 0.005);
  }
  AxialBinning fewer = b;
  fewer.n_bins = 7;
  AxialAccelerationAccumulator same(b), low(fewer);
  same.restore(acc.sums());
  low.restore(acc.sums());
  const auto p = acc.profile(), q = same.profile(), r = low.profile();
  EXPECT_EQ(p.mean, q.mean);
  EXPECT_EQ(same.pairs(), 3u);
  EXPECT_GT(p.count[3], 10u);
  for (std::size_t k = 0; k < 7; ++k) {
    EXPECT_EQ(p.mean[k], r.mean[k]);
    EXPECT_EQ(p.error[k], r.error[k]);
  }
  AxialBinning more = b;
  more.n_bins = 13;
  AxialAccelerationAccumulator tall(more);
  EXPECT_THROW(tall.restore(acc.sums()), hourglass::Error);
}

// Grains in free fall from rest at height z0: u^2 = 2 g (z0 - z) is linear in z, so the quadratic
// extrapolation is exact and (u(0)^2 - u(top)^2) / (2 g R) must equal the top bin's height over R,
// which is also what the integral of a/g = 1 over all bins gives (F held at 1 down to h = 0).
TEST(Gamma, SpeedIdentityEqualsTheIntegralInFreeFall) {
  const double g = 9.81, R = 0.1, w = 0.02, z0 = 0.5, dt = 1e-3;
  AxialBinning b;
  b.bin_width = w;
  b.n_bins = 15;
  AxialAccelerationAccumulator acc(b);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> zs(0.0, 0.3), xs(-0.4 * w, 0.4 * w);
  const std::size_t n = 20000;
  std::vector<std::int64_t> id(n);
  std::vector<double> pa(3 * n), va(3 * n), pb(3 * n), vb(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    id[i] = static_cast<std::int64_t>(i);
    // placed so that the midpoint of the pair is at zm: it falls from zm + u dt/2 (to second order)
    const double zm = zs(rng), um = std::sqrt(2.0 * g * (z0 - zm));
    const double ua = um - 0.5 * g * dt, ub = um + 0.5 * g * dt;
    const double za = zm + 0.5 * (ua + ub) * 0.5 * dt, zb = zm - 0.5 * (ua + ub) * 0.5 * dt;
    pa[3 * i] = pb[3 * i] = xs(rng);
    pa[3 * i + 1] = pb[3 * i + 1] = xs(rng);
    pa[3 * i + 2] = za;
    pb[3 * i + 2] = zb;
    va[3 * i + 2] = -ua;
    vb[3 * i + 2] = -ub;
  }
  acc.add_pair(id, pa, va, id, pb, vb, dt);
  const AccelerationProfile prof = acc.profile();
  std::vector<double> h, f, s;
  for (std::size_t k = 0; k < prof.z.size(); ++k) {
    h.push_back(prof.z[k] / R);
    f.push_back(prof.mean[k] / g);
    s.push_back(std::max(prof.error[k] / g, 1e-6));
    EXPECT_NEAR(prof.mean[k] / g, 1.0, 1e-9);
  }
  GammaOptions all;
  all.consecutive = h.size() + 1;
  const GammaResult lagrangian = integrate_gamma(h, f, s, all);
  const SpeedIdentity ke = gamma_from_axis_speeds(prof, g, R, 0.0);
  EXPECT_NEAR(lagrangian.gamma, h.back(), 1e-9);
  EXPECT_NEAR(ke.h_top, h.back(), 1e-12);
  // The bins' mean speed is the mean of sqrt(z0 - z) over the bin, not its value at the centre:
  // a bias of order (w / (z0 - z))^2 / 96, below 2e-4 here.
  EXPECT_NEAR(ke.u_outlet, std::sqrt(2.0 * g * z0), 2e-3 * std::sqrt(2.0 * g * z0));
  EXPECT_NEAR(ke.gamma, lagrangian.gamma, 2e-3 * lagrangian.gamma);
  EXPECT_GT(ke.error, 0.0);
  EXPECT_THROW(gamma_from_axis_speeds(AccelerationProfile{}, g, R, 0.0), hourglass::Error);
}
