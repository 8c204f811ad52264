// The engine's blocked force loop (touch test over list chunks, SIMD pair kernel with staged fields,
// per-thread spill rows) against a direct sum of the contact law over every touching pair.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <iostream>
#include <map>
#include <stdexcept>
#include <utility>

#include <sys/resource.h>

#include "hourglass/core/rng.hpp"
#include "hourglass/dem/contact/models.hpp"
#include "hourglass/dem/engine.hpp"
#include "reference_loads.hpp"

namespace hd = hourglass::dem;

namespace {

constexpr double kRadius = 1.0 / 64.0;

// A dense jittered lattice (every neighbour pair overlapping by ~1e-6 m) beside a sparse one (no
// contacts), so that the list holds runs of contacts and runs of grains without any: blocks of
// many contacts, grains i of 8 consecutive contacts both within 16 indices and farther apart.
hd::Engine make_packing(std::uint64_t seed, int side = 9) {
  hd::EngineSettings s;
  s.dt = 1e-6;
  s.gravity[2] = 0.0;
  s.skin = 0.1 * kRadius;
  s.particle = hd::PairProperties{1e8, 2e8 / 7.0, 1e3, 1e3 / 3.0, 0.5};
  s.wall = s.particle;
  for (int k = 0; k < 3; ++k) { s.domain_lo[k] = -1.0; s.domain_hi[k] = 1.0; }
  hd::Engine e(s);
  hourglass::Rng rng(seed);
  const double mass = 7520.0 * 4.0 / 3.0 * M_PI * kRadius * kRadius * kRadius;
  std::int64_t id = 0;
  auto add = [&](double x, double y, double z) {
    e.particles.add(id++, x, y, z, kRadius, mass * rng.uniform(0.9, 1.1));
    e.particles.vx(e.particles.size() - 1) = rng.uniform(-0.05, 0.05);
    e.particles.vy(e.particles.size() - 1) = rng.uniform(-0.05, 0.05);
    e.particles.vz(e.particles.size() - 1) = rng.uniform(-0.05, 0.05);
    e.particles.wx(e.particles.size() - 1) = rng.uniform(-5.0, 5.0);
    e.particles.wy(e.particles.size() - 1) = rng.uniform(-5.0, 5.0);
    e.particles.wz(e.particles.size() - 1) = rng.uniform(-5.0, 5.0);
  };
  const double pitch = 2.0 * kRadius - 1e-6;
  for (int a = 0; a < side; ++a)
    for (int b = 0; b < side; ++b)
      for (int c = 0; c < side; ++c)
        add(-0.3 + a * pitch + rng.uniform(-1e-7, 1e-7), -0.15 + b * pitch + rng.uniform(-1e-7, 1e-7),
            -0.15 + c * pitch + rng.uniform(-1e-7, 1e-7));
  const double sparse = 3.0 * kRadius;
  for (int a = 0; a < 9; ++a)
    for (int b = 0; b < 9; ++b)
      for (int c = 0; c < 3; ++c) add(-0.25 + side * pitch + a * sparse, -0.15 + b * sparse, -0.15 + c * sparse);
  e.particles_changed();
  return e;
}

}  // namespace

