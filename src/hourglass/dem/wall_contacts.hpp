#pragma once
// The wall contacts of a run of grains, from the wall candidates the neighbour list keeps
// (grain, wall) in grain order. Internal to engine_step.cpp.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "hourglass/core/snapshot.hpp"
#include "hourglass/dem/contact/models.hpp"
#include "hourglass/dem/exact_sum.hpp"
#include "hourglass/dem/mesh_wall.hpp"
#include "hourglass/dem/particles.hpp"
#include "hourglass/dem/simd.hpp"
#include "hourglass/dem/wall_curvature.hpp"
#include "hourglass/dem/wall_touch.hpp"
#include "hourglass/dem/walls.hpp"

namespace hourglass::dem {
namespace {

// One wall contact's force on grain i (normal n from the wall to the centre, `dist` from the
// contact point q, the wall's curvature at q for R*), its spring s, into the grain's load and the
// record. The wall is at rest: v_j = w_j = 0, and rj = 0 (no lever arm).
template <ContactLaw Model>
[[gnu::always_inline]] inline void wall_force(std::uint32_t i, std::int32_t wall, const GrainMotion& m, const GrainSpin& sp,
                                              GrainLoad& l, double* s, const typename Model::Params& pw, double dt,
                                              double curvature, double nx, double ny, double nz, double dist, double qx,
                                              double qy, double qz, double magic_f, double magic_t, WallContacts* record,
                                              const std::int64_t* ids) {
  const double ri = m.radius;
  const ContactInput in{nx, ny, nz, ri - dist, ri, 0.0, wall_r_eff(ri, curvature),
                        m.mass, m.vx, m.vy, m.vz, sp.wx, sp.wy, sp.wz, 0.0, 0.0, 0.0, dt};
  const ContactOutput co = Model::evaluate(pw, in, s);
  l.fx += quantized(co.fx, magic_f); l.fy += quantized(co.fy, magic_f); l.fz += quantized(co.fz, magic_f);
  l.tx += quantized(co.tix, magic_t); l.ty += quantized(co.tiy, magic_t); l.tz += quantized(co.tiz, magic_t);
  if (record) {
    record->id.push_back(ids[i]); record->wall.push_back(wall);
    record->force.insert(record->force.end(), {co.fx, co.fy, co.fz});
    record->point.insert(record->point.end(), {qx, qy, qz});
  }
}

// The wall contacts of candidates from wc on whose grain is below g1; returns the next candidate.
// One copy per model, so that every sweep runs the same machine code (HOURGLASS_DEM_ONE_COPY). A
// mesh wall's kMeshSlots candidates are taken together (mesh_wall.hpp). The Params of a contact:
// wall_params[species * wall_materials + the wall's material].
template <ContactLaw Model>
[[HOURGLASS_DEM_ONE_COPY]] std::uint32_t wall_contacts(std::uint32_t wc, std::uint32_t g1, const std::vector<std::uint32_t>& wall_particle,
                                              const std::int32_t* wall_index, const Wall* walls,
                                              const TriangleMesh* meshes, const GrainMotion* gm,
                                              const GrainSpin* gs, GrainLoad* gl, double* WS,
                                              const typename Model::Params* wall_params,
                                              std::uint32_t wall_materials, double dt, double magic_f,
                                              double magic_t, WallContacts* record, const std::int64_t* ids) {
  constexpr int H = Model::kHistory;
  static_assert(H <= kHistoryWidth, "the history is stored kHistoryWidth doubles per wall candidate");
  for (; wc < wall_particle.size() && wall_particle[wc] < g1; ++wc) {
    const std::uint32_t i = wall_particle[wc];
    const Wall& w = walls[static_cast<std::size_t>(wall_index[wc])];
    const GrainMotion& m = gm[i];
    const GrainSpin& sp = gs[i];
    const typename Model::Params pww =
        params_on_wall(wall_params[sp.species * wall_materials + static_cast<std::uint32_t>(w.material)], w);
    double* s = WS + kHistoryWidth * static_cast<std::size_t>(wc);
    const double ri = m.radius;
    if (w.kind == WallKind::mesh) {
      const double c[3] = {m.x, m.y, m.z};
      SlotContacts sc;
      mesh_slot_contacts(meshes[static_cast<std::size_t>(w.mesh)], c, ri, sc);
      for (int k = 0; k < kMeshSlots; ++k) {
        double* sk = s + kHistoryWidth * k;
        if (k >= sc.n) {
          clear_spring<H>(sk);
          continue;
        }
        const MeshContact& mc = sc.slot[k];
        wall_force<Model>(i, wall_index[wc], m, sp, gl[i], sk, pww, dt, 0.0, mc.normal[0], mc.normal[1],
                                 mc.normal[2], mc.distance, mc.point[0], mc.point[1], mc.point[2], magic_f, magic_t,
                                 record, ids);
      }
      wc += kMeshSlots - 1;
      continue;
    }
    WallTouch tw;
    if (!wall_touch<H>(w, m.x, m.y, m.z, ri, s, tw)) continue;
    wall_force<Model>(i, wall_index[wc], m, sp, gl[i], s, pww, dt, wall_curvature(w), tw.nx, tw.ny, tw.nz, tw.dist,
                             tw.qx, tw.qy, tw.qz, magic_f, magic_t, record, ids);
  }
  return wc;
}

}  // namespace
}  // namespace hourglass::dem
