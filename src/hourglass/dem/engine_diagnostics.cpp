#include "hourglass/dem/engine.hpp"
#include "hourglass/dem/wall_curvature.hpp"

#include "hourglass/dem/mesh_wall.hpp"

#include <algorithm>
#include <cmath>

// Diagnostics and views of the engine's state: serial, read-only, off the hot path.

namespace hourglass::dem {

namespace {

// f(candidate, grain, squared distance) for each wall candidate with a nearest point (a mesh wall: each
// slot that holds a contact), as the wall loop sees them.
template <class F>
void each_wall_distance(const NeighborList& l, const std::vector<Wall>& walls, const std::vector<TriangleMesh>& meshes,
                        const ParticleStore& p, F&& f) {
  for (std::size_t c = 0; c < l.wall_particle.size(); ++c) {
    const std::uint32_t i = l.wall_particle[c];
    const Wall& w = walls[static_cast<std::size_t>(l.wall_index[c])];
    if (w.kind == WallKind::mesh) {
      const double x[3] = {p.x(i), p.y(i), p.z(i)};
      SlotContacts sc;
      mesh_slot_contacts(meshes[static_cast<std::size_t>(w.mesh)], x, p.radius(i), sc);
      for (int k = 0; k < sc.n; ++k) f(c + static_cast<std::size_t>(k), i, sc.slot[k].distance * sc.slot[k].distance);
      c += kMeshSlots - 1;
      continue;
    }
    double qx, qy, qz;
    if (!w.closest_point(p.x(i), p.y(i), p.z(i), qx, qy, qz)) continue;
    f(c, i, (p.x(i) - qx) * (p.x(i) - qx) + (p.y(i) - qy) * (p.y(i) - qy) + (p.z(i) - qz) * (p.z(i) - qz));
  }
}

}  // namespace

double Engine::largest_list_offset() const {
  const ParticleStore& p = particles;
  if (list_.ref_x.size() < p.n_owned) return 0.0;
  double worst = 0.0;
  for (std::size_t i = 0; i < p.n_owned; ++i) {
    const double dx = p.x(i) - list_.ref_x[i], dy = p.y(i) - list_.ref_y[i], dz = p.z(i) - list_.ref_z[i];
    worst = std::max(worst, dx * dx + dy * dy + dz * dz);
  }
  return std::sqrt(worst);
}

bool Engine::pair_touches(std::uint32_t i, std::uint32_t j) const {
  const ParticleStore& p = particles;
  const double dx = p.x(i) - p.x(j), dy = p.y(i) - p.y(j), dz = p.z(i) - p.z(j);
  const double rs = p.radius(i) + p.radius(j);
  return dx * dx + dy * dy + dz * dz < rs * rs;
}

Snapshot Engine::snapshot(bool with_contacts) const {
  Snapshot s;
  const ParticleStore& p = particles;
  const std::size_t n = p.n_owned;
  s.time = time_;
  s.step = step_;
  s.id.assign(p.id.begin(), p.id.begin() + static_cast<std::ptrdiff_t>(n));
  s.position.resize(3 * n);
  s.velocity.resize(3 * n);
  s.angular_velocity.resize(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    s.position[3 * i] = p.x(i); s.position[3 * i + 1] = p.y(i); s.position[3 * i + 2] = p.z(i);
    s.velocity[3 * i] = p.vx(i); s.velocity[3 * i + 1] = p.vy(i); s.velocity[3 * i + 2] = p.vz(i);
    s.angular_velocity[3 * i] = p.wx(i); s.angular_velocity[3 * i + 1] = p.wy(i);
    s.angular_velocity[3 * i + 2] = p.wz(i);
  }
  s.radius.resize(n);
  s.mass.resize(n);
  for (std::size_t i = 0; i < n; ++i) { s.radius[i] = p.radius(i); s.mass[i] = p.mass(i); }
  if (settings.materials.species > 1 && !settings.materials.empty()) {
    s.species.resize(n);
    for (std::size_t i = 0; i < n; ++i) s.species[i] = p.species(i);
  }
  if (with_contacts && recorded_valid_) {
    s.has_contacts = true;
    // Each range's body, then its tail: the contacts in the order of their owners' indices.
    for (std::size_t t = 0; t < rec_pairs_.size(); ++t) {
      for (const PairContacts* rp : {&rec_pairs_[t], &rec_tail_pairs_[t]}) {
        s.pair_contacts.i.insert(s.pair_contacts.i.end(), rp->i.begin(), rp->i.end());
        s.pair_contacts.j.insert(s.pair_contacts.j.end(), rp->j.begin(), rp->j.end());
        s.pair_contacts.force.insert(s.pair_contacts.force.end(), rp->force.begin(), rp->force.end());
        s.pair_contacts.branch.insert(s.pair_contacts.branch.end(), rp->branch.begin(), rp->branch.end());
      }
      for (const WallContacts* rw : {&rec_walls_[t], &rec_tail_walls_[t]}) {
        s.wall_contacts.id.insert(s.wall_contacts.id.end(), rw->id.begin(), rw->id.end());
        s.wall_contacts.wall.insert(s.wall_contacts.wall.end(), rw->wall.begin(), rw->wall.end());
        s.wall_contacts.force.insert(s.wall_contacts.force.end(), rw->force.begin(), rw->force.end());
        s.wall_contacts.point.insert(s.wall_contacts.point.end(), rw->point.begin(), rw->point.end());
      }
    }
  }
  return s;
}

double Engine::translational_energy() const {
  double e = 0.0;
  const ParticleStore& p = particles;
  for (std::size_t i = 0; i < p.n_owned; ++i)
    e += 0.5 * p.mass(i) * (p.vx(i) * p.vx(i) + p.vy(i) * p.vy(i) + p.vz(i) * p.vz(i));
  return e;
}

double Engine::rotational_energy() const {
  double e = 0.0;
  const ParticleStore& p = particles;
  for (std::size_t i = 0; i < p.n_owned; ++i)
    e += 0.5 / p.inv_inertia(i) * (p.wx(i) * p.wx(i) + p.wy(i) * p.wy(i) + p.wz(i) * p.wz(i));
  return e;
}

double Engine::elastic_energy() const {
  return dispatch_contact_model(settings.model, [&]<class Model>() {
    const ParticleStore& p = particles;
    const typename Model::Params pp = Model::make(settings.particle), pw = Model::make(settings.wall);
    const ParamTables<Model> tables = param_tables<Model>(pp, pw);
    double e = 0.0;
    for (std::size_t i = 0; i + 1 < list_.offsets.size(); ++i) {
      for (std::uint32_t k = list_.offsets[i]; k < list_.offsets[i + 1]; ++k) {
        const std::uint32_t j = list_.partners[k];
        const double dx = p.x(i) - p.x(j), dy = p.y(i) - p.y(j), dz = p.z(i) - p.z(j);
        const double d = std::sqrt(dx * dx + dy * dy + dz * dz);
        const double ov = p.radius(i) + p.radius(j) - d;
        if (ov <= 0.0) continue;
        const double r_eff = p.radius(i) * p.radius(j) / (p.radius(i) + p.radius(j));
        const auto& params = tables.pair[std::uint32_t{p.species(i)} * tables.species + p.species(j)];
        e += Model::elastic_energy(params, ov, r_eff, &list_.pair_shear[kHistoryWidth * static_cast<std::size_t>(k)]);
      }
    }
    each_wall_distance(list_, walls, meshes, p, [&](std::size_t c, std::uint32_t i, double d2) {
      const double ov = p.radius(i) - std::sqrt(d2);
      if (ov <= 0.0) return;
      const Wall& w = walls[static_cast<std::size_t>(list_.wall_index[c])];
      const auto& params = tables.wall[std::uint32_t{p.species(i)} * tables.wall_materials + static_cast<std::uint32_t>(w.material)];
      e += Model::elastic_energy(params, ov, wall_r_eff(p.radius(i), wall_curvature(w)), &list_.wall_shear[kHistoryWidth * c]);
    });
    return e;
  });
}

Engine::Overlap Engine::largest_overlap() const {
  const ParticleStore& p = particles;
  Overlap worst;
  for (std::size_t i = 0; i + 1 < list_.offsets.size(); ++i) {
    for (std::uint32_t k = list_.offsets[i]; k < list_.offsets[i + 1]; ++k) {
      const std::uint32_t j = list_.partners[k];
      const double dx = p.x(i) - p.x(j), dy = p.y(i) - p.y(j), dz = p.z(i) - p.z(j);
      const double ov = p.radius(i) + p.radius(j) - std::sqrt(dx * dx + dy * dy + dz * dz);
      if (ov > worst.overlap) worst = Overlap{ov, static_cast<std::uint32_t>(i), j, -1};
    }
  }
  each_wall_distance(list_, walls, meshes, p, [&](std::size_t c, std::uint32_t i, double d2) {
    const double ov = p.radius(i) - std::sqrt(d2);
    if (ov > worst.overlap) worst = Overlap{ov, i, 0, list_.wall_index[c]};
  });
  return worst;
}

void Engine::contacts_per_particle(std::vector<std::uint32_t>& out) const {
  const ParticleStore& p = particles;
  out.assign(p.size(), 0);
  for (std::size_t i = 0; i + 1 < list_.offsets.size(); ++i) {
    for (std::uint32_t k = list_.offsets[i]; k < list_.offsets[i + 1]; ++k) {
      const std::uint32_t j = list_.partners[k];
      if (pair_touches(static_cast<std::uint32_t>(i), j)) { ++out[i]; ++out[j]; }
    }
  }
  each_wall_distance(list_, walls, meshes, p, [&](std::size_t, std::uint32_t i, double d2) {
    if (d2 < p.radius(i) * p.radius(i)) ++out[i];
  });
}

std::size_t Engine::contact_count() const {
  std::vector<std::uint32_t> per;
  contacts_per_particle(per);
  // Pairs count twice, walls once: recount directly.
  std::size_t pairs = 0, wallc = 0;
  for (std::size_t i = 0; i + 1 < list_.offsets.size(); ++i)
    for (std::uint32_t k = list_.offsets[i]; k < list_.offsets[i + 1]; ++k)
      if (pair_touches(static_cast<std::uint32_t>(i), list_.partners[k])) ++pairs;
  std::size_t total = 0;
  for (auto c : per) total += c;
  wallc = total - 2 * pairs;
  return pairs + wallc;
}

std::vector<Engine::ThreadShare> Engine::thread_shares() const {
  std::vector<ThreadShare> out;
  for (std::size_t t = 0; t + 1 < sched_.part_begin.size(); ++t) {
    ThreadShare sh;
    sh.grains = sched_.part_begin[t + 1] - sched_.part_begin[t];
    for (std::uint32_t i = sched_.part_begin[t]; i < sched_.part_begin[t + 1] && i + 1 < list_.offsets.size(); ++i)
      for (std::uint32_t k = list_.offsets[i]; k < list_.offsets[i + 1]; ++k) {
        ++sh.candidates;
        if (pair_touches(i, list_.partners[k])) ++sh.contacts;
      }
    sh.wall_candidates = sched_.wall_begin[t + 1] - sched_.wall_begin[t];
    out.push_back(sh);
  }
  return out;
}

}  // namespace hourglass::dem