// Thread counts: 3 and 16 give ranges shorter than the pairs' reach (a head that is also a tail,
// spill rows of several lower ranges on one grain); the 15^3 lattice gives several sweep chunks
// per range.
TEST(EngineForces, BlockedLoopEqualsADirectSumOverTouchingPairs) {
  for (const auto& [side, threads] : {std::pair{9, 1}, {9, 2}, {9, 3}, {9, 16}, {15, 1}, {15, 2}}) {
    hd::Engine e = make_packing(5, side);
    e.set_threads(threads);
    e.run(40);  // springs stretched, some contacts opened and closed
    const hd::EngineState before = e.export_state();
    const std::int64_t builds = e.rebuild_count();
    e.run(1);
    ASSERT_EQ(e.rebuild_count(), builds) << "the step rebuilt the list: indices moved";

    // The same step by hand: first half kick and drift, then the contact law over every pair.
    const hd::ParticleStore& p0 = before.particles;
    const std::size_t n = p0.size();
    const double dt = e.settings.dt, h = 0.5 * dt;
    std::vector<double> x(n), y(n), z(n), vx(n), vy(n), vz(n), wx(n), wy(n), wz(n);
    for (std::size_t i = 0; i < n; ++i) {
      vx[i] = p0.vx(i) + h * (p0.fx(i) * p0.inv_mass(i));
      vy[i] = p0.vy(i) + h * (p0.fy(i) * p0.inv_mass(i));
      vz[i] = p0.vz(i) + h * (p0.fz(i) * p0.inv_mass(i));
      wx[i] = p0.wx(i) + h * p0.tx(i) * p0.inv_inertia(i);
      wy[i] = p0.wy(i) + h * p0.ty(i) * p0.inv_inertia(i);
      wz[i] = p0.wz(i) + h * p0.tz(i) * p0.inv_inertia(i);
      x[i] = p0.x(i) + dt * vx[i];
      y[i] = p0.y(i) + dt * vy[i];
      z[i] = p0.z(i) + dt * vz[i];
    }
    std::map<std::pair<std::uint32_t, std::uint32_t>, const double*> spring;
    for (std::uint32_t i = 0; i + 1 < before.offsets.size(); ++i)
      for (std::uint32_t k = before.offsets[i]; k < before.offsets[i + 1]; ++k)
        spring[{i, before.partners[k]}] = &before.pair_shear[hd::kHistoryWidth * static_cast<std::size_t>(k)];
    std::vector<double> f(6 * n, 0.0);
    std::size_t touching = 0, with_history = 0;
    for (std::uint32_t i = 0; i < n; ++i)
      for (std::uint32_t j = i + 1; j < n; ++j) {
        const double dx = x[i] - x[j], dy = y[i] - y[j], dz = z[i] - z[j];
        const double rs = p0.radius(i) + p0.radius(j);
        if (dx * dx + dy * dy + dz * dz >= rs * rs) continue;
        const auto it = spring.find({i, j});
        ASSERT_NE(it, spring.end()) << "touching pair " << i << "," << j << " missing from the list";
        double s[3] = {it->second[0], it->second[1], it->second[2]};
        with_history += (s[0] != 0.0 || s[1] != 0.0 || s[2] != 0.0) ? 1 : 0;
        const double dist = std::sqrt(dx * dx + dy * dy + dz * dz);
        const double mi = p0.mass(i), mj = p0.mass(j);
        const hd::ContactInput in{dx / dist, dy / dist, dz / dist, rs - dist, p0.radius(i), p0.radius(j),
                                  p0.radius(i) * p0.radius(j) / rs, mi * mj / (mi + mj), vx[i] - vx[j],
                                  vy[i] - vy[j], vz[i] - vz[j], wx[i], wy[i], wz[i], wx[j], wy[j], wz[j], dt};
        const hd::ContactOutput c = hd::LinearLaw::evaluate(hd::LinearLaw::make(e.settings.particle), in, s);
        const double fi[6] = {c.fx, c.fy, c.fz, c.tix, c.tiy, c.tiz};
        const double fj[6] = {-c.fx, -c.fy, -c.fz, c.tjx, c.tjy, c.tjz};
        for (int q = 0; q < 6; ++q) {
          f[6 * i + q] += fi[q];
          f[6 * j + q] += fj[q];
        }
        ++touching;
      }
    ASSERT_GT(touching, 1500u);  // several blocks of the kernel
    ASSERT_GT(with_history, touching / 2);
    // Besides reference_loads.hpp's reasons the engine is compiled with -ffp-contract=off and this
    // test with the compiler's default (which fuses a * b + c on a native build for a CPU with FMA).
    // Overlaps of 1e-6 m taken from distances of 3e-2 m keep ~11 digits, so the two agree to
    // ~1e-12 of the largest force.
    ASSERT_NO_FATAL_FAILURE(demtest::expect_loads_match(
        e.particles, f, n, std::to_string(threads) + " threads, side " + std::to_string(side)));
  }
}

