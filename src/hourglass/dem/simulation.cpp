#include "hourglass/dem/simulation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>

#include <fmt/format.h>

#include "hourglass/core/error.hpp"
#include "hourglass/dem/watchdog.hpp"
#include "hourglass/io/archive.hpp"
#include "hourglass/io/config.hpp"

namespace hourglass::dem {

namespace {

EngineSettings engine_settings(const SiloConfig& c) {
  EngineSettings s;
  s.dt = c.dt;
  s.gravity[0] = 0.0; s.gravity[1] = 0.0; s.gravity[2] = -c.gravity;
  s.model = c.contact_model;
  s.particle = c.particle;
  s.wall = c.wall;
  s.skin = c.skin;
  // Several species or wall materials: the table of every pair of them (one of each: the two above).
  if (c.species.size() > 1 || c.wall_materials.size() > 1) {
    MaterialGrid& g = s.materials;
    g.species = static_cast<std::uint32_t>(c.species.size());
    g.wall_materials = static_cast<std::uint32_t>(c.wall_materials.size());
    for (const Species& a : c.species) {
      for (const Species& b : c.species) g.pair.push_back(c.materials.mix(a.material_index, b.material_index));
    }
    for (const Species& a : c.species)
      for (int m : c.wall_materials) g.wall.push_back(c.materials.mix(a.material_index, m));
  }
  return s;
}

std::int64_t next_multiple(std::int64_t s, std::int64_t k) { return (s / k + 1) * k; }

constexpr const char* kCheckpointFormat = "hourglass-dem-checkpoint-1";

}  // namespace

SiloSimulation::SiloSimulation(SiloConfig config, int threads)
    : config_(std::move(config)), engine_(engine_settings(config_)), rng_(config_.seed) {
  engine_.set_threads(threads);
  double lo[3], hi[3];
  domain(lo, hi);
  for (int k = 0; k < 3; ++k) {
    engine_.settings.domain_lo[k] = lo[k];
    engine_.settings.domain_hi[k] = hi[k];
  }
  build_walls();
}

void SiloSimulation::domain(double lo[3], double hi[3]) const { geometry().domain(config_.sizes.radius_max, lo, hi); }

void SiloSimulation::build_walls() {
  walls_ = silo_walls(config_);
  walls_.bin_meshes(config_.sizes.radius_max + config_.skin);
  engine_.walls = walls_.walls;
  engine_.meshes = walls_.meshes;
  bottom_wall_ = 0;
}

bool SiloSimulation::fits(double x, double y, double z, double r) const {
  if (!geometry().inside_shape(x, y, z, r)) return false;
  const double p[3] = {x, y, z};
  std::vector<MeshContact> touch;
  for (std::size_t w = walls_.size() - config_.walls.size(); w < walls_.size(); ++w) {
    const Wall& wall = walls_.walls[w];
    if (wall.kind == WallKind::mesh) {
      if (walls_.meshes[static_cast<std::size_t>(wall.mesh)].contacts(p, r, touch) > 0) return false;
      continue;
    }
    double q[3];
    if (!wall.closest_point(x, y, z, q[0], q[1], q[2])) continue;
    const double dx = x - q[0], dy = y - q[1], dz = z - q[2];
    if (dx * dx + dy * dy + dz * dz < r * r) return false;
  }
  return true;
}

std::int64_t SiloSimulation::steps_of(double seconds) const {
  return std::max<std::int64_t>(1, static_cast<std::int64_t>(std::llround(seconds / config_.dt)));
}

void SiloSimulation::initialize() {
  if (!config_.initial_state.empty()) load_initial_state(config_.initial_state);
  else fill_gas();
  set_energy_reference();
}

void SiloSimulation::set_energy_reference() {
  const auto& p = engine_.particles;
  double mass = 0.0;
  for (std::size_t i = 0; i < p.n_owned; ++i) mass += p.mass(i);
  const double v0 = config_.reinsert_velocity;
  energy_reference_ = mass * (config_.gravity * (config_.height + config_.reinsert_margin) + 0.5 * v0 * v0) +
                      kinetic_energy();
}

void SiloSimulation::check_sanity() const {
  const bool closed = phase_ == Phase::settle || config_.outlet <= 0.0;
  check_physical_sanity(engine_, config_, closed, energy_reference_);
}

// Random non-overlapping positions, by rejection against a grid of cells one largest diameter wide.
// Each grain has its radius of draw_radii (by id); the largest are placed first, while the gas is
// emptiest (a stable order: a monodisperse fill places ids in order, as it always did).
void SiloSimulation::fill_gas() {
  const double rmax = config_.sizes.radius_max, d = 2.0 * rmax;
  const std::vector<double> radius = draw_radii(config_.sizes, config_.seed, static_cast<std::size_t>(config_.count));
  std::vector<double> fractions;
  for (const Species& sp : config_.species) fractions.push_back(sp.number_fraction);
  const std::vector<std::uint16_t> species = assign_species(fractions, config_.seed, radius.size());
  const double top = rmax + geometry().gas_height(config_.count, config_.sizes.mean_volume(), config_.fill_fraction, rmax);
  double lo[3], hi[3];
  domain(lo, hi);
  hi[2] = top + d;
  lo[2] = 0.0;
  int dims[3];
  for (int k = 0; k < 3; ++k) dims[k] = std::max(1, static_cast<int>((hi[k] - lo[k]) / d));
  const std::size_t ncell = static_cast<std::size_t>(dims[0]) * dims[1] * dims[2];
  std::vector<std::int64_t> head(ncell, -1), next;
  std::vector<double> px, py, pz, pr;
  std::vector<std::int64_t> order(radius.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = static_cast<std::int64_t>(k);
  std::stable_sort(order.begin(), order.end(), [&](std::int64_t a, std::int64_t b) { return radius[a] > radius[b]; });
  auto cell = [&](double v, int k) { return std::clamp(static_cast<int>((v - lo[k]) / (hi[k] - lo[k]) * dims[k]), 0, dims[k] - 1); };
  const std::int64_t max_attempts = 2000 * config_.count + 100000;
  std::int64_t attempts = 0;
  while (static_cast<std::int64_t>(px.size()) < config_.count) {
    if (++attempts > max_attempts)
      throw ConfigError(fmt::format("{}: could only place {} of particles.count = {} grains as a gas at "
                                    "fill.volume_fraction = {:g}; lower one of them or raise silo.height",
                                    config_.config_name, px.size(), config_.count, config_.fill_fraction));
    const double r = radius[static_cast<std::size_t>(order[px.size()])];
    double x, y;
    geometry().sample_section(rng_, r, x, y);
    const double z = rng_.uniform(r, top);
    if (!fits(x, y, z, r)) continue;
    const int cx = cell(x, 0), cy = cell(y, 1), cz = cell(z, 2);
    bool free = true;
    for (int ez = std::max(0, cz - 1); free && ez <= std::min(dims[2] - 1, cz + 1); ++ez)
      for (int ey = std::max(0, cy - 1); free && ey <= std::min(dims[1] - 1, cy + 1); ++ey)
        for (int ex = std::max(0, cx - 1); free && ex <= std::min(dims[0] - 1, cx + 1); ++ex)
          for (std::int64_t q = head[(static_cast<std::size_t>(ez) * dims[1] + ey) * dims[0] + ex]; q >= 0; q = next[q]) {
            const double dx = x - px[q], dy = y - py[q], dz = z - pz[q], s = r + pr[q];
            if (dx * dx + dy * dy + dz * dz < s * s) { free = false; break; }
          }
    if (!free) continue;
    const std::size_t c = (static_cast<std::size_t>(cz) * dims[1] + cy) * dims[0] + cx;
    next.push_back(head[c]);
    head[c] = static_cast<std::int64_t>(px.size());
    px.push_back(x); py.push_back(y); pz.push_back(z); pr.push_back(r);
  }
  // Ids in order, each at the place its radius was given.
  std::vector<std::size_t> place(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) place[static_cast<std::size_t>(order[k])] = k;
  for (std::size_t k = 0; k < px.size(); ++k) {
    const std::size_t q = place[k];
    engine_.particles.add(static_cast<std::int64_t>(k), px[q], py[q], pz[q], radius[k],
                          config_.mass_of(radius[k], species[k]), species[k]);
  }
  engine_.particles_changed();
}

void SiloSimulation::open_outlet() {
  engine_.walls[bottom_wall_].open = true;
  engine_.request_rebuild();
  phase_ = Phase::discharge;
  t_open_ = engine_.time();
  open_step_ = engine_.step_count();
}

double SiloSimulation::column_height() const {
  std::vector<std::uint32_t> per;
  engine_.contacts_per_particle(per);
  const auto& p = engine_.particles;
  std::vector<double> z;
  for (std::size_t i = 0; i < p.n_owned; ++i)
    if (per[i] > 0 && p.z(i) > 0.0) z.push_back(p.z(i));
  if (z.empty()) return 0.0;
  const double r = config_.radius;
  const double layer = 0.6 * config_.layer_area() * 2.0 * r / config_.sizes.mean_volume();
  const std::size_t k = std::min(z.size() - 1, static_cast<std::size_t>(std::max(0.0, std::floor(0.5 * layer))));
  std::nth_element(z.begin(), z.begin() + static_cast<std::ptrdiff_t>(k), z.end(), std::greater<double>());
  return z[k] + r;
}

double SiloSimulation::bulk_packing_fraction() const {
  const double d = 2.0 * config_.sizes.radius_max;
  const double h = column_height();
  const double z0 = geometry().floor() + 3.0 * d, z1 = h - 3.0 * d;
  if (z1 <= z0) return 0.0;
  const auto& p = engine_.particles;
  const double inset = 2.0 * d;
  const double area = geometry().bulk_area(inset);
  if (area <= 0.0) return 0.0;
  const double region = area * (z1 - z0);
  double volume = 0.0;
  for (std::size_t i = 0; i < p.n_owned; ++i)
    if (p.z(i) > z0 && p.z(i) < z1 && geometry().in_bulk(p.x(i), p.y(i), inset))
      volume += 4.0 / 3.0 * M_PI * p.radius(i) * p.radius(i) * p.radius(i);
  return volume / region;
}

DischargeRecord SiloSimulation::record() const {
  DischargeRecord rec{};
  rec.time = engine_.time();
  rec.step = engine_.step_count();
  rec.discharged_mass = discharged_mass_;
  rec.discharged_count = discharged_count_;
  rec.column_height = column_height();
  rec.kinetic_energy = kinetic_energy();
  rec.contacts = static_cast<std::int64_t>(engine_.contact_count());
  return rec;
}

void SiloSimulation::reinsert_or_remove() {
  auto& p = engine_.particles;
  std::vector<std::uint32_t> gone;
  for (std::size_t i = 0; i < p.n_owned; ++i)
    if (p.z(i) < -config_.reinsert_margin) gone.push_back(static_cast<std::uint32_t>(i));
  if (gone.empty()) return;
  // In id order, not memory order: each grain gets the same random place (and the discharged mass
  // the same sum) whatever order the engine keeps the grains in (on any number of MPI ranks).
  std::sort(gone.begin(), gone.end(), [&](std::uint32_t a, std::uint32_t b) { return p.id[a] < p.id[b]; });
  if (!config_.reinsert) {
    std::vector<char> keep(p.size(), 1);
    for (auto i : gone) {
      keep[i] = 0;
      discharged_mass_ += p.mass(i);
      ++discharged_count_;
    }
    engine_.remove_particles(keep);
    return;
  }
  const double r = config_.sizes.radius_max;
  const double h = column_height();
  double band_hi = std::min(h + config_.band_gap + config_.band_height, config_.height - r);
  double band_lo = std::max(r, std::min(h + config_.band_gap, band_hi - 2.0 * r));
  const double rmax = p.max_radius();
  std::vector<double> bx, by, bz, br;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.z(i) > band_lo - 2.0 * rmax && p.z(i) < band_hi + 2.0 * rmax) {
      bx.push_back(p.x(i)); by.push_back(p.y(i)); bz.push_back(p.z(i)); br.push_back(p.radius(i));
    }
  bool moved = false;
  for (auto i : gone) {
    const double ri = p.radius(i);
    bool placed = false;
    for (int attempt = 0; attempt < 200 && !placed; ++attempt) {
      double x, y;
      geometry().sample_section(rng_, ri, x, y);
      const double z = rng_.uniform(band_lo, band_hi);
      if (!fits(x, y, z, ri)) continue;
      bool free = true;
      for (std::size_t q = 0; q < bx.size() && free; ++q) {
        const double dx = x - bx[q], dy = y - by[q], dz = z - bz[q], s = ri + br[q];
        free = dx * dx + dy * dy + dz * dz >= s * s;
      }
      if (!free) continue;
      placed = true;
      discharged_mass_ += p.mass(i);
      ++discharged_count_;
      p.x(i) = x; p.y(i) = y; p.z(i) = z;
      p.vx(i) = 0.0; p.vy(i) = 0.0; p.vz(i) = config_.reinsert_velocity;
      p.wx(i) = p.wy(i) = p.wz(i) = 0.0;
      p.fx(i) = p.fy(i) = p.fz(i) = 0.0;
      p.tx(i) = p.ty(i) = p.tz(i) = 0.0;
      bx.push_back(x); by.push_back(y); bz.push_back(z); br.push_back(ri);
      moved = true;
    }
    // A grain that found no room stays below and is tried again at the next check.
  }
  if (moved) engine_.particles_changed();
}

void SiloSimulation::advance(std::int64_t steps) {
  if (runner_ && steps > 0) runner_->run(engine_, steps);
  else engine_.run(steps);
}

bool SiloSimulation::run(const Hooks& hooks, const std::atomic<int>* stop) {
  const std::int64_t log_steps = steps_of(config_.log_interval);
  const std::int64_t reinsert_steps = steps_of(config_.reinsert_interval);
  const std::int64_t ckpt_steps = config_.checkpoint_interval > 0 ? steps_of(config_.checkpoint_interval) : 0;
  const std::int64_t snap_steps = config_.snapshot_interval > 0 ? steps_of(config_.snapshot_interval) : 0;
  // A stop signal and the progress line are answered every ~0.2-1 s of wall time whatever N is
  // (2000 steps are ~5 minutes of a settling 200k-grain gas).
  // On a device (runner_) every run of steps moves the state there and back: the longest runs.
  const std::int64_t poll_steps =
      runner_ ? 2000
              : std::clamp<std::int64_t>(
                    4'000'000 / std::max<std::int64_t>(1, static_cast<std::int64_t>(engine_.particles.size())), 10, 2000);
  const auto t0 = std::chrono::steady_clock::now();
  // The exact sums' range check (ExactSumRangeError) stops a blow-up in the steps, often before
  // the state shows its cause. The run then steps on, as it would have, with no outputs (no log
  // row, snapshot, checkpoint or hook), the watchdog's checks at the end of every run of steps,
  // for at most kRangeStopSteps: the first check that fails names the cause; if none does, the
  // range error stops the run. Either way the last good checkpoint is the last one written.
  constexpr std::int64_t kRangeStopSteps = 1000;
  std::optional<ExactSumRangeError> range_stop;
  std::int64_t range_stop_end = 0;
  auto step = [&](std::int64_t n) {
    const std::int64_t before = engine_.step_count();
    try {
      advance(n);
    } catch (const ExactSumRangeError& e) {
      // A runner that did not give back the steps it ran leaves nothing to look at.
      if (engine_.step_count() != before + n) throw;
      if (!range_stop) {
        range_stop = e;
        range_stop_end = engine_.step_count() + kRangeStopSteps;
      }
    }
    if (!range_stop) return;
    try {
      check_sanity();
    } catch (const WatchdogError& cause) {
      throw WatchdogError(fmt::format("{}; before it, {}", cause.what(), range_stop->fact()));
    }
    if (engine_.step_count() >= range_stop_end) throw *range_stop;
  };
  // A finished run resumed with a longer discharge_time continues its discharge.
  if (phase_ == Phase::done) phase_ = Phase::discharge;
  while (true) {
    const std::int64_t s = engine_.step_count();
    std::int64_t end_step = -1, snap0 = -1;
    if (phase_ == Phase::discharge) {
      end_step = open_step_ + static_cast<std::int64_t>(std::llround(config_.discharge_time / config_.dt));
      if (s >= end_step) {
        if (range_stop) throw *range_stop;
        phase_ = Phase::done;
        return true;
      }
      if (snap_steps > 0) snap0 = open_step_ + static_cast<std::int64_t>(std::llround(config_.snapshot_start / config_.dt));
    }
    std::int64_t next = next_multiple(s, log_steps);
    next = std::min(next, next_multiple(s, poll_steps));
    if (phase_ == Phase::discharge) next = std::min(next, next_multiple(s, reinsert_steps));
    if (ckpt_steps > 0) next = std::min(next, next_multiple(s, ckpt_steps));
    if (end_step >= 0) next = std::min(next, end_step);
    if (range_stop) next = std::min(next, range_stop_end);
    std::int64_t snap_next = -1;
    if (snap0 >= 0) {
      snap_next = s < snap0 ? snap0 : snap0 + ((s - snap0) / snap_steps + 1) * snap_steps;
      next = std::min(next, snap_next);
    }
    const bool snapshot_due = snap_next == next;
    if (snapshot_due && config_.snapshot_contacts) {
      step(next - s - 1);
      engine_.record_next_step();
      step(1);
    } else {
      step(next - s);
    }
    const bool outputs = !range_stop;
    if (snapshot_due && hooks.on_snapshot && outputs) {
      check_sanity();
      hooks.on_snapshot(engine_.snapshot(config_.snapshot_contacts));
    }
    if (phase_ == Phase::discharge && next % reinsert_steps == 0) reinsert_or_remove();
    if (next % log_steps == 0 || next == end_step) {
      if (outputs) {
        check_sanity();
        if (hooks.on_log) hooks.on_log(record());
      }
      const double half_step = 0.5 * config_.dt;
      if (phase_ == Phase::settle && engine_.time() >= config_.settle_min_time - half_step) {
        const double per_grain = kinetic_energy() / static_cast<double>(std::max<std::size_t>(1, engine_.particles.n_owned));
        if (per_grain < config_.settle_energy || engine_.time() >= config_.settle_max_time - half_step) {
          open_outlet();
          if (hooks.on_outlet_open && outputs) hooks.on_outlet_open();
        }
      }
    }
    if (ckpt_steps > 0 && next % ckpt_steps == 0 && hooks.on_checkpoint && outputs) {
      check_sanity();
      hooks.on_checkpoint();
    }
    if (next % poll_steps == 0) {
      if (hooks.on_poll && outputs)
        hooks.on_poll(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      // A stopped run is checkpointed by its caller: never past a range stop. Under MPI every rank
      // stops at the same poll (agree_stop).
      const int stop_now = stop ? stop->load() : 0;
      if ((runner_ ? runner_->agree_stop(stop_now) : stop_now) != 0) {
        if (range_stop) throw *range_stop;
        return false;
      }
    }
  }
}

std::int64_t SiloSimulation::snapshots_planned() const {
  if (!(config_.snapshot_interval > 0.0)) return 0;
  const std::int64_t every = steps_of(config_.snapshot_interval);
  const std::int64_t first = std::llround(config_.snapshot_start / config_.dt);
  const std::int64_t last = std::llround(config_.discharge_time / config_.dt);
  // As in run(): a snapshot due at the opening step itself is not taken (the loop first looks
  // from that step onwards), one due at the last step is.
  const std::int64_t skip = first > 0 ? 0 : 1;
  if (first + skip * every > last) return 0;
  return (last - first) / every + 1 - skip;
}

// ---- checkpoints ---------------------------------------------------------------------------

namespace {

std::vector<std::int64_t> widen(const std::vector<std::uint32_t>& v) { return {v.begin(), v.end()}; }

std::vector<std::uint32_t> narrow(const std::vector<std::int64_t>& v, const std::string& path, const char* name,
                                  std::int64_t limit) {
  std::vector<std::uint32_t> out(v.size());
  for (std::size_t k = 0; k < v.size(); ++k) {
    if (v[k] < 0 || v[k] > limit)
      throw IoError(fmt::format("checkpoint '{}' is corrupt: {}[{}] = {} is out of range", path, name, k, v[k]));
    out[k] = static_cast<std::uint32_t>(v[k]);
  }
  return out;
}

}  // namespace

void SiloSimulation::write_checkpoint(const std::string& path, const std::function<void(ArchiveWriter&)>& extra) const {
  const EngineState st = engine_.export_state();
  ArchiveWriter w(path);
  w.put_string("format", kCheckpointFormat);
  w.put_string("config_text", config_.config_text);
  w.put_scalar("time", st.time);
  w.put_scalar("step", st.step);
  w.put_scalar("time_origin", st.time_origin);
  w.put_scalar("step_origin", st.step_origin);
  w.put_scalar("rebuilds", st.rebuilds);
  w.put_scalar("ready", static_cast<std::int64_t>(st.ready));
  w.put_scalar("rebuild_pending", static_cast<std::int64_t>(st.rebuild_pending));
  w.put_scalar("phase", static_cast<std::int64_t>(phase_));
  w.put_scalar("t_open", t_open_);
  w.put_scalar("open_step", open_step_);
  w.put_scalar("discharged_mass", discharged_mass_);
  w.put_scalar("discharged_count", discharged_count_);
  w.put_scalar("n_owned", static_cast<std::int64_t>(st.particles.n_owned));
  const Rng::State& rs = rng_.state();
  w.put("rng_state", std::span<const std::uint64_t>(rs.data(), rs.size()));
  w.put("id", std::span<const std::int64_t>(st.particles.id));
  for (int f = 0; f < ParticleStore::kFieldCount; ++f)
    w.put(std::string("particle_") + ParticleStore::kFieldNames[f], std::span<const double>(st.particles.column(f)));
  w.put("particle_species", std::span<const std::int32_t>(st.particles.species_column()));
  w.put("ref_x", std::span<const double>(st.ref_x));
  w.put("ref_y", std::span<const double>(st.ref_y));
  w.put("ref_z", std::span<const double>(st.ref_z));
  const auto offsets = widen(st.offsets), partners = widen(st.partners), wall_particle = widen(st.wall_particle);
  w.put("offsets", std::span<const std::int64_t>(offsets));
  w.put("partners", std::span<const std::int64_t>(partners));
  w.put("pair_shear", std::span<const double>(st.pair_shear));
  w.put("wall_particle", std::span<const std::int64_t>(wall_particle));
  w.put("wall_index", std::span<const std::int32_t>(st.wall_index));
  w.put("wall_shear", std::span<const double>(st.wall_shear));
  // The run's identity (run_identity.hpp) and the watchdog's energy reference.
  w.put_string("run_id", identity_.run_id);
  w.put_string("run_directory", identity_.directory);
  w.put_string("config_effective", config_to_text(identity_.config));
  w.put_string("config_hash", config_hash(identity_.config));
  w.put_string("config_changes", changes_to_text(identity_.changes));
  w.put_scalar("wall_time", identity_.wall_time);
  w.put_scalar("watchdog_energy_reference", energy_reference_);
  if (extra) extra(w);
  w.commit();
}

namespace {

struct LoadedCheckpoint {
  EngineState state;
  RunIdentity identity;
  std::string config_text;
  double energy_reference = -1.0;  // absent in older checkpoints
  Rng::State rng{};
  Phase phase = Phase::settle;
  double t_open = -1.0;
  std::int64_t open_step = -1;
  double discharged_mass = 0.0;
  std::int64_t discharged_count = 0;
};

LoadedCheckpoint load_checkpoint(const std::string& path) {
  LoadedCheckpoint out;
  ArchiveReader r(path);
  if (!r.contains("format") || r.string("format") != kCheckpointFormat)
    throw IoError(fmt::format("'{}' is not an hourglass DEM checkpoint (format tag '{}' missing)", path, kCheckpointFormat));
  EngineState& st = out.state;
  st.time = r.scalar_double("time");
  st.step = r.scalar_int64("step");
  st.time_origin = r.contains("time_origin") ? r.scalar_double("time_origin") : 0.0;
  st.step_origin = r.contains("step_origin") ? r.scalar_int64("step_origin") : 0;
  st.rebuilds = r.scalar_int64("rebuilds");
  st.ready = r.scalar_int64("ready") != 0;
  st.rebuild_pending = r.scalar_int64("rebuild_pending") != 0;
  if (r.contains("config_text")) out.config_text = r.string("config_text");
  // A checkpoint without a run id: written before run ids, or by a program that runs a simulation
  // without a run directory (tests).
  if (r.contains("run_id") && !r.string("run_id").empty()) {
    RunIdentity& id = out.identity;
    id.run_id = r.string("run_id");
    if (!is_run_id(id.run_id)) throw IoError(fmt::format("checkpoint '{}' is corrupt: run_id '{}'", path, id.run_id));
    id.directory = r.string("run_directory");
    id.config = config_from_text(r.string("config_effective"));
    if (config_hash(id.config) != r.string("config_hash"))
      throw IoError(fmt::format("checkpoint '{}' is corrupt: its config does not match its config_hash", path));
    id.changes = changes_from_text(r.string("config_changes"));
    id.wall_time = r.scalar_double("wall_time");
  } else {
    out.identity.legacy = true;
  }
  if (r.contains("watchdog_energy_reference")) out.energy_reference = r.scalar_double("watchdog_energy_reference");
  const std::int64_t phase = r.scalar_int64("phase");
  if (phase < 0 || phase > 2) throw IoError(fmt::format("checkpoint '{}' is corrupt: phase = {}", path, phase));
  out.phase = static_cast<Phase>(phase);
  out.t_open = r.scalar_double("t_open");
  out.open_step = r.scalar_int64("open_step");
  out.discharged_mass = r.scalar_double("discharged_mass");
  out.discharged_count = r.scalar_int64("discharged_count");
  const auto rng = r.uint64s("rng_state");
  if (rng.size() != 4) throw IoError(fmt::format("checkpoint '{}' is corrupt: rng_state has {} words, not 4", path, rng.size()));
  std::copy(rng.begin(), rng.end(), out.rng.begin());
  st.particles.id = r.int64s("id");
  const std::size_t n = st.particles.id.size();
  for (int f = 0; f < ParticleStore::kFieldCount; ++f) {
    const std::vector<double> values = r.doubles(std::string("particle_") + ParticleStore::kFieldNames[f]);
    if (values.size() != n)
      throw IoError(fmt::format("checkpoint '{}' is corrupt: particle_{} has {} values for {} particles", path,
                                ParticleStore::kFieldNames[f], values.size(), n));
    st.particles.set_column(f, values);
  }
  // Checkpoints from before species: every grain of species 0.
  if (r.contains("particle_species")) {
    const std::vector<std::int32_t> species = r.int32s("particle_species");
    if (species.size() != n)
      throw IoError(fmt::format("checkpoint '{}' is corrupt: particle_species has {} values for {} particles", path,
                                species.size(), n));
    for (std::int32_t k : species)
      if (k < 0 || k > 65535) throw IoError(fmt::format("checkpoint '{}' is corrupt: particle_species {}", path, k));
    st.particles.set_species_column(species);
  }
  st.particles.n_owned = n;
  if (static_cast<std::size_t>(r.scalar_int64("n_owned")) != n)
    throw IoError(fmt::format("checkpoint '{}' is corrupt: n_owned does not match the particle arrays", path));
  st.ref_x = r.doubles("ref_x"); st.ref_y = r.doubles("ref_y"); st.ref_z = r.doubles("ref_z");
  const auto lim = static_cast<std::int64_t>(n);
  st.offsets = narrow(r.int64s("offsets"), path, "offsets", std::numeric_limits<std::uint32_t>::max());
  st.partners = narrow(r.int64s("partners"), path, "partners", lim - 1);
  st.pair_shear = r.doubles("pair_shear");
  st.wall_particle = narrow(r.int64s("wall_particle"), path, "wall_particle", lim - 1);
  st.wall_index = r.int32s("wall_index");
  st.wall_shear = r.doubles("wall_shear");
  const bool list_ok = st.offsets.size() == n + 1 && st.offsets.back() == st.partners.size() &&
                       st.pair_shear.size() == kHistoryWidth * st.partners.size() &&
                       st.wall_index.size() == st.wall_particle.size() &&
                       st.wall_shear.size() == kHistoryWidth * st.wall_particle.size() && st.ref_x.size() == n &&
                       st.ref_y.size() == n && st.ref_z.size() == n;
  if (!list_ok) throw IoError(fmt::format("checkpoint '{}' is corrupt: neighbour-list arrays do not match", path));
  for (std::size_t i = 0; i < n; ++i)
    if (st.offsets[i] > st.offsets[i + 1])
      throw IoError(fmt::format("checkpoint '{}' is corrupt: offsets decrease at {}", path, i));
  return out;
}

}  // namespace

void SiloSimulation::restore_checkpoint(const std::string& path) {
  LoadedCheckpoint ck = load_checkpoint(path);
  if (static_cast<std::int64_t>(ck.state.particles.size()) != config_.count && config_.reinsert)
    throw ConfigError(fmt::format("checkpoint '{}' holds {} particles but particles.count = {}", path,
                                  ck.state.particles.size(), config_.count));
  for (auto wi : ck.state.wall_index)
    if (wi < 0 || static_cast<std::size_t>(wi) >= engine_.walls.size())
      throw IoError(fmt::format("checkpoint '{}' refers to wall {} but this geometry has {} walls", path, wi,
                                engine_.walls.size()));
  rng_.set_state(ck.rng);
  phase_ = ck.phase;
  t_open_ = ck.t_open;
  open_step_ = ck.open_step;
  discharged_mass_ = ck.discharged_mass;
  discharged_count_ = ck.discharged_count;
  engine_.walls[bottom_wall_].open = phase_ != Phase::settle;
  engine_.import_state(std::move(ck.state));
  identity_ = std::move(ck.identity);
  if (identity_.legacy) {
    // No identity: the config is read back from the deck the checkpoint holds (left empty when
    // that deck no longer validates).
    try {
      identity_.config = parse_silo_config(ConfigFile::parse(ck.config_text, path + " (its config_text)")).effective;
    } catch (const Error&) {
      identity_.config.clear();
    }
  }
  if (ck.energy_reference >= 0.0) energy_reference_ = ck.energy_reference;
  else set_energy_reference();
}

void SiloSimulation::load_initial_state(const std::string& path) {
  LoadedCheckpoint ck = load_checkpoint(path);
  if (static_cast<std::int64_t>(ck.state.particles.size()) != config_.count)
    throw ConfigError(fmt::format("{}: initial.state '{}' holds {} particles but particles.count = {}",
                                  config_.config_name, path, ck.state.particles.size(), config_.count));
  for (auto wi : ck.state.wall_index)
    if (wi < 0 || static_cast<std::size_t>(wi) >= engine_.walls.size())
      throw ConfigError(fmt::format("{}: initial.state '{}' was made with another geometry (wall {} of {})",
                                    config_.config_name, path, wi, engine_.walls.size()));
  if (config_.sizes.mono()) {
    for (std::size_t i = 0; i < ck.state.particles.size(); ++i)
      if (std::fabs(ck.state.particles.radius(i) - config_.radius) > 1e-12 * config_.radius) {
        throw ConfigError(fmt::format("{}: initial.state '{}' has grains of radius {:g} m, particles.radius = {:g} m",
                                      config_.config_name, path, ck.state.particles.radius(i), config_.radius));
      }
  } else {
    std::vector<double> radii(ck.state.particles.size());
    for (std::size_t i = 0; i < radii.size(); ++i) radii[i] = ck.state.particles.radius(i);
    const std::string why = sample_mismatch(config_.sizes, radii);
    if (!why.empty())
      throw ConfigError(fmt::format("{}: initial.state '{}' does not hold grains of this deck's size distribution: {}",
                                    config_.config_name, path, why));
  }
  // Each grain's species is one of this deck's, and its mass and inertia follow its radius and
  // its species' density.
  for (std::size_t i = 0; i < ck.state.particles.size(); ++i) {
    const std::size_t k = ck.state.particles.species(i);
    if (k >= config_.species.size())
      throw ConfigError(fmt::format("{}: initial.state '{}' has a grain of species {} but the deck has {} species",
                                    config_.config_name, path, k, config_.species.size()));
    const double ri = ck.state.particles.radius(i), mi = config_.mass_of(ri, k);
    if (std::fabs(ck.state.particles.mass(i) - mi) > 1e-12 * mi)
      throw ConfigError(fmt::format("{}: initial.state '{}' has a grain of radius {:g} m and mass {:g} kg, but "
                                    "its species' density {:g} kg/m^3 gives {:g} kg", config_.config_name, path, ri,
                                    ck.state.particles.mass(i), mi / (4.0 / 3.0 * M_PI * ri * ri * ri), mi));
  }
  // The state's history and velocities are kept. A state taken while its outlet was open (a
  // flowing silo, or a fill that ended when it opened) discharges at once: closing the plate under
  // grains that are in the hole would launch them. Otherwise the outlet opens at the first
  // settling check.
  const bool was_open = ck.phase != Phase::settle;
  phase_ = Phase::settle;
  engine_.walls[bottom_wall_].open = false;
  engine_.import_state(std::move(ck.state));
  engine_.invalidate_forces();
  if (was_open) open_outlet();
}

}  // namespace hourglass::dem
