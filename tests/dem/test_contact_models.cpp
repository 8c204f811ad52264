// The contact-model interface (dem/contact/): each composed model against its analytic collision,
// the linear law against the engine's law before the interface (legacy_linear_law.hpp) bit for bit, constant-torque rolling
// against the rolling sphere's deceleration, and the materials' mixing rules and config.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>
#include <string>

#include <fmt/format.h>

#include "deck_text.hpp"
#include "hourglass/core/error.hpp"
#include "hourglass/dem/contact/models.hpp"
#include "hourglass/dem/engine.hpp"
#include "hourglass/dem/materials.hpp"
#include "hourglass/dem/silo_config.hpp"
#include "hourglass/dem/simulation.hpp"
#include "hourglass/io/config.hpp"
#include "legacy_linear_law.hpp"

namespace hd = hourglass::dem;

namespace {

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Two grains of radius r and mass m approach head on along x at relative speed v; the model alone,
// integrated by velocity Verlet (forces from the half-step velocities, as in the engine).
struct Collision {
  double contact_time = 0, restitution = 0, max_overlap = 0, max_energy_error = 0;
};

template <class Model>
Collision collide(const typename Model::Params& p, double r, double m, double v, double dt) {
  double x0 = -r, x1 = r, v0 = 0.5 * v, v1 = -0.5 * v;  // touching at t = 0
  double h[Model::kHistory > 0 ? Model::kHistory : 1] = {};
  const double e0 = 0.5 * m * (v0 * v0 + v1 * v1);
  auto force_on_1 = [&](double vh0, double vh1, double& overlap) {
    overlap = 2.0 * r - (x1 - x0);
    if (!(overlap > 0.0)) return 0.0;
    hd::ContactInput c{};
    c.nx = 1.0;  // from grain 0 to grain 1: grain 1 is "i"
    c.overlap = overlap;
    c.ri = r; c.rj = r;
    c.r_eff = hd::pair_r_eff(r, r);
    c.m_eff = hd::pair_m_eff(m, m);
    c.dvx = vh1 - vh0;
    c.dt = dt;
    return Model::evaluate(p, c, h).fx;
  };
  Collision out;
  double overlap = 0.0, f = 0.0, t = 0.0;
  bool touched = false;
  for (long step = 0; step < 100'000'000; ++step) {
    const double vh0 = v0 - 0.5 * dt * f / m, vh1 = v1 + 0.5 * dt * f / m;
    x0 += dt * vh0; x1 += dt * vh1;
    f = force_on_1(vh0, vh1, overlap);
    v0 = vh0 - 0.5 * dt * f / m; v1 = vh1 + 0.5 * dt * f / m;
    t += dt;
    if (overlap > 0.0) {
      touched = true;
      out.max_overlap = std::max(out.max_overlap, overlap);
      const double e = 0.5 * m * (v0 * v0 + v1 * v1) + Model::elastic_energy(p, overlap, hd::pair_r_eff(r, r), h);
      out.max_energy_error = std::max(out.max_energy_error, std::fabs(e - e0) / e0);
    } else if (touched) {
      break;
    }
  }
  out.contact_time = t - dt;  // the last step ended apart
  out.restitution = (v1 - v0) / v;
  return out;
}

// Hertz elastic collision: t_c = 2 I delta_max / v with delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5) and
// I = int_0^1 (1 - x^(5/2))^(-1/2) dx = (2/5) B(2/5, 1/2): t_c = 2.868 (m*^2 / (R* E*^2 v))^(1/5).
double hertz_max_overlap(double e_star, double r_eff, double m_eff, double v) {
  return std::pow(15.0 * m_eff * v * v / (16.0 * e_star * std::sqrt(r_eff)), 0.4);
}
double hertz_contact_time(double e_star, double r_eff, double m_eff, double v) {
  const double integral = 0.4 * std::tgamma(0.4) * std::tgamma(0.5) / std::tgamma(0.9);
  return 2.0 * integral * hertz_max_overlap(e_star, r_eff, m_eff, v) / v;
}

// Grains of 2 mm radius, glass-like density, a soft E (as DEM silo studies use).
constexpr double kR = 2e-3, kRho = 2500.0;
const double kM = kRho * 4.0 / 3.0 * M_PI * kR * kR * kR;

hd::Material glass(double e = 0.9) {
  hd::Material g;
  g.name = "glass";
  g.youngs_modulus = 5e7;
  g.poisson_ratio = 0.25;
  g.density = kRho;
  g.friction = 0.5;
  g.restitution = e;
  return g;
}

hd::PairProperties hertz_pair(double e) {
  hd::MaterialTable t;
  t.materials.push_back(glass(e));
  return t.mix(0, 0);
}

}  // namespace

TEST(ContactModels, HertzClosedFormConstantIs2868) {
  const double e_star = 1e7, r_eff = 1e-3, m_eff = 1e-5, v = 1.0;
  const double tc = hertz_contact_time(e_star, r_eff, m_eff, v);
  const double scale = std::pow(m_eff * m_eff / (r_eff * e_star * e_star * v), 0.2);
  EXPECT_NEAR(tc / scale, 2.868, 5e-4);
}

TEST(ContactModels, HertzHeadOnCollisionMatchesTheClosedFormContactTimeAndOverlap) {
  const hd::PairProperties pp = hertz_pair(1.0);  // e = 1: no damping
  const auto p = hd::HertzMindlin::make(pp);
  EXPECT_EQ(p.damping.factor, 0.0);
  for (const double v : {0.1, 1.0, 5.0}) {
    const double tc = hertz_contact_time(pp.e_star, 0.5 * kR, 0.5 * kM, v);
    const Collision c = collide<hd::HertzMindlin>(p, kR, kM, v, tc / 5000.0);
    EXPECT_NEAR(c.contact_time, tc, 0.01 * tc) << "v = " << v;
    EXPECT_NEAR(c.max_overlap, hertz_max_overlap(pp.e_star, 0.5 * kR, 0.5 * kM, v),
                0.01 * hertz_max_overlap(pp.e_star, 0.5 * kR, 0.5 * kM, v));
    EXPECT_NEAR(c.restitution, 1.0, 1e-4);
    // The model's elastic energy is the potential of its force: kinetic + elastic is conserved.
    EXPECT_LT(c.max_energy_error, 1e-4) << "v = " << v;
    // collision() integrates the same law on its own.
    const hd::CollisionFigures f = hd::HertzMindlin::collision(p, 0.5 * kM, 0.5 * kR, v);
    EXPECT_NEAR(f.contact_time, tc, 1e-4 * tc);
    EXPECT_NEAR(f.restitution, 1.0, 1e-6);
  }
}

