#include "hourglass/dem/engine.hpp"

#include <algorithm>
#include <cstddef>
#include <new>
#include <stdexcept>
#include <string>

// The engine's set-up, its list rebuild (cells, list, history carry, quanta, thread split) and
// its state for checkpoints.

namespace hourglass::dem {

Engine::Engine(EngineSettings s) : settings(s) {}

void Engine::set_threads(int n) {
  threads_ = std::max(1, n);
  if (ready_) partition();
}

void Engine::set_work_shares(std::vector<double> shares) {
  sched_.set_shares(std::move(shares), threads_);
  if (ready_) partition();
}

void Engine::remove_particles(const std::vector<char>& keep) {
  capture_history();
  particles.compact(keep);
  // Rebuild now: the list must match the indices whenever a checkpoint may be taken.
  if (ready_) rebuild();
  else rebuild_pending_ = true;
}

void Engine::invalidate_forces() {
  // A state taken over from another run may have had another time step: time goes on from here.
  time_origin_ = time_;
  step_origin_ = step_;
  ready_ = false;
  rebuild_pending_ = true;
}

void Engine::set_quanta(double rmax) {
  sums_.set_quanta(dispatch_contact_model(settings.model, [&]<class Model>() {
                     double f = std::max(Model::reference_force(Model::make(settings.particle), rmax),
                                         Model::reference_force(Model::make(settings.wall), rmax));
                     if (settings.materials.empty()) return f;
                     for (const auto* t : {&settings.materials.pair, &settings.materials.wall})
                       for (const PairProperties& pp : *t) f = std::max(f, Model::reference_force(Model::make(pp), rmax));
                     return f;
                   }),
                   rmax);
}

void Engine::make_params() {
  const MaterialGrid& g = settings.materials;
  const std::uint32_t S = g.empty() ? 1 : g.species, M = g.empty() ? 1 : g.wall_materials;
  if (!g.empty() && (S == 0 || S > 16 || M == 0 || g.pair.size() != std::size_t{S} * S ||
                     g.wall.size() != std::size_t{S} * M))
    throw std::invalid_argument("EngineSettings::materials: the tables must be species x species and species x "
                                "wall_materials, with 1 to 16 species");
  for (std::size_t i = 0; i < particles.size(); ++i)
    if (particles.spin[i].species >= S)
      throw std::invalid_argument("a grain's species is not in EngineSettings::materials (" +
                                  std::to_string(particles.spin[i].species) + " of " + std::to_string(S) + ")");
  for (const Wall& w : walls)
    if (w.material < 0 || static_cast<std::uint32_t>(w.material) >= M)
      throw std::invalid_argument("a wall's material is not in EngineSettings::materials (" +
                                  std::to_string(w.material) + " of " + std::to_string(M) + ")");
  if (g.empty()) return;
  dispatch_contact_model(settings.model, [&]<class Model>() {
    using Params = typename Model::Params;
    static_assert(alignof(Params) <= alignof(std::max_align_t));
    const std::size_t n = g.pair.size() + g.wall.size();
    params_.assign((n * sizeof(Params) + sizeof(std::max_align_t) - 1) / sizeof(std::max_align_t), {});
    auto* at = reinterpret_cast<std::byte*>(params_.data());
    for (const auto* t : {&g.pair, &g.wall})
      for (const PairProperties& pp : *t) {
        new (at) Params(Model::make(pp));
        at += sizeof(Params);
      }
  });
}

void Engine::rebuild() {
  capture_history();
  ParticleStore& p = particles;
  const double rmax = p.max_radius();
  set_quanta(halo_ ? quanta_rmax_ : rmax);
  make_params();
  CellGridSettings grid;
  grid.skin = settings.skin;
  for (int k = 0; k < 3; ++k) {
    grid.domain_lo[k] = settings.domain_lo[k];
    grid.domain_hi[k] = settings.domain_hi[k];
  }
  for (TriangleMesh& m : meshes)
    if (m.reach() < rmax + settings.skin) m.bin(rmax + settings.skin);
  list_.build(p, walls, meshes, grid, rmax);
  carry_.apply(p, list_, RowChunks(p.size()));
  list_.set_reference(p);
  max_disp2_ = 0.0;
  rebuild_pending_ = false;
  ++rebuilds_;
  partition();
}

GrainHistory Engine::pack_history(std::uint32_t index) const {
  if (!list_.matches(particles) || index >= particles.size())
    throw std::logic_error("pack_history: no neighbour list of the current grains, or no such grain");
  return list_.pack(particles, index);
}

void Engine::unpack_history(const GrainHistory& h) {
  if (!list_.matches(particles)) throw std::logic_error("unpack_history: no neighbour list of the current grains");
  const auto it = std::find(particles.id.begin(), particles.id.end(), h.id);
  if (it == particles.id.end()) throw std::logic_error("unpack_history: no grain with that id");
  list_.unpack(particles, static_cast<std::uint32_t>(it - particles.id.begin()), h);
}

EngineState Engine::export_state() const {
  EngineState s;
  s.time = time_;
  s.step = step_;
  s.time_origin = time_origin_;
  s.step_origin = step_origin_;
  s.particles = particles;
  s.ref_x = list_.ref_x; s.ref_y = list_.ref_y; s.ref_z = list_.ref_z;
  s.offsets = list_.offsets; s.partners = list_.partners; s.pair_shear = list_.pair_shear;
  s.wall_particle = list_.wall_particle; s.wall_index = list_.wall_index; s.wall_shear = list_.wall_shear;
  s.ready = ready_ && list_.matches(particles);
  s.rebuild_pending = rebuild_pending_;
  s.rebuilds = rebuilds_;
  return s;
}

void Engine::import_state(EngineState s) {
  time_ = s.time;
  step_ = s.step;
  time_origin_ = s.time_origin;
  step_origin_ = s.step_origin;
  particles = std::move(s.particles);
  rebuilds_ = s.rebuilds;
  carry_.clear();
  if (s.ready && s.offsets.size() == particles.size() + 1) {
    list_.ref_x = std::move(s.ref_x); list_.ref_y = std::move(s.ref_y); list_.ref_z = std::move(s.ref_z);
    list_.offsets = std::move(s.offsets); list_.partners = std::move(s.partners); list_.pair_shear = std::move(s.pair_shear);
    list_.wall_particle = std::move(s.wall_particle); list_.wall_index = std::move(s.wall_index);
    list_.wall_shear = std::move(s.wall_shear);
    list_.set_owners();
    quanta_rmax_ = quanta_radius(particles.max_radius());
    set_quanta(quanta_rmax_);
    ready_ = true;
    rebuild_pending_ = s.rebuild_pending;
    partition();
  } else {
    list_.offsets = std::move(s.offsets); list_.partners = std::move(s.partners); list_.pair_shear = std::move(s.pair_shear);
    list_.wall_particle = std::move(s.wall_particle); list_.wall_index = std::move(s.wall_index);
    list_.wall_shear = std::move(s.wall_shear);
    if (!list_.matches(particles)) list_.clear();
    ready_ = false;
    rebuild_pending_ = true;
  }
}

}  // namespace hourglass::dem
