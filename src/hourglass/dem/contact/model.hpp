#pragma once
// The contact-model interface. A model is composed at compile time from four pieces (normal,
// damping, tangential, rolling; dem/contact/{normal,damping,tangential,rolling}.hpp), each a small
// type with a POD `Params` filled from the pair's properties and a declared history width; the
// engine's loops are templates on the composed model, chosen once per run (models.hpp). Everything
// a contact evaluates is branch-free plain double arithmetic, always inlined, so that it runs in
// `#pragma omp simd` lanes and compiles for a device (HOURGLASS_HD).
#include <cmath>
#include <concepts>
#include <type_traits>

#include "hourglass/core/host_device.hpp"

namespace hourglass::dem {

// What one contact gives its model. n points from j to i (for a wall: from the contact point to
// the centre of i). r_eff is R* of the two surfaces: r_i r_j / (r_i + r_j) for a pair, and for a
// wall from its curvature (wall_r_eff). rj = 0 marks a wall: its lever arm is zero.
struct ContactInput {
  double nx, ny, nz;     // unit normal
  double overlap;        // [m], > 0
  double ri, rj;         // radii [m]
  double r_eff;          // R* [m]
  double m_eff;          // m* [kg]: m_i m_j / (m_i + m_j), or m_i for a wall
  double dvx, dvy, dvz;  // v_i - v_j [m/s]
  double wix, wiy, wiz;  // angular velocity of i [1/s]
  double wjx, wjy, wjz;  // angular velocity of j [1/s] (0 for a wall)
  double dt;             // [s]
};

// Result of one contact: force on i and torque on i; the partner gets -force and its own torque.
struct ContactOutput {
  double fx, fy, fz;     // force on i [N]
  double tix, tiy, tiz;  // torque on i [N m]
  double tjx, tjy, tjz;  // torque on j [N m] (unused for walls)
};

// The elastic part of the normal law at one overlap: the force (positive = repulsive) and the
// contact stiffness dF/d(overlap), which the restitution-based damping scales with.
struct NormalState {
  double force;      // [N]
  double stiffness;  // [N/m]
};

// A head-on collision of the law alone (no no-tension cut): contact time and normal restitution.
struct CollisionFigures {
  double contact_time;  // [s]
  double restitution;
};

// What a pair of surfaces brings to a contact (two grains, or a grain and the wall). Each piece
// reads its own fields in its `make`; the Hertz ones are mixed once per pair (materials.hpp).
struct PairProperties {
  double kn = 1e8;        // linear: normal stiffness [N/m]
  double kt = 2e8 / 7;    // linear: tangential stiffness [N/m]
  double nu_n = 1e3;      // linear: normal damping rate [1/s], force -m_eff nu_n v_n
  double nu_t = 1e3 / 3;  // linear: tangential damping rate [1/s]
  double mu = 0.5;        // Coulomb friction coefficient
  double mu_roll = 0;     // rolling friction coefficient (constant-torque rolling)
  double e_star = 0;      // Hertz-Mindlin: effective Young's modulus E* [Pa]
  double g_star = 0;      // Hertz-Mindlin: effective shear modulus G* [Pa]
  double restitution = 1; // Hertz-Mindlin: normal restitution e of the damping
};

// R* of a sphere of radius r against a wall whose surface has curvature `curvature` [1/m] at the
// contact: 0 for a plane, +1/R on the inside of a cylinder of radius R (concave: 1/R* = 1/r - 1/R).
HOURGLASS_HD inline double wall_r_eff(double r, double curvature) { return 1.0 / (1.0 / r - curvature); }

template <class P>
concept NormalPiece = std::is_trivially_copyable_v<typename P::Params> &&
    requires(const typename P::Params& p, const PairProperties& pp, double x) {
      { P::kHistory } -> std::convertible_to<int>;
      { P::make(pp) } -> std::same_as<typename P::Params>;
      { P::elastic(p, x, x) } -> std::same_as<NormalState>;  // (overlap, r_eff)
      { P::energy(p, x, x) } -> std::same_as<double>;        // (overlap, r_eff)
      { P::reference_force(p, x) } -> std::same_as<double>;  // (r_max)
    };

template <class P>
concept DampingPiece = std::is_trivially_copyable_v<typename P::Params> &&
    requires(const typename P::Params& p, const PairProperties& pp, const NormalState& s, double x) {
      { P::kHistory } -> std::convertible_to<int>;
      { P::make(pp) } -> std::same_as<typename P::Params>;
      { P::force(p, s, x, x) } -> std::same_as<double>;  // (state, m_eff, v_n): added to the elastic force
    };

template <class P>
concept TangentialPiece = std::is_trivially_copyable_v<typename P::Params> &&
    requires(const typename P::Params& p, const PairProperties& pp, const ContactInput& in, double x, double* h,
             const double* ch, double& out) {
      { P::kHistory } -> std::convertible_to<int>;
      { P::make(pp) } -> std::same_as<typename P::Params>;
      // (input, normal force, v_t, history, force on i)
      P::force(p, in, x, x, x, x, h, out, out, out);
      { P::energy(p, x, x, ch) } -> std::same_as<double>;  // (overlap, r_eff, history)
    };

template <class P>
concept RollingPiece = std::is_trivially_copyable_v<typename P::Params> &&
    requires(const typename P::Params& p, const PairProperties& pp, const ContactInput& in, const NormalState& s,
             double* h, double& out) {
      { P::kHistory } -> std::convertible_to<int>;
      { P::kTorque } -> std::convertible_to<bool>;  // false: the piece adds nothing (compiled out)
      { P::make(pp) } -> std::same_as<typename P::Params>;
      P::torque(p, in, s, h, out, out, out);  // torque on i; j gets its negative
    };

// What the engine needs of a contact model.
template <class M>
concept ContactLaw = std::is_trivially_copyable_v<typename M::Params> &&
    requires(const typename M::Params& p, const PairProperties& pp, const ContactInput& in, double* h,
             const double* ch, double x) {
      { M::kHistory } -> std::convertible_to<int>;
      { M::make(pp) } -> std::same_as<typename M::Params>;
      { M::evaluate(p, in, h) } -> std::same_as<ContactOutput>;
      { M::reference_force(p, x) } -> std::same_as<double>;       // (r_max): sets the exact-sum quantum
      { M::elastic_energy(p, x, x, ch) } -> std::same_as<double>;  // (overlap, r_eff, history)
      { M::collision(p, x, x, x) } -> std::same_as<CollisionFigures>;  // (m_eff, r_eff, v_impact)
    };

// The collision of a normal law and its damping, integrated (velocity Verlet, about 20000 steps
// per contact); for laws without a closed form.
template <NormalPiece Normal, DampingPiece Damping>
CollisionFigures integrate_collision(const typename Normal::Params& np, const typename Damping::Params& dp,
                                     double m_eff, double r_eff, double v_impact) {
  auto accel = [&](double x, double v) {
    if (!(x > 0.0)) return 0.0;
    const NormalState s = Normal::elastic(np, x, r_eff);
    return -(s.force + Damping::force(dp, s, m_eff, -v)) / m_eff;  // x = overlap, v = dx/dt
  };
  double dt = 1e-4 * r_eff / v_impact;  // a first guess, refined below
  for (int attempt = 0; attempt < 12; ++attempt) {
    double x = 0.0, v = v_impact, t = 0.0;
    long steps = 0;
    constexpr long kMaxSteps = 4'000'000;
    while (steps < kMaxSteps) {
      const double vh = v + 0.5 * dt * accel(x, v);
      const double x_new = x + dt * vh;
      const double v_new = vh + 0.5 * dt * accel(x_new, vh);
      ++steps;
      if (x_new <= 0.0 && steps > 1) {
        const double frac = x / (x - x_new);  // the crossing of x = 0 within the step
        t += frac * dt;
        v = v + frac * (v_new - v);
        break;
      }
      x = x_new; v = v_new; t += dt;
    }
    if (steps >= kMaxSteps) { dt *= 64.0; continue; }          // too fine to finish: coarser
    if (steps < 10000) { dt = t / 20000.0; continue; }          // too coarse: refine
    return {t, v >= 0.0 ? 0.0 : -v / v_impact};
  }
  return {INFINITY, 0.0};
}

// A normal law whose damping has a closed-form collision provides `closed_form_collision`.
template <class Normal, class Damping>
concept ClosedFormCollision = requires(const typename Normal::Params& np, const typename Damping::Params& dp, double x) {
  { Damping::closed_form_collision(np, dp, x) } -> std::same_as<CollisionFigures>;  // (m_eff)
};

// Cundall-Strack tangential spring s (history: s[0..2]) with viscous damping and a Coulomb cap, for a
// stiffness kt and damping coefficient damp [kg/s] set by the tangential piece. The spring is kept
// in the current contact plane (normal part dropped, length kept), advanced by v_t dt; a force
// beyond mu fn slides: it is put on the cone and the spring set to what would give it.
template <class History>
HOURGLASS_HD_INLINE void coulomb_spring(double kt, double damp, double cap, double dt, double nx, double ny,
                                        double nz, double vtx, double vty, double vtz, History s, double& ftx,
                                        double& fty, double& ftz) {
  double sx = s[0], sy = s[1], sz = s[2];
  const double s2_before = sx * sx + sy * sy + sz * sz;
  const double sn = sx * nx + sy * ny + sz * nz;
  sx -= sn * nx; sy -= sn * ny; sz -= sn * nz;
  const double s2_after = sx * sx + sy * sy + sz * sz;
  const double keep_length = s2_after > 0.0 ? std::sqrt(s2_before / (s2_after > 0.0 ? s2_after : 1.0)) : 1.0;
  sx = sx * keep_length + vtx * dt;
  sy = sy * keep_length + vty * dt;
  sz = sz * keep_length + vtz * dt;
  const double tx = -kt * sx - damp * vtx;
  const double ty = -kt * sy - damp * vty;
  const double tz = -kt * sz - damp * vtz;
  const double ft2 = tx * tx + ty * ty + tz * tz;
  const bool slides = ft2 > cap * cap;
  const double to_cone = slides ? cap / std::sqrt(ft2 > 0.0 ? ft2 : 1.0) : 1.0;
  ftx = tx * to_cone; fty = ty * to_cone; ftz = tz * to_cone;
  const double inv_kt = kt > 0.0 ? 1.0 / kt : 0.0;
  s[0] = slides ? -(ftx + damp * vtx) * inv_kt : sx;
  s[1] = slides ? -(fty + damp * vty) * inv_kt : sy;
  s[2] = slides ? -(ftz + damp * vtz) * inv_kt : sz;
}

// The composed model. History: the tangential piece's values first, then the rolling piece's.
template <NormalPiece Normal, DampingPiece Damping, TangentialPiece Tangential, RollingPiece Rolling>
struct ContactModel {
  static_assert(Normal::kHistory == 0 && Damping::kHistory == 0, "normal and damping pieces keep no history yet");
  struct Params {
    typename Normal::Params normal;
    typename Damping::Params damping;
    typename Tangential::Params tangential;
    typename Rolling::Params rolling;
  };
  static constexpr int kHistory = Tangential::kHistory + Rolling::kHistory;