// Tangential springs are carried across a list rebuild by grain id: a rebuild that reorders the
// grains (the cell grid shifted) must hand every contact its spring, with the sign of the new
// pair orientation, exactly as a run without that rebuild has it.
TEST(EngineForces, SpringsSurviveARebuildThatReordersTheGrains) {
  hd::Engine a = make_packing(7), b = make_packing(7);
  a.run(40);
  b.run(40);
  for (int k = 0; k < 3; ++k) {  // a third of a cell: many grains change cell
    a.settings.domain_lo[k] -= 0.011;
    a.settings.domain_hi[k] -= 0.011;
  }
  a.request_rebuild();
  const std::int64_t builds_b = b.rebuild_count();
  a.run(1);
  b.run(1);
  ASSERT_EQ(b.rebuild_count(), builds_b);
  const hd::EngineState sa = a.export_state(), sb = b.export_state();
  std::size_t moved = 0;
  for (std::size_t i = 0; i < sa.particles.size(); ++i) moved += sa.particles.id[i] != sb.particles.id[i] ? 1 : 0;
  ASSERT_GT(moved, sa.particles.size() / 4) << "the shifted grid should reorder the grains";
  // Springs by (lower id, higher id), pointing from the lower id's grain to the higher one's.
  auto springs = [](const hd::EngineState& s) {
    std::map<std::pair<std::int64_t, std::int64_t>, std::array<double, 3>> out;
    for (std::size_t i = 0; i + 1 < s.offsets.size(); ++i)
      for (std::uint32_t k = s.offsets[i]; k < s.offsets[i + 1]; ++k) {
        const double* v = &s.pair_shear[hd::kHistoryWidth * static_cast<std::size_t>(k)];
        if (v[0] == 0.0 && v[1] == 0.0 && v[2] == 0.0) continue;
        const std::int64_t p = s.particles.id[i], q = s.particles.id[s.partners[k]];
        const double sign = p < q ? 1.0 : -1.0;
        out[{std::min(p, q), std::max(p, q)}] = {sign * v[0], sign * v[1], sign * v[2]};
      }
    return out;
  };
  const auto ma = springs(sa), mb = springs(sb);
  ASSERT_GT(mb.size(), 1000u);
  ASSERT_EQ(ma.size(), mb.size());
  double scale = 0.0;
  for (const auto& [key, v] : mb)
    for (double c : v) scale = std::max(scale, std::abs(c));
  for (const auto& [key, v] : mb) {
    const auto it = ma.find(key);
    ASSERT_NE(it, ma.end()) << "spring of " << key.first << "," << key.second << " lost in the rebuild";
    for (int c = 0; c < 3; ++c)
      ASSERT_NEAR(it->second[c], v[c], 1e-12 * scale) << "pair " << key.first << "," << key.second;
  }
}

// Forces are summed exactly (contributions rounded to a quantum): the state after a run is the same
// bits on any number of threads, one included, and for any split of the grains among them (the
// default split follows the threads' measured speeds, so it differs from run to run).
TEST(EngineForces, SameBitsOnAnyThreadCountAndSplit) {
  auto run = [](int threads, std::vector<double> shares) {
    hd::Engine e = make_packing(7, 15);
    // A floor under the dense lattice and a wall across its far end, pressed into both, and gravity.
    hd::Wall floor;
    floor.origin[2] = -0.15 - kRadius + 2e-6;
    hd::Wall side;
    side.normal[0] = -1.0;
    side.normal[2] = 0.0;
    side.origin[0] = -0.3 + 14 * (2.0 * kRadius - 1e-6) + kRadius - 2e-6;
    e.walls = {floor, side};
    e.settings.gravity[2] = -9.81;
    e.set_threads(threads);
    if (!shares.empty()) e.set_work_shares(shares);
    e.run(150);  // past a rebalance of the default split (every 128 steps)
    e.request_rebuild();
    e.run(150);
    return e.export_state();
  };
  const hd::EngineState two = run(2, {});
  ASSERT_GE(two.rebuilds, 2);
  for (const auto& [threads, shares] : std::vector<std::pair<int, std::vector<double>>>{
           {1, {}}, {2, {0.2, 0.8}}, {2, {0.7, 0.3}}, {2, {0.03, 0.97}}, {2, {0.97, 0.03}}, {3, {}}, {3, {0.1, 0.6, 0.3}}, {5, {}}}) {
    const hd::EngineState s = run(threads, shares);
    const std::string where = std::to_string(threads) + " threads, " + std::to_string(shares.size()) + " fixed shares";
    ASSERT_EQ(s.particles.id, two.particles.id) << where;
    for (int f = 0; f < hd::ParticleStore::kFieldCount; ++f)
      ASSERT_EQ(s.particles.column(f), two.particles.column(f)) << hd::ParticleStore::kFieldNames[f] << ", " << where;
    ASSERT_EQ(s.pair_shear, two.pair_shear) << where;
  }
}

