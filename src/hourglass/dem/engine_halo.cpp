#include <algorithm>

#include <omp.h>

#include "hourglass/dem/engine.hpp"

// The step as one domain of a decomposition (halo.hpp). Unlike run()'s fused sweep, the ghosts
// need their owners' drifted positions before any force: each step drifts every owned grain
// (drift_all: the fused drift's own operations), exchanges the ghosts, then sweeps for forces and
// the second half kick only. The sums are always exact (the quanta from the largest radius of all
// domains) and a pair evaluates to the same bits in either orientation (contact/model.hpp), so a
// grain's force is the same sum of the same numbers however the grains are split: the same bits
// on any number of domains and threads. The rebuild is decided before each step from the largest
// predicted drift of all domains, so all rebuild together.

namespace hourglass::dem {

void Engine::halo_rebuild() {
  Halo& halo = *halo_;
  const std::vector<std::uint32_t> leaving = halo.plan_migration(particles);
  std::vector<GrainHistory> out;
  if (list_.matches(particles)) out = list_.pack_many(particles, leaving);
  else for (std::uint32_t i : leaving) out.push_back(GrainHistory{particles.id[i], {}, {}, {}, {}, {}});
  capture_history();  // the springs of the contacts that stay, by id (ghosts' included)
  const std::vector<GrainHistory> arrived = halo.migrate(particles, out);
  quanta_rmax_ = halo.max_all(particles.max_radius());
  rebuild();
  list_.unpack_many(particles, arrived);
  halo.ghosts_placed(particles);
}

void Engine::run_halo(std::int64_t n) {
  ensure_ready();
  if (n <= 0) return;
  Halo& halo = *halo_;
  const int T = sched_.ranges();
  const bool record_first = record_;
  if (record_first) clear_records(T);
  const double skin = settings.skin;
  sums_.reset(T);
  double disp2 = halo.max_all(predicted_displacement());
  // Grains changed by hand since the last call: only before the first step (a rebuild keeps the
  // list matching), so that a step meets the other domains once (the drift's maximum) besides the
  // ghost exchange.
  bool pending = halo.any_all(rebuild_pending_ || !list_.matches(particles));
  std::vector<NextDrift> next(static_cast<std::size_t>(T));
  for (std::int64_t s = 0; s < n; ++s) {
    const bool rebuild_now = pending || 4.0 * disp2 > skin * skin;
    pending = false;
    drift_all();
    if (rebuild_now) halo_rebuild();
    else halo.update_ghosts(particles);
    const int threads = sched_.ranges();
    if (static_cast<int>(next.size()) != threads) next.resize(static_cast<std::size_t>(threads));
    if (static_cast<int>(sums_.out_of_range.size()) < threads) sums_.out_of_range.resize(static_cast<std::size_t>(threads), 0);
    const std::uint64_t epoch = ++sched_.epoch;
    const SweepFn step_sweep = sweep_of(record_first && s == 0, false);
#pragma omp parallel num_threads(threads) if (threads > 1)
    {
      const int t = omp_get_thread_num();
      next[static_cast<std::size_t>(t)] = NextDrift{};
      step_sweep(this, t, epoch, next[static_cast<std::size_t>(t)]);
    }
    double local = 0.0;
    for (const NextDrift& d : next) local = std::max(local, d.disp2);
    disp2 = halo.max_all(local);
    if (threads > 1 && (step_ + s + 1) % CpuScheduler::kBalanceSteps == 0) sched_.rebalance(particles.size(), list_);
  }
  max_disp2_ = disp2;
  if (halo.any_all(std::find(sums_.out_of_range.begin(), sums_.out_of_range.end(), 1) != sums_.out_of_range.end()))
    sums_.out_of_range.assign(sums_.out_of_range.size(), 1);  // every domain stops alike
  recorded_valid_ = record_first && n == 1;
  record_ = false;
  step_ += n;
  time_ = time_origin_ + static_cast<double>(step_ - step_origin_) * settings.dt;
  // Last, as in run(): after an error the state, step and time are those after the n steps.
  sums_.check(step_ - n, step_);
}

}  // namespace hourglass::dem