  static Params make(const PairProperties& pp) {
    return {Normal::make(pp), Damping::make(pp), Tangential::make(pp), Rolling::make(pp)};
  }

  // `h`: the contact's history, anything with h[c] -> double& and h + n (a double*, or the pair
  // kernel's view of its per-lane arrays).
  template <class History>
  static HOURGLASS_HD_INLINE ContactOutput evaluate(const Params& p, const ContactInput& c, History h) {
    // Lever arms from the centres to the middle of the overlap region.
    const double ai = c.ri - 0.5 * c.overlap;
    const double aj = c.rj > 0.0 ? c.rj - 0.5 * c.overlap : 0.0;  // rj = 0: a wall
    const double nx = c.nx, ny = c.ny, nz = c.nz;
    // Velocity of i's surface minus j's surface at the contact point: c_i = -ai n, c_j = +aj n.
    // Written so that swapping i and j (n, dv and the spring negated) gives exactly the negated
    // result: the spin terms are one commutative sum. Then a pair gives the same bits in either
    // orientation, so on any rank count (domain/: a boundary pair is evaluated by both sides).
    const double vrx = c.dvx - (ai * (c.wiy * nz - c.wiz * ny) + aj * (c.wjy * nz - c.wjz * ny));
    const double vry = c.dvy - (ai * (c.wiz * nx - c.wix * nz) + aj * (c.wjz * nx - c.wjx * nz));
    const double vrz = c.dvz - (ai * (c.wix * ny - c.wiy * nx) + aj * (c.wjx * ny - c.wjy * nx));
    const double vn = vrx * nx + vry * ny + vrz * nz;
    const NormalState elastic = Normal::elastic(p.normal, c.overlap, c.r_eff);
    const double f = elastic.force + Damping::force(p.damping, elastic, c.m_eff, vn);
    const double fn = f > 0.0 ? f : 0.0;  // never attractive
    const double vtx = vrx - vn * nx, vty = vry - vn * ny, vtz = vrz - vn * nz;
    double ftx, fty, ftz;
    Tangential::force(p.tangential, c, fn, vtx, vty, vtz, h, ftx, fty, ftz);
    ContactOutput out;
    out.fx = fn * nx + ftx;
    out.fy = fn * ny + fty;
    out.fz = fn * nz + ftz;
    // torque_i = c_i x F = -ai n x ft ; torque_j = c_j x (-F) = -aj n x ft
    const double cx = ny * ftz - nz * fty, cy = nz * ftx - nx * ftz, cz = nx * fty - ny * ftx;
    out.tix = -ai * cx; out.tiy = -ai * cy; out.tiz = -ai * cz;
    out.tjx = -aj * cx; out.tjy = -aj * cy; out.tjz = -aj * cz;
    if constexpr (Rolling::kTorque) {
      double mx, my, mz;
      Rolling::torque(p.rolling, c, elastic, h + Tangential::kHistory, mx, my, mz);
      out.tix += mx; out.tiy += my; out.tiz += mz;
      out.tjx -= mx; out.tjy -= my; out.tjz -= mz;
    }
    return out;
  }

  // The force scale that sets the exact-sum quantum (a power of two below it, engine's set_quanta).
  static double reference_force(const Params& p, double r_max) { return Normal::reference_force(p.normal, r_max); }

  // Energy stored in one contact's springs [J].
  static double elastic_energy(const Params& p, double overlap, double r_eff, const double* h) {
    return Normal::energy(p.normal, overlap, r_eff) + Tangential::energy(p.tangential, overlap, r_eff, h);
  }

  static CollisionFigures collision(const Params& p, double m_eff, double r_eff, double v_impact) {
    if constexpr (ClosedFormCollision<Normal, Damping>) {
      (void)r_eff; (void)v_impact;
      return Damping::closed_form_collision(p.normal, p.damping, m_eff);
    } else {
      return integrate_collision<Normal, Damping>(p.normal, p.damping, m_eff, r_eff, v_impact);
    }
  }
};

}  // namespace hourglass::dem