// On several threads the rebuild before a step is decided from the sweeps of two steps back (no
// barrier per step), with a margin of one step's drift and acceleration. Free grains crossing the
// skin in ten steps: after runs of every length from 1 to 40 steps (each last step decided without
// a barrier, from a different phase of the motion), no grain is farther than skin / 2 from where it
// was at the last rebuild. Deciding without the margin fails this (up to 0.1 of skin / 2 beyond).
// The same for Hertz-Mindlin with constant-torque rolling: its forces, torques and quanta
// (reference_force) keep the sums exact on any split.
TEST(EngineForces, HertzMindlinWithRollingSameBitsOnAnyThreadCountAndSplit) {
  auto run = [](int threads, std::vector<double> shares) {
    hd::Engine e = make_packing(11, 11);
    hd::PairProperties pp;
    pp.e_star = 1e11; pp.g_star = 4e10; pp.restitution = 0.8; pp.mu = 0.5; pp.mu_roll = 0.05;
    e.settings.model = {hd::NormalModel::hertz_mindlin, hd::RollingModel::constant_torque};
    e.settings.particle = pp;
    e.settings.wall = pp;
    hd::Wall floor;
    floor.origin[2] = -0.15 - kRadius + 2e-6;
    e.walls = {floor};
    e.settings.gravity[2] = -9.81;
    e.set_threads(threads);
    if (!shares.empty()) e.set_work_shares(shares);
    e.run(140);
    return e.export_state();
  };
  const hd::EngineState two = run(2, {});
  for (const auto& [threads, shares] :
       std::vector<std::pair<int, std::vector<double>>>{{2, {0.2, 0.8}}, {3, {}}, {5, {0.1, 0.1, 0.5, 0.2, 0.1}}}) {
    const hd::EngineState s = run(threads, shares);
    const std::string where = std::to_string(threads) + " threads";
    ASSERT_EQ(s.particles.id, two.particles.id) << where;
    for (int f = 0; f < hd::ParticleStore::kFieldCount; ++f)
      ASSERT_EQ(s.particles.column(f), two.particles.column(f)) << hd::ParticleStore::kFieldNames[f] << ", " << where;
    ASSERT_EQ(s.pair_shear, two.pair_shear) << where;
    ASSERT_EQ(s.wall_shear, two.wall_shear) << where;
  }
}

TEST(EngineForces, RebuildsDecidedTwoStepsBackKeepTheListValid) {
  hd::EngineSettings s;
  s.dt = 1e-4;
  s.gravity[2] = -9.81;
  s.skin = 0.01;
  s.particle = hd::PairProperties{1e3, 2e3 / 7.0, 10.0, 10.0 / 3.0, 0.5};
  s.wall = s.particle;
  for (int k = 0; k < 3; ++k) { s.domain_lo[k] = -1.0; s.domain_hi[k] = 1.0; }
  for (int threads : {1, 2, 3}) {
    hd::Engine e(s);
    hourglass::Rng rng(11);
    std::int64_t id = 0;
    for (int a = 0; a < 6; ++a)
      for (int b = 0; b < 6; ++b)
        for (int c = 0; c < 6; ++c) {
          e.particles.add(id++, -0.25 + 0.1 * a, -0.25 + 0.1 * b, -0.25 + 0.1 * c, 0.01, 0.01);
          const std::size_t i = e.particles.size() - 1;
          // Up to 5 m/s: 5e-4 m a step, a tenth of skin / 2.
          e.particles.vx(i) = rng.uniform(-2.9, 2.9);
          e.particles.vy(i) = rng.uniform(-2.9, 2.9);
          e.particles.vz(i) = rng.uniform(-2.9, 2.9);
        }
    e.set_threads(threads);
    double worst = 0.0;
    for (int n = 1; n <= 40; ++n) {
      e.run(n);
      worst = std::max(worst, e.largest_list_offset());
    }
    EXPECT_LE(worst, 0.5 * s.skin) << threads << " threads";
    EXPECT_GT(worst, 0.4 * s.skin) << threads << " threads";  // the list was used close to its limit
    EXPECT_GT(e.rebuild_count(), 50) << threads << " threads";
  }
}