// The damping -2 sqrt(5/6) beta sqrt(S_n m*) v_n gives the input e exactly when the force may pull
// (collision(), without the no-tension cut, to its integration error), at any impact speed. The
// model cuts the force at zero, so the grains part a little earlier and faster: e within 1 % of
// the input for e >= 0.9 (+0.23 % at 0.9, +1 % at 0.8, +10 % at 0.5).
TEST(ContactModels, HertzRestitutionIsTheInputCoefficient) {
  for (const double e : {0.3, 0.5, 0.8, 0.9, 0.95}) {
    const auto p = hd::HertzMindlin::make(hertz_pair(e));
    for (const double v : {0.1, 2.0}) {
      const hd::CollisionFigures f = hd::HertzMindlin::collision(p, 0.5 * kM, 0.5 * kR, v);
      EXPECT_NEAR(f.restitution, e, 1e-4 * e) << "e = " << e << ", v = " << v;
      if (e < 0.9) continue;
      const double tc = hertz_contact_time(p.normal.e_star, 0.5 * kR, 0.5 * kM, v);
      const Collision c = collide<hd::HertzMindlin>(p, kR, kM, v, tc / 5000.0);
      EXPECT_NEAR(c.restitution, e, 0.01 * e) << "e = " << e << ", v = " << v;
      EXPECT_GE(c.restitution, e - 1e-4);  // the cut only speeds the parting
      // Damping lengthens the contact (by 1.1 % at e = 0.9); collision() gives it.
      EXPECT_GT(c.contact_time, tc);
      EXPECT_NEAR(c.contact_time, f.contact_time, 0.01 * f.contact_time);
    }
  }
}

TEST(ContactModels, LinearCollisionIsTheClosedFormAndTheIntegratorAgrees) {
  hd::PairProperties pp;
  pp.kn = 1e6; pp.nu_n = 100.0;
  const auto p = hd::LinearLaw::make(pp);
  const double m = 0.06;
  const hd::CollisionFigures closed = hd::LinearLaw::collision(p, m, 0.01, 1.0);
  const hd::CollisionFigures legacy = hd::linear_dashpot_collision(pp.kn, pp.nu_n, m);
  EXPECT_TRUE(same_bits(closed.contact_time, legacy.contact_time));
  EXPECT_TRUE(same_bits(closed.restitution, legacy.restitution));
  const hd::CollisionFigures numeric =
      hd::integrate_collision<hd::LinearNormal, hd::ViscousDamping>(p.normal, p.damping, m, 0.01, 1.0);
  EXPECT_NEAR(numeric.contact_time, closed.contact_time, 1e-4 * closed.contact_time);
  EXPECT_NEAR(numeric.restitution, closed.restitution, 1e-4);
}

// The linear law composed from its pieces is the engine's law before the interface, bit for bit, for pairs
// and walls, sticking and sliding, on random inputs.
TEST(ContactModels, LinearLawIsEvaluateContactBitForBit) {
  std::mt19937_64 gen(19);
  std::uniform_real_distribution<double> u(-1.0, 1.0), pos(0.0, 1.0);
  const legacy::ContactParams old_law{1e8 * (0.5 + pos(gen)), 2e7, 1e3, 300.0, 0.5};
  hd::PairProperties pp;
  pp.kn = old_law.kn; pp.kt = old_law.kt; pp.nu_n = old_law.nu_n; pp.nu_t = old_law.nu_t; pp.mu = old_law.mu;
  const auto p = hd::LinearLaw::make(pp);
  int slid = 0, stuck = 0;
  for (int k = 0; k < 20000; ++k) {
    double nx = u(gen), ny = u(gen), nz = u(gen);
    const double len = std::sqrt(nx * nx + ny * ny + nz * nz);
    nx /= len; ny /= len; nz /= len;
    const bool wall = k % 4 == 0;
    const double ri = 0.01 * (0.5 + pos(gen)), rj = wall ? 0.0 : 0.01 * (0.5 + pos(gen));
    const double overlap = 1e-4 * ri * pos(gen), m_eff = 0.1 * (0.1 + pos(gen)), dt = 1e-6;
    double vi[3], wi[3], vj[3] = {0, 0, 0}, wj[3] = {0, 0, 0}, s[3];
    for (int a = 0; a < 3; ++a) {
      vi[a] = u(gen); wi[a] = 100.0 * u(gen);
      if (!wall) { vj[a] = u(gen); wj[a] = 100.0 * u(gen); }
      s[a] = (k % 3 == 0 ? 1e-3 : 1e-7) * ri * u(gen);  // large springs slide, small ones stick
    }
    double old_s[3] = {s[0], s[1], s[2]}, new_s[3] = {s[0], s[1], s[2]};
    const hd::ContactOutput a = legacy::evaluate_contact(old_law, m_eff, dt, nx, ny, nz, overlap, ri, rj, vi[0], vi[1],
                                                     vi[2], wi[0], wi[1], wi[2], vj[0], vj[1], vj[2], wj[0], wj[1],
                                                     wj[2], old_s[0], old_s[1], old_s[2]);
    hd::ContactInput c{nx, ny, nz, overlap, ri, rj, 0.0, m_eff, vi[0] - vj[0], vi[1] - vj[1], vi[2] - vj[2],
                       wi[0], wi[1], wi[2], wj[0], wj[1], wj[2], dt};
    c.r_eff = wall ? hd::wall_r_eff(ri, 0.0) : hd::pair_r_eff(ri, rj);
    const hd::ContactOutput b = hd::LinearLaw::evaluate(p, c, new_s);
    const double got[] = {b.fx, b.fy, b.fz, b.tix, b.tiy, b.tiz, b.tjx, b.tjy, b.tjz, new_s[0], new_s[1], new_s[2]};
    const double want[] = {a.fx, a.fy, a.fz, a.tix, a.tiy, a.tiz, a.tjx, a.tjy, a.tjz, old_s[0], old_s[1], old_s[2]};
    for (int q = 0; q < 12; ++q) ASSERT_TRUE(same_bits(got[q], want[q])) << "contact " << k << " value " << q;
    // Sliding contacts sit on the Coulomb cone |F_t| = mu F_n.
    const double fn = a.fx * nx + a.fy * ny + a.fz * nz;
    const double tx = a.fx - fn * nx, ty = a.fy - fn * ny, tz = a.fz - fn * nz;
    (std::fabs(std::sqrt(tx * tx + ty * ty + tz * tz) - old_law.mu * fn) < 1e-9 * fn ? slid : stuck)++;
    // Energy and the exact-sum reference force are today's formulas too.
    ASSERT_TRUE(same_bits(hd::LinearLaw::elastic_energy(p, overlap, c.r_eff, new_s),
                          0.5 * old_law.kn * overlap * overlap +
                              0.5 * old_law.kt * (new_s[0] * new_s[0] + new_s[1] * new_s[1] + new_s[2] * new_s[2])));
  }
  EXPECT_GT(slid, 1000);
  EXPECT_GT(stuck, 1000);
  EXPECT_TRUE(same_bits(hd::LinearLaw::reference_force(p, 0.02), old_law.kn * 0.02));
  static_assert(hd::LinearLaw::kHistory == 3 && hd::HertzMindlinRolling::kHistory == 3);
}

