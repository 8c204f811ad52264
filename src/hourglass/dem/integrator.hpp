#pragma once
// Velocity Verlet for translation and rotation, one grain at a time: the first half kick and the
// drift before the force evaluation, the second half kick after it. The sweep (engine_step.cpp)
// interleaves these with the contacts, chunk by chunk; the kick also tells what the grain's next
// drift will do, for the neighbour list's rebuild decision. Ghosts are never integrated.
#include <algorithm>
#include <cstdint>

#include "hourglass/core/host_device.hpp"
#include "hourglass/dem/particles.hpp"

namespace hourglass::dem {

// What a sweep's kicks tell of its grains' next drift: the largest squared displacement from the
// neighbour list's reference positions after it [m^2], and the largest squared velocity of it
// [m^2/s^2] (on several threads only).
struct NextDrift {
  double disp2 = 0.0, speed2 = 0.0;
};

// Half a time step h of the grain's force (and gravity) and torque on its velocities.
HOURGLASS_HD inline void half_kick(GrainMotion& m, GrainSpin& w, const GrainLoad& l, double h, const double (&g)[3]) {
  m.vx += h * (l.fx * l.inv_mass + g[0]);
  m.vy += h * (l.fy * l.inv_mass + g[1]);
  m.vz += h * (l.fz * l.inv_mass + g[2]);
  w.wx += h * l.tx * l.inv_inertia;
  w.wy += h * l.ty * l.inv_inertia;
  w.wz += h * l.tz * l.inv_inertia;
}

HOURGLASS_HD inline void clear_load(GrainLoad& l) { l.fx = l.fy = l.fz = l.tx = l.ty = l.tz = 0.0; }

// First half kick and drift of one grain; its force and torque are then cleared for the sweep to
// accumulate the new ones.
HOURGLASS_HD inline void drift_grain(GrainMotion& m, GrainSpin& w, GrainLoad& l, double h, double dt, const double (&g)[3]) {
  half_kick(m, w, l, h, g);
  m.x += dt * m.vx;
  m.y += dt * m.vy;
  m.z += dt * m.vz;
  clear_load(l);
}

// Grains [a, e) ready for a sweep: with Drift, first half kick and drift; the forces of all of
// them (ghosts, from own_n on, are not integrated) cleared.
template <bool Drift>
inline void prepare_grains(GrainMotion* gm, GrainSpin* gs, GrainLoad* gl, std::uint32_t a, std::uint32_t e,
                           std::uint32_t own_n, double h, double dt, const double (&g)[3]) {
  const std::uint32_t owned_end = std::min(e, own_n);
  for (std::uint32_t i = a; i < owned_end; ++i) {
    if constexpr (Drift) drift_grain(gm[i], gs[i], gl[i], h, dt, g);
    else clear_load(gl[i]);
  }
  for (std::uint32_t i = std::max(a, own_n); i < e; ++i) clear_load(gl[i]);
}

// What drift_grain will do to the grain: its drift velocity (the same operations in the same
// order as the drift's, so that the rebuild decision is the one the drift itself would take) and
// the squared distance of its new position from (rx, ry, rz).
struct DriftAhead {
  double v[3];
  double offset2;
};
HOURGLASS_HD inline DriftAhead drift_ahead(const GrainMotion& m, const GrainLoad& l, double h, double dt, const double (&g)[3],
                              double rx, double ry, double rz) {
  DriftAhead a;
  a.v[0] = m.vx + h * (l.fx * l.inv_mass + g[0]);
  a.v[1] = m.vy + h * (l.fy * l.inv_mass + g[1]);
  a.v[2] = m.vz + h * (l.fz * l.inv_mass + g[2]);
  const double dx = (m.x + dt * a.v[0]) - rx, dy = (m.y + dt * a.v[1]) - ry, dz = (m.z + dt * a.v[2]) - rz;
  a.offset2 = dx * dx + dy * dy + dz * dz;
  return a;
}

// Second half kick from the grain's complete force; returns what its next drift will do (the
// squared speed only WithSpeed).
template <bool WithSpeed>
HOURGLASS_HD inline NextDrift kick_grain(GrainMotion& m, GrainSpin& w, const GrainLoad& l, double h, double dt, const double (&g)[3],
                            double rx, double ry, double rz) {
  half_kick(m, w, l, h, g);
  const DriftAhead a = drift_ahead(m, l, h, dt, g, rx, ry, rz);
  NextDrift d;
  d.disp2 = a.offset2;
  if constexpr (WithSpeed) d.speed2 = a.v[0] * a.v[0] + a.v[1] * a.v[1] + a.v[2] * a.v[2];
  return d;
}

}  // namespace hourglass::dem