// A sum beyond the range of the exact multi-thread sums (grains placed inside one another)
// stops the run with an error that says so, instead of wrapping around.
TEST(EngineForces, GrainsInsideOneAnotherStopTheRun) {
  hd::EngineSettings s;
  s.gravity[2] = 0.0;
  hd::Engine e(s);
  e.set_threads(2);
  e.particles.add(0, 0.0, 0.0, 0.0, kRadius, 1e-3);
  e.particles.add(1, 0.2 * kRadius, 0.0, 0.0, kRadius, 1e-3);  // overlap 1.8 r
  e.particles.add(2, 0.5, 0.0, 0.0, kRadius, 1e-3);
  e.particles.add(3, 0.5 + 1.9 * kRadius, 0.0, 0.0, kRadius, 1e-3);  // overlap 0.1 r: in range
  try {
    e.run(1);
    FAIL() << "no error for grains overlapping by 1.8 radii";
  } catch (const std::runtime_error& err) {
    EXPECT_NE(std::string(err.what()).find("inside one another"), std::string::npos) << err.what();
  }
  hd::Engine ok(s);
  ok.set_threads(2);
  ok.particles.add(0, 0.5, 0.0, 0.0, kRadius, 1e-3);
  ok.particles.add(1, 0.5 + 1.9 * kRadius, 0.0, 0.0, kRadius, 1e-3);
  ok.run(0);  // the forces of the starting positions, at rest: the spring alone
  EXPECT_NEAR(ok.particles.fx(1), s.particle.kn * 0.1 * kRadius, 1e-12 * s.particle.kn * kRadius);
  EXPECT_NO_THROW(ok.run(10));
}

TEST(EngineForces, FixedWorkSharesAreChecked) {
  hd::Engine e{hd::EngineSettings{}};
  e.set_threads(2);
  EXPECT_THROW(e.set_work_shares({1.0}), std::invalid_argument);          // one per thread
  EXPECT_THROW(e.set_work_shares({0.7, 0.7}), std::invalid_argument);     // sum 1
  EXPECT_THROW(e.set_work_shares({-0.1, 1.1}), std::invalid_argument);    // none negative
  EXPECT_THROW(e.set_work_shares({NAN, 0.5}), std::invalid_argument);
  EXPECT_NO_THROW(e.set_work_shares({0.3, 0.7}));
  EXPECT_NO_THROW(e.set_work_shares({}));  // back to shares that follow the threads' speeds
}

// A domain of 100 m for centimetre grains would be a grid of 1024^3 cells at the cell size the
// grains ask for (8 GB of cell starts); the grid gets wider cells instead, and the contact is found.
TEST(EngineForces, HugeDomainGetsWiderCells) {
  hd::EngineSettings s;
  s.gravity[2] = 0.0;
  for (int k = 0; k < 3; ++k) { s.domain_lo[k] = -50.0; s.domain_hi[k] = 50.0; }
  hd::Engine e(s);
  e.particles.add(0, 10.0, 10.0, 10.0, kRadius, 1e-3);
  e.particles.add(1, 10.0 + 1.9 * kRadius, 10.0, 10.0, kRadius, 1e-3);
  e.run(0);
  EXPECT_NEAR(e.particles.fx(1), s.particle.kn * 0.1 * kRadius, 1e-9 * s.particle.kn * kRadius);
  EXPECT_NEAR(e.particles.fx(0), -s.particle.kn * 0.1 * kRadius, 1e-9 * s.particle.kn * kRadius);
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  EXPECT_LT(usage.ru_maxrss, 1500L * 1024) << "peak resident set in kB";  // ctest runs each test alone
}