namespace {

// A sphere rolling on the plane z = 0 under gravity, integrated with the model (grain-wall contact:
// R* = r, m* = m). Returns the speed v_x at the given times.
template <class Model>
std::vector<double> roll(const typename Model::Params& p, double r, double m, double v0, double dt,
                         const std::vector<double>& times, double& spin_after) {
  const double g = 9.81, inertia = 0.4 * m * r * r;
  double x = 0, z = r, vx = v0, vz = 0, wy = v0 / r;  // rolling: contact point at rest
  // Start at the static overlap (found by bisection on the elastic force).
  double lo = 0, hi = 0.1 * r;
  for (int k = 0; k < 200; ++k) {
    const double mid = 0.5 * (lo + hi);
    hd::ContactInput c{};
    c.nz = 1; c.overlap = mid; c.ri = r; c.r_eff = r; c.m_eff = m; c.dt = dt;
    double h[3] = {};
    (Model::evaluate(p, c, h).fz > m * g ? hi : lo) = mid;
  }
  z = r - 0.5 * (lo + hi);
  double h[3] = {};
  double fx = 0, fz = m * g, ty = 0;
  std::vector<double> speeds;
  std::size_t next = 0;
  const long steps = static_cast<long>(times.back() / dt) + 2;
  for (long s = 1; s <= steps && next < times.size(); ++s) {
    vx += 0.5 * dt * fx / m; vz += 0.5 * dt * (fz / m - g); wy += 0.5 * dt * ty / inertia;
    x += dt * vx; z += dt * vz;
    fx = 0; fz = 0; ty = 0;
    if (z < r) {
      hd::ContactInput c{};
      c.nz = 1; c.overlap = r - z; c.ri = r; c.rj = 0; c.r_eff = hd::wall_r_eff(r, 0.0); c.m_eff = m;
      c.dvx = vx; c.dvz = vz; c.wiy = wy; c.dt = dt;
      const hd::ContactOutput o = Model::evaluate(p, c, h);
      fx = o.fx; fz = o.fz; ty = o.tiy;
    }
    vx += 0.5 * dt * fx / m; vz += 0.5 * dt * (fz / m - g); wy += 0.5 * dt * ty / inertia;
    if (static_cast<double>(s) * dt >= times[next]) { speeds.push_back(vx); ++next; }
  }
  spin_after = wy;
  return speeds;
}

}  // namespace

// Constant-torque rolling resistance M = mu_r R* F_n on a sphere rolling on a plane (no slip):
// I dw/dt = -r F_t - M and m dv/dt = F_t with v = w r give dv/dt = -5/7 mu_r g, whatever the law;
// the sphere stops at t = 7 v0 / (5 mu_r g) and stays stopped.
TEST(ContactModels, ConstantTorqueRollingDeceleratesARollingSphereAtFiveSeventhsMuRG) {
  const double mu_r = 0.05, v0 = 0.05, g = 9.81;
  const double stop = 7.0 * v0 / (5.0 * mu_r * g);
  const std::vector<double> times = {0.2 * stop, 0.8 * stop, 1.5 * stop};
  hd::PairProperties lin;
  lin.kn = 1e5; lin.kt = 2e5 / 7; lin.nu_n = 2e3; lin.nu_t = 2e3 / 3; lin.mu = 0.5; lin.mu_roll = mu_r;
  hd::PairProperties hz = hertz_pair(0.5);
  hz.mu_roll = mu_r;
  for (int law = 0; law < 2; ++law) {
    double spin = 0;
    const std::vector<double> v =
        law == 0 ? roll<hd::LinearRollingLaw>(hd::LinearRollingLaw::make(lin), kR, kM, v0, 2e-6, times, spin)
                 : roll<hd::HertzMindlinRolling>(hd::HertzMindlinRolling::make(hz), kR, kM, v0, 2e-6, times, spin);
    ASSERT_EQ(v.size(), 3u);
    const double rate = (v[0] - v[1]) / (times[1] - times[0]);
    EXPECT_NEAR(rate, 5.0 / 7.0 * mu_r * g, 0.01 * 5.0 / 7.0 * mu_r * g) << (law == 0 ? "linear" : "hertz");
    EXPECT_NEAR(v[0], v0 - 5.0 / 7.0 * mu_r * g * times[0], 0.01 * v0);
    EXPECT_LT(std::fabs(v[2]), 1e-3 * v0) << "still moving after the stop";
    EXPECT_LT(std::fabs(spin * kR), 1e-3 * v0);
  }
  // Without rolling resistance the same sphere keeps rolling.
  double spin = 0;
  lin.mu_roll = 0;
  const std::vector<double> free =
      roll<hd::LinearLaw>(hd::LinearLaw::make(lin), kR, kM, v0, 2e-6, times, spin);
  EXPECT_NEAR(free[2], v0, 1e-3 * v0);
}

