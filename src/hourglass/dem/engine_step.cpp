#include "hourglass/dem/engine.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <omp.h>

#include "hourglass/dem/integrator.hpp"
#include "hourglass/dem/kick.hpp"
#include "hourglass/dem/pair_kernel.hpp"
#include "hourglass/dem/wall_contacts.hpp"

// The step: run() and the sweep of one thread's range. The hot pieces it calls come from the
// headers above, compiled here only (their copies are this file's: see evaluate_pair_block).

namespace hourglass::dem {

namespace {
// Grains per chunk of the sweep: the drift runs ahead of the chunk to its partners' end, and the
// chunk's grains are kicked behind it.
constexpr std::uint32_t kChunk = 1024;
// On several threads the rebuild decision may look two steps back (run()) where the reach of
// one step's acceleration is below this fraction of the half skin.
constexpr double kLagMarginOfSkin = 0.05;
}  // namespace

Engine::SweepFn Engine::sweep_of(bool record, bool drift) const {
  // The model is dispatched here, once per step and thread, never per contact.
  return dispatch_contact_model(settings.model, [&]<class Model>() -> SweepFn {
    // Indexed by record * 2 + drift.
    static constexpr SweepFn kSweeps[4] = {
        [](Engine* e, int t, std::uint64_t ep, NextDrift& w) { e->sweep<Model, false, false>(t, ep, w); },
        [](Engine* e, int t, std::uint64_t ep, NextDrift& w) { e->sweep<Model, false, true>(t, ep, w); },
        [](Engine* e, int t, std::uint64_t ep, NextDrift& w) { e->sweep<Model, true, false>(t, ep, w); },
        [](Engine* e, int t, std::uint64_t ep, NextDrift& w) { e->sweep<Model, true, true>(t, ep, w); },
    };
    return kSweeps[(record ? 2 : 0) + (drift ? 1 : 0)];
  });
}

void Engine::ensure_ready() {
  if (ready_) return;
  if (halo_) halo_rebuild();
  else rebuild();
  // First evaluation: forces at the starting positions, with no drift, no kick and no spring
  // advance.
  const double dt = settings.dt;
  const double g[3] = {settings.gravity[0], settings.gravity[1], settings.gravity[2]};
  settings.gravity[0] = settings.gravity[1] = settings.gravity[2] = 0.0;
  settings.dt = 0.0;
  std::vector<double> shear_keep = list_.pair_shear, wall_keep = list_.wall_shear;
  const int T = sched_.ranges();
  sums_.reset(T);
  const std::uint64_t epoch = ++sched_.epoch;
#pragma omp parallel num_threads(T) if (T > 1)
  {
    const int t = omp_get_thread_num();
    NextDrift next;
    sweep_of(false, false)(this, t, epoch, next);
  }
  if (halo_ && halo_->any_all(std::find(sums_.out_of_range.begin(), sums_.out_of_range.end(), 1) != sums_.out_of_range.end()))
    sums_.out_of_range.assign(sums_.out_of_range.size(), 1);  // every domain stops alike
  list_.pair_shear = std::move(shear_keep);
  list_.wall_shear = std::move(wall_keep);
  settings.dt = dt;
  for (int k = 0; k < 3; ++k) settings.gravity[k] = g[k];
  ready_ = true;
  // After the settings are back: a caller may step on past the error (SiloSimulation::run).
  sums_.check(step_, step_);
}

void Engine::clear_records(int threads) {
  const auto n = static_cast<std::size_t>(threads);
  rec_pairs_.assign(n, PairContacts{});
  rec_walls_.assign(n, WallContacts{});
  rec_tail_pairs_.assign(n, PairContacts{});
  rec_tail_walls_.assign(n, WallContacts{});
}

void Engine::run(std::int64_t n) {
  if (halo_) {
    run_halo(n);
    return;
  }
  ensure_ready();
  if (n <= 0) return;
  // Recomputed at every call: the caller may have changed velocities or forces between calls.
  max_disp2_ = predicted_displacement();
  const int T = sched_.ranges();
  const bool record_first = record_;
  if (record_first) clear_records(T);
  const double dt = settings.dt, skin = settings.skin;
  // The list is rebuilt before a step after whose drift some grain would be more than skin / 2
  // from where it was at the last rebuild. On several threads that decision for step s is taken
  // from what the sweeps of step s - 2 told, so that no thread waits for the others to end step
  // s - 1 (a barrier per step cost 5 % on two threads at 5k grains: the cores stall for ~25 us
  // about once a millisecond, each on its own, and a barrier makes both pay for each stall). The
  // drift of step s - 1 is known then; that of step s moves a grain by dt times its drift
  // velocity of step s - 1 plus dt of its acceleration in step s - 1, which is below
  // max_accel while the exact sums are in range (past that the run stops: ExactSum::check).
  // Only where that margin is small next to the skin; otherwise every step ends at a barrier.
  double max_inv_mass = 0.0;
  for (std::size_t i = 0; T > 1 && i < particles.n_owned; ++i)
    max_inv_mass = std::max(max_inv_mass, particles.load[i].inv_mass);
  const double max_accel = std::sqrt(3.0) * kLimitQuanta * sums_.force_quantum * max_inv_mass +
                           std::sqrt(settings.gravity[0] * settings.gravity[0] + settings.gravity[1] * settings.gravity[1] +
                                     settings.gravity[2] * settings.gravity[2]);
  const double accel_reach = dt * dt * max_accel;  // [m]
  const bool lagged = T > 1 && accel_reach < kLagMarginOfSkin * 0.5 * skin;
  sums_.reset(T);
  const std::uint64_t epoch0 = sched_.epoch;
  CpuScheduler::StepReport* reports = sched_.reports.get();
#pragma omp parallel num_threads(T) if (T > 1)
  {
    const int t = omp_get_thread_num();
    // Every thread takes the same decisions from the same values: the shared flags change only
    // in the `single`s below, and the reports of a step are read once all are there.
    auto newest = [&](std::uint64_t epoch) {
      NextDrift all;
      for (int u = 0; u < T; ++u) {
        const CpuScheduler::StepReport& r = reports[u];
        wait_for_epoch(r.epoch, epoch);
        const NextDrift& d = r.step[epoch & 3];
        all.disp2 = std::max(all.disp2, d.disp2);
        all.speed2 = std::max(all.speed2, d.speed2);
      }
      return all;
    };
    bool after_barrier = true;  // the last step ended at a barrier (or none was run)
    for (std::int64_t s = 0; s < n; ++s) {
      const std::uint64_t epoch = epoch0 + 1 + static_cast<std::uint64_t>(s);
      bool rebuild_now = rebuild_pending_ || !list_.matches(particles);
      if (s == 0) {
        rebuild_now |= 4.0 * max_disp2_ > skin * skin;
      } else if (after_barrier) {
        rebuild_now |= 4.0 * newest(epoch - 1).disp2 > skin * skin;
      } else {
        const NextDrift two_back = newest(epoch - 2);
        rebuild_now |= 2.0 * (std::sqrt(two_back.disp2) + dt * std::sqrt(two_back.speed2) + accel_reach) > skin;
      }
      if (rebuild_now) {
#pragma omp barrier
#pragma omp single
        {
          drift_all();
          rebuild();
        }
      }
      NextDrift next;
      sweep_of(record_first && s == 0, !rebuild_now)(this, t, epoch, next);
      CpuScheduler::StepReport& mine = reports[t];
      mine.step[epoch & 3] = next;
      mine.epoch.store(epoch, std::memory_order_release);
      const bool balance_now = T > 1 && (step_ + s + 1) % CpuScheduler::kBalanceSteps == 0;
      // After a rebuild the reports of the steps before it are of the old reference positions.
      after_barrier = !lagged || s == 0 || rebuild_now || balance_now;
      if (after_barrier) {
#pragma omp barrier
      }
      if (balance_now) {
        // Every thread is past the barrier: nobody reads the ranges until the single is done.
#pragma omp single
        sched_.rebalance(particles.size(), list_);
      }
    }
  }
  sched_.epoch = epoch0 + static_cast<std::uint64_t>(n);
  max_disp2_ = 0.0;
  for (int u = 0; u < T; ++u) max_disp2_ = std::max(max_disp2_, reports[u].step[sched_.epoch & 3].disp2);
  recorded_valid_ = record_first && n == 1;
  record_ = false;
  step_ += n;
  time_ = time_origin_ + static_cast<double>(step_ - step_origin_) * settings.dt;
  // Last: the state is that after the n steps, so a caller may look at it or step on.
  sums_.check(step_ - n, step_);
}

void Engine::drift_all() {
  const double dt = settings.dt, h = 0.5 * dt;
  const double g[3] = {settings.gravity[0], settings.gravity[1], settings.gravity[2]};
  ParticleStore& p = particles;
  prepare_grains<true>(p.motion.data(), p.spin.data(), p.load.data(), 0, static_cast<std::uint32_t>(p.size()),
                       static_cast<std::uint32_t>(p.n_owned), h, dt, g);
}

double Engine::predicted_displacement() const {
  const ParticleStore& p = particles;
  if (list_.ref_x.size() < p.n_owned) return 0.0;  // no list yet: a rebuild is due anyway
  const double dt = settings.dt, h = 0.5 * dt;
  const double g[3] = {settings.gravity[0], settings.gravity[1], settings.gravity[2]};
  double worst = 0.0;
  for (std::size_t i = 0; i < p.n_owned; ++i)
    worst = std::max(worst,
                     drift_ahead(p.motion[i], p.load[i], h, dt, g, list_.ref_x[i], list_.ref_y[i], list_.ref_z[i]).offset2);
  return worst;
}

template <class Model, bool Record, bool Drift>
void Engine::sweep(const int t, const std::uint64_t epoch, NextDrift& next) {
  const int T = sched_.ranges();
  ParticleStore& p = particles;
  const double dt = settings.dt, h = 0.5 * dt;
  const double g[3] = {settings.gravity[0], settings.gravity[1], settings.gravity[2]};
  const typename Model::Params pp = Model::make(settings.particle), pw = Model::make(settings.wall);
  const ParamTables<Model> tables = param_tables<Model>(pp, pw);
  const bool mixed = tables.species > 1;
  GrainMotion* __restrict gm = p.motion.data();
  GrainSpin* __restrict gs = p.spin.data();
  GrainLoad* __restrict gl = p.load.data();
  const std::uint32_t* __restrict off = list_.offsets.data();
  const std::uint32_t* __restrict nbr = list_.partners.data();
  const std::uint32_t* __restrict owner = list_.owner.data();
  double* __restrict S = list_.pair_shear.data();
  double* __restrict WS = list_.wall_shear.data();
  const double* __restrict rx = list_.ref_x.data();
  const double* __restrict ry = list_.ref_y.data();
  const double* __restrict rz = list_.ref_z.data();
  const std::size_t ts = static_cast<std::size_t>(t);
  const std::uint32_t b0 = sched_.part_begin[ts], b1 = sched_.part_begin[ts + 1];
  const std::uint32_t own_n = static_cast<std::uint32_t>(p.n_owned);
  // [b0, head_end): grains lower ranges add forces to; [tail_begin, b1): grains with partners in
  // later ranges. Either may be empty; they overlap only in ranges shorter than the pairs' reach.
  const std::uint32_t head_end = sched_.head_end[ts], tail_begin = sched_.tail_begin[ts];
  std::vector<double>& spill_rows = sched_.spill[ts];
  double* __restrict spill = spill_rows.data();
  const double magic_f = 0x1.8p52 * sums_.force_quantum, magic_t = 0x1.8p52 * sums_.torque_quantum;
  const double f_limit = kLimitQuanta * sums_.force_quantum, t_limit = kLimitQuanta * sums_.torque_quantum;
  if constexpr (Record) {
    rec_pairs_[ts] = PairContacts{};
    rec_walls_[ts] = WallContacts{};
    rec_tail_pairs_[ts] = PairContacts{};
    rec_tail_walls_[ts] = WallContacts{};
  }
  // This sweep's own time, for the balance of the ranges (rebalance()): the waits on other
  // threads are not part of it.
  const bool timed = T > 1;  // one thread has nothing to balance
  const auto sweep_start = timed ? std::chrono::steady_clock::now() : std::chrono::steady_clock::time_point{};
  std::chrono::steady_clock::duration waited{0};
  auto wait_for = [&](const std::atomic<std::uint64_t>& flag) {
    if (flag.load(std::memory_order_acquire) >= epoch) return;
    const auto w0 = std::chrono::steady_clock::now();
    wait_for_epoch(flag, epoch);
    waited += std::chrono::steady_clock::now() - w0;
  };
  // The recorded contacts of the tail come after the body's: in owner order, whatever the split.
  PairContacts* rec_p = Record ? &rec_tail_pairs_[ts] : nullptr;
  WallContacts* rec_w = Record ? &rec_tail_walls_[ts] : nullptr;

  // Drift (or, without Drift, only clear the forces of) grains [a, e) of this range.
  auto prepare = [&](std::uint32_t a, std::uint32_t e) { prepare_grains<Drift>(gm, gs, gl, a, e, own_n, h, dt, g); };
  LoadMagnitude load_magnitude;
  // Grains [a, e) have their complete force: the second half kick (not of the ghosts). `shared`:
  // their records were read by other threads in this step (see kick_grains).
  auto kick = [&](std::uint32_t a, std::uint32_t e, bool shared) {
    kick_grains(gm, gs, gl, rx, ry, rz, a, std::min(e, own_n), h, dt, g, shared, next, load_magnitude);
  };

  PairBlock blk;  // ~150 kB of the thread's stack
  std::uint32_t* __restrict blk_i = blk.i;
  std::uint32_t* __restrict blk_j = blk.j;
  std::uint32_t nb = 0;
  // Evaluates the block and adds its forces to the grains in contact order: the owner i is always
  // in this range, the partner j may be in a later one (then into the spill rows).
  auto flush = [&]() __attribute__((always_inline)) {
    // One species: the Params of every contact are pp (or the table's one entry).
    if (mixed) evaluate_pair_block<Model, true>(nb, blk, gm, gs, S, pp, tables.pair, tables.species, dt);
    else evaluate_pair_block<Model, false>(nb, blk, gm, gs, S, tables.pair[0], nullptr, 1, dt);
    // On several threads every contribution is first rounded to a multiple of the quantum, which
    // makes the sums exact.
    add_block_loads(nb, blk, gl, b1, spill, magic_f, magic_t);
    if constexpr (Record) {
      PairContacts& rp = *rec_p;
      // In list order (several species: the kernel sorted the block by species pair).
      std::vector<std::uint32_t> order(nb);
      for (std::uint32_t q = 0; q < nb; ++q) order[q] = q;
      if (mixed) std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return blk.k[a] < blk.k[b]; });
      for (const std::uint32_t q : order) {
        const GrainMotion &a = gm[blk_i[q]], &b = gm[blk_j[q]];
        rp.i.push_back(p.id[blk_i[q]]); rp.j.push_back(p.id[blk_j[q]]);
        rp.force.insert(rp.force.end(), {blk.f[0][q], blk.f[1][q], blk.f[2][q]});
        rp.branch.insert(rp.branch.end(), {a.x - b.x, a.y - b.y, a.z - b.z});
      }
    }
    nb = 0;
  };
  // The pair and wall contacts owned by grains [g0, g1) (wall candidates from *wc on). This and
  // flush are forced inline: GCC outlined one or the other, 3 % of a step at 20k.
  auto contacts = [&](std::uint32_t g0, std::uint32_t g1, std::uint32_t& wc) __attribute__((always_inline)) {
    // The touch test finds the touching candidates among the list entries (branch-free, in fixed
    // sub-chunks whatever grain owns them: a loop per grain of ~4 candidates mispredicts its exit
    // once per grain), then the block is evaluated in SIMD lanes.
    const std::uint32_t k_end = off[g1];
    for (std::uint32_t k0 = off[g0]; k0 < k_end; k0 += kMaxTouch) {
      const std::uint32_t k1 = std::min(k_end, k0 + kMaxTouch);
      if (nb + (k1 - k0) + 8 > kBlock) flush();
      nb = touch_test(k0, k1, off[b1], owner, nbr, gm, S, blk, nb);
    }
    flush();
    wc = wall_contacts<Model>(wc, g1, list_.wall_particle, list_.wall_index.data(), walls.data(), meshes.data(), gm,
                                     gs, gl, WS, tables.wall, tables.wall_materials, dt,
                              magic_f, magic_t, Record ? rec_w : nullptr, p.id.data());
  };

  // 1. The head (which lower ranges' tails reach) drifts first, for them to start on it.
  prepare(b0, head_end);
  sched_.head_ready[t].value.store(epoch, std::memory_order_release);
  // 2. The tail, whose pairs reach into later ranges: drifted, and its contacts evaluated once
  //    those ranges' heads have drifted, so that the spill rows are complete early.
  prepare(std::max(tail_begin, head_end), b1);
  const std::vector<std::uint32_t>& wall_particle = list_.wall_particle;
  std::uint32_t wc_tail = static_cast<std::uint32_t>(
      std::lower_bound(wall_particle.begin() + sched_.wall_begin[ts], wall_particle.begin() + sched_.wall_begin[ts + 1],
                       tail_begin) -
      wall_particle.begin());
  if (tail_begin < b1) {
    for (int u = t + 1; u < T && sched_.part_begin[static_cast<std::size_t>(u)] < sched_.touch_hi[ts]; ++u)
      wait_for(sched_.head_ready[u].value);
    // Not before: the threads those heads belong to read the rows of the last step until they
    // start this one.
    std::fill(spill_rows.begin(), spill_rows.end(), 0.0);
    contacts(tail_begin, b1, wc_tail);
  }
  sched_.spill_ready[t].value.store(epoch, std::memory_order_release);
  if constexpr (Record) {
    rec_p = &rec_pairs_[ts];
    rec_w = &rec_walls_[ts];
  }
  // 3. The body, chunk by chunk: drift ahead to the chunk's partners, contacts, kick behind. Its
  //    pairs stay inside the range (those that leave it belong to the tail).
  //    Ghosts in the body (owned grains anywhere in it may reach them) are cleared first, and the
  //    drift ahead covers the owned partners only.
  const std::uint32_t owned_body_end = std::min(tail_begin, std::max(own_n, head_end));
  if (owned_body_end < tail_begin) prepare(owned_body_end, tail_begin);
  std::uint32_t wc = sched_.wall_begin[ts];
  std::uint32_t prepared = head_end;  // [head_end, prepared) of the body has drifted
  std::uint32_t hi = b0;
  for (std::uint32_t g0 = b0; g0 < tail_begin;) {
    const std::uint32_t g1 = std::min(tail_begin, g0 + kChunk);
    for (std::uint32_t i = g0; i < g1; ++i) {
      std::uint32_t k = off[i + 1];
      while (k > off[i] && nbr[k - 1] >= own_n) --k;  // past the ghost partners (rows are ascending)
      if (k > off[i]) hi = std::max(hi, nbr[k - 1] + 1);
    }
    hi = std::min(std::max(hi, g1), owned_body_end);
    if (hi > prepared) {
      prepare(prepared, hi);
      prepared = hi;
    }
    contacts(g0, g1, wc);
    kick(std::max(g0, head_end), g1, false);
    g0 = g1;
  }
  // 4. The tail's forces are complete once the body has added to them.
  kick(std::max(tail_begin, head_end), b1, false);
  // 5. The head: the lower ranges' spill rows in thread order, then this range's own part.
  if (head_end > b0) {
    for (int u = 0; u < t; ++u) {
      const std::size_t us = static_cast<std::size_t>(u);
      const std::uint32_t s0 = sched_.part_begin[us + 1], s1 = std::min(sched_.touch_hi[us], head_end);
      if (s1 <= std::max(s0, b0)) continue;
      wait_for(sched_.spill_ready[u].value);
    }
    for (std::uint32_t i = b0; i < head_end; ++i) {
      GrainLoad& l = gl[i];
      double f[8] = {0, 0, 0, 0, 0, 0, 0, 0};
      for (int u = 0; u < t; ++u) {
        const std::size_t us = static_cast<std::size_t>(u);
        const std::uint32_t s0 = sched_.part_begin[us + 1];
        if (i < s0 || i >= sched_.touch_hi[us]) continue;
        const double* row = sched_.spill[us].data() + 8 * static_cast<std::size_t>(i - s0);
        for (int c = 0; c < 8; ++c) f[c] += row[c];
      }
      l.fx = f[0] + l.fx; l.fy = f[1] + l.fy; l.fz = f[2] + l.fz;
      l.tx = f[4] + l.tx; l.ty = f[5] + l.ty; l.tz = f[6] + l.tz;
    }
    kick(b0, head_end, true);
  }
  if (!load_magnitude.within(f_limit, t_limit)) sums_.out_of_range[ts] = 1;
  if (timed) {
    CpuScheduler::ThreadClock& clock = sched_.thread_clock[ts];
    clock.busy += std::chrono::duration<double>(std::chrono::steady_clock::now() - sweep_start - waited).count();
    clock.work += sched_.work_prefix[b1] - sched_.work_prefix[b0];
  }
}

}  // namespace hourglass::dem
