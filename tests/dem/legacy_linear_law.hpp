#pragma once
// The engine's linear law as it was before the contact-model interface (evaluate_contact with 23
// positional scalars), kept verbatim as the oracle of LinearLaw's bit-for-bit test
// (test_contact_models.cpp). Not used by the engine.
#include <cmath>

#include "hourglass/dem/contact/model.hpp"

namespace legacy {

using hourglass::dem::ContactOutput;

struct ContactParams {
  double kn = 1e8;        // normal stiffness [N/m]
  double kt = 2e8 / 7;    // tangential stiffness [N/m]
  double nu_n = 1e3;      // normal damping rate [1/s]: force -m_eff nu_n v_n
  double nu_t = 1e3 / 3;  // tangential damping rate [1/s]
  double mu = 0.5;        // Coulomb friction coefficient
};

// Linear spring normal force magnitude (positive = repulsive).
inline double normal_elastic(const ContactParams& p, double overlap) { return p.kn * overlap; }

// Linear dashpot; vn is the normal relative velocity (v_i - v_j) . n, negative when approaching.
inline double normal_damping(const ContactParams& p, double m_eff, double vn) { return -m_eff * p.nu_n * vn; }

// Magnitude of the total normal force, never attractive.
inline double normal_force(const ContactParams& p, double m_eff, double overlap, double vn) {
  const double f = normal_elastic(p, overlap) + normal_damping(p, m_eff, vn);
  return f > 0.0 ? f : 0.0;
}

// Cundall-Strack tangential spring with viscous damping and a Coulomb cap.
// Inputs: contact normal n (unit, from j to i), tangential relative velocity vt (at the contact
// point, component in the contact plane), normal force magnitude fn. Updates the spring s in place
// and writes the tangential force on i into ft.
inline void tangential_force(const ContactParams& p, double m_eff, double dt, double fn, double nx,
                             double ny, double nz, double vtx, double vty, double vtz, double& s0,
                             double& s1, double& s2, double& ftx, double& fty, double& ftz) {
  // Written without branches (selects only) so that a loop over contacts runs in SIMD lanes.
  // Keep the spring in the current contact plane: drop its normal part, keep its length.
  double sx = s0, sy = s1, sz = s2;
  const double s2_before = sx * sx + sy * sy + sz * sz;
  const double sn = sx * nx + sy * ny + sz * nz;
  sx -= sn * nx; sy -= sn * ny; sz -= sn * nz;
  const double s2_after = sx * sx + sy * sy + sz * sz;
  const double keep_length = s2_after > 0.0 ? std::sqrt(s2_before / (s2_after > 0.0 ? s2_after : 1.0)) : 1.0;
  sx = sx * keep_length + vtx * dt;
  sy = sy * keep_length + vty * dt;
  sz = sz * keep_length + vtz * dt;
  const double damp = m_eff * p.nu_t;
  const double tx = -p.kt * sx - damp * vtx;
  const double ty = -p.kt * sy - damp * vty;
  const double tz = -p.kt * sz - damp * vtz;
  const double ft2 = tx * tx + ty * ty + tz * tz;
  const double cap = p.mu * fn;
  // Sliding: the force sits on the Coulomb cone and the spring is set to what would give it.
  const bool slides = ft2 > cap * cap;
  const double to_cone = slides ? cap / std::sqrt(ft2 > 0.0 ? ft2 : 1.0) : 1.0;
  ftx = tx * to_cone; fty = ty * to_cone; ftz = tz * to_cone;
  const double inv_kt = p.kt > 0.0 ? 1.0 / p.kt : 0.0;
  s0 = slides ? -(ftx + damp * vtx) * inv_kt : sx;
  s1 = slides ? -(fty + damp * vty) * inv_kt : sy;
  s2 = slides ? -(ftz + damp * vtz) * inv_kt : sz;
}

// Full contact evaluation. n = (r_i - r_j)/|r_i - r_j| (for a wall: from the contact point to the
// centre of i), dist = |r_i - r_j|, ri, rj the radii (rj = 0 for a wall: the lever arm of the
// wall is zero), (v, w) velocities and angular velocities of both bodies (zero for a wall).
[[gnu::always_inline]] inline ContactOutput evaluate_contact(const ContactParams& p, double m_eff, double dt, double nx, double ny,
                                      double nz, double overlap, double ri, double rj, double vix, double viy,
                                      double viz, double wix, double wiy, double wiz, double vjx, double vjy,
                                      double vjz, double wjx, double wjy, double wjz, double& s0, double& s1,
                                      double& s2) {
  // Lever arms from the centres to the middle of the overlap region.
  const double ai = ri - 0.5 * overlap;
  const double aj = rj > 0.0 ? rj - 0.5 * overlap : 0.0;  // rj = 0: a wall
  // Velocity of i's surface minus j's surface at the contact point: c_i = -ai n, c_j = +aj n.
  // (Since the domain decomposition the spin terms are one sum, as in model.hpp: the same bits in
  // either orientation of a pair.)
  const double vrx = (vix - vjx) - (ai * (wiy * nz - wiz * ny) + aj * (wjy * nz - wjz * ny));
  const double vry = (viy - vjy) - (ai * (wiz * nx - wix * nz) + aj * (wjz * nx - wjx * nz));
  const double vrz = (viz - vjz) - (ai * (wix * ny - wiy * nx) + aj * (wjx * ny - wjy * nx));
  const double vn = vrx * nx + vry * ny + vrz * nz;
  const double fn = normal_force(p, m_eff, overlap, vn);
  const double vtx = vrx - vn * nx, vty = vry - vn * ny, vtz = vrz - vn * nz;
  double ftx, fty, ftz;
  tangential_force(p, m_eff, dt, fn, nx, ny, nz, vtx, vty, vtz, s0, s1, s2, ftx, fty, ftz);
  ContactOutput out;
  out.fx = fn * nx + ftx;
  out.fy = fn * ny + fty;
  out.fz = fn * nz + ftz;
  // torque_i = c_i x F = -ai n x ft ; torque_j = c_j x (-F) = -aj n x ft
  const double cx = ny * ftz - nz * fty, cy = nz * ftx - nx * ftz, cz = nx * fty - ny * ftx;
  out.tix = -ai * cx; out.tiy = -ai * cy; out.tiz = -ai * cz;
  out.tjx = -aj * cx; out.tjy = -aj * cy; out.tjz = -aj * cz;
  return out;
}

}  // namespace legacy