TEST(ContactModels, RollingTorqueOpposesRelativeRollingOnBothGrains) {
  hd::PairProperties pp;
  pp.mu_roll = 0.1;
  pp.mu = 0.0;  // no tangential force: the torques are the rolling torques alone
  const auto p = hd::LinearRollingLaw::make(pp);
  hd::ContactInput c{};
  c.nx = 1; c.overlap = 1e-5; c.ri = c.rj = 0.01; c.r_eff = 0.005; c.m_eff = 0.1; c.dt = 1e-6;
  c.wiy = 3.0; c.wjy = -1.0; c.wix = 7.0;  // wix is twisting about n: not resisted
  double h[3] = {};
  const hd::ContactOutput o = hd::LinearRollingLaw::evaluate(p, c, h);
  const double fn = pp.kn * c.overlap;  // elastic part; the approach speed is zero
  EXPECT_NEAR(o.tiy, -0.1 * 0.005 * fn, 1e-15);
  EXPECT_NEAR(o.tjy, 0.1 * 0.005 * fn, 1e-15);
  EXPECT_EQ(o.tix, 0.0);
  EXPECT_EQ(o.tjx, 0.0);
  c.wiy = c.wjy = 0.0;
  const hd::ContactOutput still = hd::LinearRollingLaw::evaluate(p, c, h);
  EXPECT_EQ(still.tiy, 0.0);  // no rolling, no torque (no division by zero)
}

TEST(ContactModels, HertzEnergyIsThePotentialOfTheForce) {
  const auto p = hd::HertzMindlin::make(hertz_pair(0.9));
  const double r_eff = 1e-3;
  for (const double d : {1e-7, 1e-6, 1e-5}) {
    const double step = 1e-4 * d;
    const double dE = (hd::HertzNormal::energy(p.normal, d + step, r_eff) -
                       hd::HertzNormal::energy(p.normal, d - step, r_eff)) / (2 * step);
    const double f = hd::HertzNormal::elastic(p.normal, d, r_eff).force;
    EXPECT_NEAR(dE, f, 1e-6 * f);
    const double k = hd::HertzNormal::elastic(p.normal, d, r_eff).stiffness;
    const double dF = (hd::HertzNormal::elastic(p.normal, d + step, r_eff).force -
                       hd::HertzNormal::elastic(p.normal, d - step, r_eff).force) / (2 * step);
    EXPECT_NEAR(dF, k, 1e-6 * k);
  }
  EXPECT_DOUBLE_EQ(hd::HertzMindlin::reference_force(p, 0.01), 4.0 / 3.0 * p.normal.e_star * 1e-4);
}

TEST(ContactModels, MindlinStiffnessAndSlidingCap) {
  const auto p = hd::HertzMindlin::make(hertz_pair(0.9));
  hd::ContactInput c{};
  c.nz = 1; c.overlap = 1e-6; c.ri = kR; c.r_eff = kR; c.m_eff = kM; c.dt = 1e-7;
  const double kt = 8.0 * p.tangential.g_star * std::sqrt(kR * 1e-6);
  double h[3] = {1e-9, 0, 0};  // a small spring sticks: F_t = -S_t s
  hd::ContactOutput o = hd::HertzMindlin::evaluate(p, c, h);
  EXPECT_NEAR(o.fx, -kt * 1e-9, 1e-12 * kt * 1e-9);
  double big[3] = {1e-3, 0, 0};  // a long one slides: |F_t| = mu F_n
  o = hd::HertzMindlin::evaluate(p, c, big);
  EXPECT_NEAR(o.fx, -0.5 * o.fz, 1e-12 * o.fz);
  EXPECT_NEAR(big[0], 0.5 * o.fz / kt, 1e-12 * big[0]);
}

TEST(Materials, MixingRules) {
  hd::Material a = glass(0.9), b = glass(0.6);
  b.name = "steel"; b.youngs_modulus = 2e11; b.poisson_ratio = 0.3; b.friction = 0.2; b.rolling_friction = 0.01;
  a.rolling_friction = 0.04;
  const double E = a.youngs_modulus, nu = a.poisson_ratio;
  // Two grains of one material: E* = E / (2 (1 - nu^2)), G* = E / (4 (2 - nu)(1 + nu)).
  EXPECT_DOUBLE_EQ(hd::effective_youngs_modulus(a, a), E / (2.0 * (1.0 - nu * nu)));
  EXPECT_DOUBLE_EQ(hd::effective_shear_modulus(a, a), E / (4.0 * (2.0 - nu) * (1.0 + nu)));
  // Against a body 4000x stiffer, nearly the soft one's plane-strain modulus E / (1 - nu^2).
  EXPECT_NEAR(hd::effective_youngs_modulus(a, b), E / (1.0 - nu * nu), 1e-3 * E);
  hd::MaterialTable t;
  t.materials = {a, b};
  const hd::PairProperties ab = t.mix(0, 1), ba = t.mix(1, 0);
  EXPECT_EQ(ab.e_star, ba.e_star);
  EXPECT_EQ(ab.g_star, ba.g_star);
  EXPECT_DOUBLE_EQ(ab.mu, std::sqrt(0.5 * 0.2));
  EXPECT_DOUBLE_EQ(ab.mu_roll, std::sqrt(0.04 * 0.01));
  EXPECT_DOUBLE_EQ(ab.restitution, std::sqrt(0.9 * 0.6));
  EXPECT_DOUBLE_EQ(t.mix(0, 0).restitution, 0.9);
  t.pairs.push_back({"steel", "glass", 0.3, std::nullopt, 0.7});
  EXPECT_DOUBLE_EQ(t.mix(0, 1).mu, 0.3);
  EXPECT_DOUBLE_EQ(t.mix(1, 0).restitution, 0.7);
  EXPECT_DOUBLE_EQ(t.mix(0, 1).mu_roll, std::sqrt(0.04 * 0.01));  // not overridden
  // R*: equal grains r/2; a plane r; the inside of a cylinder of radius R: 1/R* = 1/r - 1/R.
  EXPECT_DOUBLE_EQ(hd::pair_r_eff(0.01, 0.01), 0.005);
  EXPECT_DOUBLE_EQ(hd::wall_r_eff(0.01, 0.0), 0.01);
  EXPECT_DOUBLE_EQ(hd::wall_r_eff(0.01, 1.0 / 0.05), 1.0 / (100.0 - 20.0));
  EXPECT_DOUBLE_EQ(hd::pair_m_eff(2.0, 2.0), 1.0);
}

