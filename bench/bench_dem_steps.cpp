// Steps a prepared silo state on command, so that two builds can be timed in alternation on a
// machine whose speed drifts from one minute to the next (bench/ab_steps.py drives two of these):
//   bench_dem_steps CONFIG [THREADS]
// sets the run up as `hourglass run CONFIG` does (typically `initial.state` names a prepared
// checkpoint), then reads one number N per line on stdin, advances the engine N steps (no
// re-insertion, logging or output: the grains' loop alone) and prints the seconds it took and the
// particle-steps per second. EOF ends it.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <string>

#include "hourglass/dem/silo_config.hpp"
#include "hourglass/dem/simulation.hpp"
#include "hourglass/io/config.hpp"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: bench_dem_steps CONFIG [THREADS]\n");
    return 2;
  }
  try {
    const int threads = argc > 2 ? std::atoi(argv[2]) : 1;
    const hourglass::dem::SiloConfig config =
        hourglass::dem::parse_silo_config(hourglass::ConfigFile::load(argv[1]));
    hourglass::dem::SiloSimulation sim(config, threads);
    sim.initialize();
    hourglass::dem::Engine& engine = sim.engine();
    engine.run(1);  // the first step builds the list and the first forces
    std::printf("ready %zu grains, %d threads\n", engine.particles.size(), threads);
    for (const auto& sh : engine.thread_shares())
      std::fprintf(stderr, "thread share: %zu grains, %zu list entries, %zu touching, %zu wall candidates\n", sh.grains,
                   sh.candidates, sh.contacts, sh.wall_candidates);
    std::fflush(stdout);
    std::string line;
    while (std::getline(std::cin, line)) {
      const long steps = std::atol(line.c_str());
      if (steps <= 0) continue;
      const auto t0 = std::chrono::steady_clock::now();
      const std::int64_t builds = engine.rebuild_count();
      engine.run(steps);
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::printf("%.6f s %.4e particle-steps/s %lld list rebuilds\n", s,
                  static_cast<double>(engine.particles.size()) * static_cast<double>(steps) / s,
                  static_cast<long long>(engine.rebuild_count() - builds));
      std::fflush(stdout);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_dem_steps: %s\n", e.what());
    return 1;
  }
  return 0;
}