namespace {

std::string tiny_deck() { return example_deck_text("tiny.toml"); }

// tiny.toml with its [contact] table replaced.
std::string with_contact(const std::string& contact, const std::string& tables = "") {
  std::string d = tiny_deck();
  const std::size_t a = d.find("[contact]"), b = d.find("[silo]");
  return d.substr(0, a) + "[contact]\n" + contact + "\n" + d.substr(b) + "\n" + tables;
}

const std::string kMaterials = R"(
[[material]]
name = "bead"
youngs_modulus = 1e7
poisson_ratio = 0.3
density = 7520.0
friction = 0.5
restitution = 0.9

[[material]]
name = "wall"
youngs_modulus = 2e11
poisson_ratio = 0.3
friction = 0.3
restitution = 0.8
rolling_friction = 0.0

[[material_pair]]
materials = ["wall", "bead"]
restitution = 0.85
)";

std::string config_error(const std::string& deck) {
  try {
    hd::parse_silo_config(hourglass::ConfigFile::parse(deck, "deck.toml"));
  } catch (const hourglass::ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(ContactConfig, HertzMindlinDeckMixesMaterialsAndBoundsDt) {
  const std::string deck = with_contact(
      "model = \"hertz_mindlin\"\nparticle_material = \"bead\"\nwall_material = \"wall\"\nimpact_velocity = 2.0",
      kMaterials);
  const hd::SiloConfig c = hd::parse_silo_config(hourglass::ConfigFile::parse(deck, "deck.toml"));
  EXPECT_EQ(c.contact_model.normal, hd::NormalModel::hertz_mindlin);
  EXPECT_EQ(c.contact_model.rolling, hd::RollingModel::none);
  EXPECT_DOUBLE_EQ(c.particle.e_star, 1e7 / (2 * (1 - 0.09)));
  EXPECT_DOUBLE_EQ(c.particle.restitution, 0.9);
  EXPECT_DOUBLE_EQ(c.wall.restitution, 0.85);
  EXPECT_DOUBLE_EQ(c.wall.mu, std::sqrt(0.5 * 0.3));
  const hd::CollisionFigures pair = hd::pair_collision(c, c.radius);
  const double tc = hertz_contact_time(c.particle.e_star, 0.5 * c.radius, 0.5 * c.particle_mass(), 2.0);
  EXPECT_GT(pair.contact_time, tc);  // damped: a little longer than the elastic closed form
  EXPECT_LT(pair.contact_time, 1.03 * tc);
  EXPECT_NEAR(pair.restitution, 0.9, 1e-4);
  const std::string line = hd::contact_summary(c);
  EXPECT_NE(line.find("Hertz-Mindlin"), std::string::npos) << line;
  EXPECT_NE(line.find("e = 0.9000"), std::string::npos) << line;
  EXPECT_NE(line.find("wall t_c"), std::string::npos) << line;
  // dt beyond t_c/10 is refused with the bound.
  std::string slow = deck;
  slow.replace(slow.find("\ndt = 6e-5") + 1, 9, "dt = 1e-3");
  EXPECT_NE(config_error(slow).find("Hertz pair contact time"), std::string::npos) << config_error(slow);
}

TEST(ContactConfig, KeysOfOneModelAreRefusedWithTheOther) {
  EXPECT_NE(config_error(with_contact("model = \"hertz_mindlin\"\nkn = 1e6", kMaterials)).find("linear law"),
            std::string::npos);
  EXPECT_NE(config_error(with_contact("kn = 1e6", kMaterials)).find("hertz_mindlin"), std::string::npos);
  EXPECT_NE(config_error(with_contact("model = \"hertz_mindlin\"")).find("[[material]]"), std::string::npos);
  EXPECT_NE(config_error(with_contact("model = \"hertz_mindlin\"", kMaterials)).find("particle_material"),
            std::string::npos);  // two materials: say which the grains are
  EXPECT_NE(config_error(with_contact("model = \"hertz_mindlin\"\nparticle_material = \"sand\"", kMaterials))
                .find("sand"), std::string::npos);
  EXPECT_NE(config_error(with_contact("model = \"hertz\"")).find("contact.model"), std::string::npos);
  std::string dense = kMaterials;
  dense.replace(dense.find("density = 7520.0"), 16, "density = 2500.0");
  EXPECT_NE(config_error(with_contact("model = \"hertz_mindlin\"\nparticle_material = \"bead\"", dense))
                .find("one density"), std::string::npos);
  std::string twice = kMaterials + "\n[[material_pair]]\nmaterials = [\"bead\", \"wall\"]\nfriction = 0.1\n";
  EXPECT_NE(config_error(with_contact("model = \"hertz_mindlin\"\nparticle_material = \"bead\"", twice))
                .find("given twice"), std::string::npos);
  // Rolling on the linear law needs its coefficient.
  EXPECT_NE(config_error(with_contact("kn = 1e6\nrolling = \"constant_torque\"")).find("rolling_friction"),
            std::string::npos);
}

TEST(ContactConfig, LinearDeckKeepsItsEffectiveConfigAndRollingIsRead) {
  const hd::SiloConfig plain = hd::parse_silo_config(hourglass::ConfigFile::parse(tiny_deck(), "tiny.toml"));
  EXPECT_EQ(plain.contact_model.normal, hd::NormalModel::linear);
  EXPECT_EQ(plain.effective.count("contact.model"), 0u);  // checkpoints of earlier runs resume
  EXPECT_EQ(plain.effective.count("contact.rolling"), 0u);
  EXPECT_EQ(plain.particle.kn, 1e6);
  EXPECT_EQ(plain.wall.mu, 0.5);
  const hd::SiloConfig rolls = hd::parse_silo_config(hourglass::ConfigFile::parse(
      with_contact("kn = 1e6\nnu_n = 100.0\nrolling = \"constant_torque\"\nrolling_friction = 0.02"), "deck.toml"));
  EXPECT_EQ(rolls.contact_model.rolling, hd::RollingModel::constant_torque);
  EXPECT_EQ(rolls.particle.mu_roll, 0.02);
  EXPECT_EQ(rolls.wall.mu_roll, 0.02);
  EXPECT_NE(hd::contact_summary(rolls).find("mu_r = 0.02"), std::string::npos);
}

// The linear law from the moduli (LIGGGHTS `hooke`): kn is the closed form for an r_p pair and for an
// r_p grain on a wall. An elastic head-on collision at the impact speed v reaches the Hertz
// collision's largest overlap and lasts pi sqrt(m*/kn) = pi / (2 I) = 1.0674 times the Hertz contact
// time (I = (2/5) B(2/5, 1/2): the linear spring is stiffer at small overlaps, softer at large
// ones); with e = 0.9 it parts at e within 1 % and lasts as long within 1 %.
TEST(ContactConfig, LinearLawFromTheModuliIsLiggghtsHooke) {
  auto deck = [](double e) {
    return with_contact("youngs_modulus = 1e7\npoisson_ratio = 0.3\nwall_youngs_modulus = 2e11\n"
                        "wall_poisson_ratio = 0.25\nimpact_velocity = 2.0\nrestitution = " + std::to_string(e));
  };
  const double E = 1e7, nu = 0.3, v = 2.0;
  for (const double e : {1.0, 0.9}) {
    const hd::SiloConfig c = hd::parse_silo_config(hourglass::ConfigFile::parse(deck(e), "deck.toml"));
    EXPECT_EQ(c.contact_model.normal, hd::NormalModel::linear);
    const double r = c.radius, m = c.mass_of(r);
    // The closed form, written out: kn = 16/15 sqrt(R*) E* (15 m* v^2 / (16 sqrt(R*) E*))^(1/5).
    auto hooke = [&](double e_star, double r_eff, double m_eff) {
      return 16.0 / 15.0 * std::sqrt(r_eff) * e_star *
             std::pow(15.0 * m_eff * v * v / (16.0 * std::sqrt(r_eff) * e_star), 0.2);
    };
    const double e_pair = E / (2.0 * (1.0 - nu * nu));
    const double e_wall = 1.0 / ((1.0 - nu * nu) / E + (1.0 - 0.25 * 0.25) / 2e11);
    const double kn = hooke(e_pair, 0.5 * r, 0.5 * m), kn_wall = hooke(e_wall, r, m);
    EXPECT_NEAR(c.particle.kn, kn, 1e-12 * kn);
    EXPECT_NEAR(c.wall.kn, kn_wall, 1e-12 * kn_wall);
    EXPECT_EQ(c.particle.kt, c.particle.kn);  // LIGGGHTS hooke: kt = kn
    EXPECT_EQ(c.particle.nu_t, c.particle.nu_n);
    // The damping gives e for the pair and for the wall (each its own m*), in closed form.
    EXPECT_NEAR(hd::pair_collision(c, r).restitution, e, 1e-9);
    EXPECT_NEAR(hd::wall_collision(c).restitution, e, 1e-9);
    const std::string line = hd::contact_summary(c);
    EXPECT_NE(line.find("linear from the moduli at an impact speed of 2 m/s"), std::string::npos) << line;
    EXPECT_NE(line.find(fmt::format("e = {:.4f}", e)), std::string::npos) << line;
    EXPECT_NE(line.find("bound t_c/10"), std::string::npos) << line;

    const double t_hertz = hertz_contact_time(e_pair, 0.5 * r, 0.5 * m, v);
    const double t_linear = M_PI * std::sqrt(0.5 * m / kn);
    const double integral = 0.4 * std::tgamma(0.4) * std::tgamma(0.5) / std::tgamma(0.9);
    EXPECT_NEAR(t_linear / t_hertz, M_PI / (2.0 * integral), 1e-12);
    const Collision col = collide<hd::LinearLaw>(hd::LinearLaw::make(c.particle), r, m, v, t_linear / 5000.0);
    std::cout << "linear from the moduli, e = " << e << ": t_c / Hertz t_c " << col.contact_time / t_hertz
              << ", restitution " << col.restitution << ", largest overlap / Hertz " << col.max_overlap /
              hertz_max_overlap(e_pair, 0.5 * r, 0.5 * m, v) << "\n";
    if (e == 1.0) {
      EXPECT_NEAR(col.max_overlap, hertz_max_overlap(e_pair, 0.5 * r, 0.5 * m, v),
                  1e-3 * hertz_max_overlap(e_pair, 0.5 * r, 0.5 * m, v));
      EXPECT_NEAR(col.contact_time, t_linear, 1e-3 * t_linear);
      EXPECT_NEAR(col.restitution, 1.0, 1e-4);
    } else {
      EXPECT_NEAR(col.restitution, e, 0.01 * e);
      EXPECT_NEAR(col.contact_time, t_linear, 0.01 * t_linear);
    }
  }
  // What the moduli exclude, and what they need.
  EXPECT_EQ(config_error(deck(0.9)), "");
  EXPECT_NE(config_error(with_contact("youngs_modulus = 1e7\npoisson_ratio = 0.3\nimpact_velocity = 2.0\n"
                                      "restitution = 0.9\nkn = 1e6")).find("give one or the other"), std::string::npos);
  EXPECT_NE(config_error(with_contact("youngs_modulus = 1e7\npoisson_ratio = 0.3\nrestitution = 0.9"))
                .find("contact.impact_velocity"), std::string::npos);
  EXPECT_NE(config_error(with_contact("youngs_modulus = 1e7\npoisson_ratio = 0.3\nimpact_velocity = 2.0"))
                .find("contact.restitution"), std::string::npos);
  EXPECT_NE(config_error(with_contact("kn = 1e6\nimpact_velocity = 2.0")).find("contact.youngs_modulus"),
            std::string::npos);
}

// ---- Through the engine: the pair kernel and the wall loop run the chosen model. ----

namespace {

hd::EngineSettings model_settings(hd::ContactChoice model, const hd::PairProperties& pair,
                                  const hd::PairProperties& wall, double dt) {
  hd::EngineSettings s;
  s.model = model;
  s.particle = pair;
  s.wall = wall;
  s.dt = dt;
  s.gravity[2] = 0.0;
  s.skin = 0.1 * kR;
  for (int k = 0; k < 3; ++k) { s.domain_lo[k] = -0.05; s.domain_hi[k] = 0.05; }
  return s;
}

const hd::ContactChoice kHertz{hd::NormalModel::hertz_mindlin, hd::RollingModel::none};

}  // namespace

// Two grains through the engine: the Hertz contact time, the restitution and the conservation of
// kinetic + elastic energy (Engine::elastic_energy from the model), on 1 and 2 threads.
TEST(EngineContactModels, HertzPairCollisionMatchesTheClosedForm) {
  for (const double e_in : {1.0, 0.9}) {
    for (const int threads : {1, 2}) {
      const hd::PairProperties pp = hertz_pair(e_in);
      const double v = 1.0;  // relative speed
      const double tc = hertz_contact_time(pp.e_star, 0.5 * kR, 0.5 * kM, v);
      const double dt = tc / 2000.0;
      hd::Engine e(model_settings(kHertz, pp, pp, dt));
      e.set_threads(threads);
      e.particles.add(0, -kR - 1e-7, 0, 0, kR, kM);
      e.particles.add(1, kR + 1e-7, 0, 0, kR, kM);
      e.particles.vx(0) = 0.5 * v;
      e.particles.vx(1) = -0.5 * v;
      const double e0 = e.translational_energy();
      double worst = 0.0;
      std::int64_t in_contact = 0;
      for (int s = 0; s < 3000; ++s) {
        e.run(1);
        if (e.particles.x(1) - e.particles.x(0) < 2.0 * kR) ++in_contact;
        const double energy = e.translational_energy() + e.rotational_energy() + e.elastic_energy();
        worst = std::max(worst, std::fabs(energy - e0) / e0);
      }
      const double restitution = (e.particles.vx(1) - e.particles.vx(0)) / v;
      std::cout << "engine Hertz pair, e = " << e_in << ", " << threads << " threads: t_c / closed form "
                << static_cast<double>(in_contact) * dt / tc << ", restitution " << restitution
                << ", energy drift " << worst << "\n";
      if (e_in == 1.0) {
        EXPECT_NEAR(static_cast<double>(in_contact) * dt, tc, 0.01 * tc) << threads << " threads";
        EXPECT_LT(worst, 1e-3) << threads << " threads";
        EXPECT_NEAR(restitution, 1.0, 1e-3);
      } else {
        EXPECT_NEAR(restitution, e_in, 0.01 * e_in) << threads << " threads";
        EXPECT_GE(restitution, e_in - 1e-4);
      }
      EXPECT_NEAR(e.particles.vx(0) + e.particles.vx(1), 0.0, 1e-12);
    }
  }
}

// A grain against a plane and against the inside of a cylinder of radius 5 r: the wall loop uses
// R* = r and 1/R* = 1/r - 1/R, and the contact times follow the closed form with each.
TEST(EngineContactModels, HertzWallCollisionsUseTheWallCurvature) {
  const hd::PairProperties pp = hertz_pair(1.0);
  const double v = 1.0;
  for (const bool cylinder : {false, true}) {
    const double R = 5.0 * kR;
    const double r_eff = cylinder ? hd::wall_r_eff(kR, 1.0 / R) : kR;
    const double tc = hertz_contact_time(pp.e_star, r_eff, kM, v);
    const double dt = tc / 2000.0;
    hd::Engine e(model_settings(kHertz, pp, pp, dt));
    hd::Wall w;
    if (cylinder) {
      w.kind = hd::WallKind::cylinder;
      w.radius = R;
      w.lo[2] = -1.0; w.hi[2] = 1.0;
      e.particles.add(0, R - kR - 1e-7, 0, 0, kR, kM);
      e.particles.vx(0) = v;
    } else {
      w.kind = hd::WallKind::plane;
      e.particles.add(0, 0, 0, kR + 1e-7, kR, kM);
      e.particles.vz(0) = -v;
    }
    e.walls.push_back(w);
    std::int64_t in_contact = 0;
    for (int s = 0; s < 3000; ++s) {
      e.run(1);
      const double gap = cylinder ? R - kR - e.particles.x(0) : e.particles.z(0) - kR;
      if (gap < 0.0) ++in_contact;
    }
    std::cout << "engine Hertz wall (" << (cylinder ? "cylinder" : "plane") << "): t_c / closed form "
              << static_cast<double>(in_contact) * dt / tc << "\n";
    EXPECT_NEAR(static_cast<double>(in_contact) * dt, tc, 0.01 * tc) << (cylinder ? "cylinder" : "plane");
    EXPECT_NEAR(cylinder ? -e.particles.vx(0) : e.particles.vz(0), v, 1e-3 * v);
  }
  // The two differ by (5/4)^(1/5) - 1 = 4.6 %: a test that sees the curvature.
  EXPECT_GT(hertz_contact_time(pp.e_star, kR, kM, v) / hertz_contact_time(pp.e_star, hd::wall_r_eff(kR, 0.2 / kR), kM, v),
            1.04);
}

// A sphere rolling on a plane through the engine with constant-torque rolling resistance
// decelerates at 5/7 mu_r g and stops (see the model-alone test above).
TEST(EngineContactModels, RollingSphereOnAPlaneDeceleratesAtFiveSeventhsMuRG) {
  const double mu_r = 0.05, v0 = 0.05, g = 9.81;
  const double stop = 7.0 * v0 / (5.0 * mu_r * g);
  hd::PairProperties lin;
  lin.kn = 1e5; lin.kt = 2e5 / 7; lin.nu_n = 2e3; lin.nu_t = 2e3 / 3; lin.mu = 0.5; lin.mu_roll = mu_r;
  hd::PairProperties hz = hertz_pair(0.5);
  hz.mu_roll = mu_r;
  for (int law = 0; law < 2; ++law) {
    const hd::PairProperties& pp = law == 0 ? lin : hz;
    const hd::ContactChoice model{law == 0 ? hd::NormalModel::linear : hd::NormalModel::hertz_mindlin,
                                  hd::RollingModel::constant_torque};
    hd::EngineSettings s = model_settings(model, pp, pp, 2e-6);
    s.gravity[2] = -g;
    hd::Engine e(s);
    hd::Wall floor;
    floor.kind = hd::WallKind::plane;
    e.walls.push_back(floor);
    // At rest on the floor at the static overlap (bisection on the model's elastic force).
    double lo = 0, hi = 0.1 * kR;
    for (int k = 0; k < 200; ++k) {
      const double mid = 0.5 * (lo + hi);
      hd::ContactInput c{};
      c.nz = 1; c.overlap = mid; c.ri = kR; c.r_eff = kR; c.m_eff = kM; c.dt = s.dt;
      double h[3] = {};
      const double fz = law == 0 ? hd::LinearRollingLaw::evaluate(hd::LinearRollingLaw::make(pp), c, h).fz
                                 : hd::HertzMindlinRolling::evaluate(hd::HertzMindlinRolling::make(pp), c, h).fz;
      (fz > kM * g ? hi : lo) = mid;
    }
    e.particles.add(0, 0, 0, kR - 0.5 * (lo + hi), kR, kM);
    e.particles.vx(0) = v0;
    e.particles.wy(0) = v0 / kR;  // rolling without slip
    auto speed_at = [&](double t) {
      e.run(static_cast<std::int64_t>(std::lround((t - e.time()) / s.dt)));
      return e.particles.vx(0);
    };
    const double t0 = 0.2 * stop, t1 = 0.8 * stop;
    const double v_a = speed_at(t0), v_b = speed_at(t1);
    const double rate = (v_a - v_b) / (t1 - t0);
    std::cout << "engine rolling (" << (law == 0 ? "linear" : "hertz") << "): deceleration / (5/7 mu_r g) "
              << rate / (5.0 / 7.0 * mu_r * g) << "\n";
    EXPECT_NEAR(rate, 5.0 / 7.0 * mu_r * g, 0.01 * 5.0 / 7.0 * mu_r * g) << (law == 0 ? "linear" : "hertz");
    EXPECT_NEAR(v_a, v0 - 5.0 / 7.0 * mu_r * g * t0, 0.01 * v0);
    EXPECT_LT(std::fabs(speed_at(1.5 * stop)), 1e-3 * v0) << "still rolling after the stop";
  }
}

// The Hertz-Mindlin preset (examples/tiny_hertz.toml, with constant-torque rolling), shrunk to
// 700 grains: it fills, settles and discharges through the silo driver on 2 threads, watchdog on.
TEST(EngineContactModels, TinyHertzPresetDischarges) {
  std::ifstream in(std::string(HOURGLASS_SOURCE_DIR) + "/examples/tiny_hertz.toml");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string deck = ss.str();
  for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{
           {"count = 8800", "count = 700"}, {"radius = 0.375 ", "radius = 0.15625 "},
           {"height = 1.4 ", "height = 1.0 "}, {"radius = 0.09375 ", "radius = 0.078125 "},
           {"settle_min_time = 0.2 ", "settle_min_time = 0.12 "}, {"settle_max_time = 1.5 ", "settle_max_time = 0.12 "},
           {"discharge_time = 0.5 ", "discharge_time = 0.24 "}}) {
    const std::size_t at = deck.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    deck.replace(at, from.size(), to);
  }
  const hd::SiloConfig c = hd::parse_silo_config(hourglass::ConfigFile::parse(deck, "tiny_hertz.toml"));
  ASSERT_EQ(c.contact_model.normal, hd::NormalModel::hertz_mindlin);
  ASSERT_EQ(c.contact_model.rolling, hd::RollingModel::constant_torque);
  hd::SiloSimulation sim(c, 2);
  sim.initialize();
  ASSERT_TRUE(sim.run({}));
  EXPECT_GT(sim.discharged_count(), 20);
}

namespace {

// One pair evaluated as (i, j) and as (j, i): n, v_i - v_j and the spring negated, the spins and
// radii swapped.
template <class Model>
void expect_orientation_symmetry(const hd::PairProperties& pp, std::uint64_t seed) {
  std::mt19937_64 gen(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), pos(0.0, 1.0);
  const auto p = Model::make(pp);
  for (int k = 0; k < 20000; ++k) {
    double nx = u(gen), ny = u(gen), nz = u(gen);
    const double len = std::sqrt(nx * nx + ny * ny + nz * nz);
    nx /= len; ny /= len; nz /= len;
    const double ri = 0.01 * (0.5 + pos(gen)), rj = 0.01 * (0.5 + pos(gen));
    const double overlap = 1e-3 * ri * pos(gen), m_eff = 0.1 * (0.1 + pos(gen)), dt = 1e-6;
    double dv[3], wi[3], wj[3], s[3];
    for (int a = 0; a < 3; ++a) {
      dv[a] = u(gen); wi[a] = 100.0 * u(gen); wj[a] = 100.0 * u(gen);
      s[a] = (k % 3 == 0 ? 1e-3 : 1e-7) * ri * u(gen);
    }
    double s_ij[3] = {s[0], s[1], s[2]}, s_ji[3] = {-s[0], -s[1], -s[2]};
    const hd::ContactInput ij{nx, ny, nz, overlap, ri, rj, hd::pair_r_eff(ri, rj), m_eff, dv[0], dv[1], dv[2],
                              wi[0], wi[1], wi[2], wj[0], wj[1], wj[2], dt};
    const hd::ContactInput ji{-nx, -ny, -nz, overlap, rj, ri, hd::pair_r_eff(rj, ri), m_eff, -dv[0], -dv[1], -dv[2],
                              wj[0], wj[1], wj[2], wi[0], wi[1], wi[2], dt};
    const hd::ContactOutput a = Model::evaluate(p, ij, s_ij), b = Model::evaluate(p, ji, s_ji);
    const double got[] = {b.fx, b.fy, b.fz, b.tjx, b.tjy, b.tjz, b.tix, b.tiy, b.tiz, s_ji[0], s_ji[1], s_ji[2]};
    const double want[] = {-a.fx, -a.fy, -a.fz, a.tix, a.tiy, a.tiz, a.tjx, a.tjy, a.tjz, -s_ij[0], -s_ij[1], -s_ij[2]};
    // Values compared as numbers (== also takes +0 for -0: a zero's sign changes no later sum).
    for (int q = 0; q < 12; ++q) ASSERT_EQ(got[q], want[q]) << "contact " << k << " value " << q;
  }
}

}  // namespace

// A pair evaluated in either orientation gives exactly the negated force, the same torques and the
// negated spring: which grain is `i` (the lower index of a rank's list) cannot change the bits, so
// a pair across a domain boundary, evaluated by both ranks, gives both the same numbers, and the
// orientation flips of a list rebuild change nothing.
TEST(ContactModels, EitherOrientationOfAPairGivesTheSameBits) {
  hd::PairProperties linear;
  linear.mu_roll = 0.05;
  expect_orientation_symmetry<hd::LinearLaw>(linear, 3);
  expect_orientation_symmetry<hd::LinearRollingLaw>(linear, 4);
  hd::PairProperties hertz;
  hertz.e_star = 1e11; hertz.g_star = 4e10; hertz.restitution = 0.8; hertz.mu = 0.5; hertz.mu_roll = 0.05;
  expect_orientation_symmetry<hd::HertzMindlin>(hertz, 5);
  expect_orientation_symmetry<hd::HertzMindlinRolling>(hertz, 6);
}
