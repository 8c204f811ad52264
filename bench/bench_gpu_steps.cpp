// The device engine's benchmarks (bench/README.md, "GPU"; scripts/device_check.sh runs them):
//   bench_gpu_steps rate CONFIG GRAINS STEPS BACKEND [THREADS]
//     a packed column (simple cubic lattice, neighbours pressed by 1e-8 m: ~1 N, a grain's weight) of
//     GRAINS grains in CONFIG's silo, outlet open; one step builds the list and the first forces,
//     then STEPS steps are timed: the loop rate in particle-steps/s. BACKEND: cuda, host (the host
//     emulation) or cpu (the CPU engine on THREADS threads).
//   bench_gpu_steps compare CONFIG GRAINS STEPS BACKEND THREADS
//     the same column released with random velocities (0.1 m/s, downward 1 m/s: flowing through
//     the outlet and into one another), STEPS steps on BACKEND and on the CPU engine on THREADS
//     threads (exact sums): how many values differ, the largest position difference, the same
//     grain order or not.
// Each prints one JSON object on stdout.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "hourglass/core/rng.hpp"
#include "hourglass/dem/silo_config.hpp"
#include "hourglass/dem/simulation.hpp"
#include "hourglass/gpu/device_engine.hpp"
#include "hourglass/io/config.hpp"

namespace hd = hourglass::dem;
namespace hg = hourglass::gpu;

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// GRAINS grains on a square lattice in the cylinder, layer above layer from the floor; flowing:
// random velocities. The outlet (wall 0) is open.
void packed_column(hd::SiloSimulation& sim, const hd::SiloConfig& c, long grains, bool flowing) {
  hd::Engine& e = sim.engine();
  const double r = c.radius, R = c.silo_radius - r;
  const double d = 2.0 * r - 1e-8;  // every lattice neighbour touches from the start
  const double mass = c.density * 4.0 / 3.0 * M_PI * r * r * r;
  hourglass::Rng rng(c.seed);
  const int side = static_cast<int>(std::floor(R / d));  // lattice points per half axis
  long id = 0;
  for (int layer = 0; id < grains; ++layer) {
    const double z = r + layer * d;
    if (z > c.height - r) throw std::runtime_error("the column does not fit in the silo's height");
    for (int a = -side; a <= side && id < grains; ++a)
      for (int b = -side; b <= side && id < grains; ++b) {
        const double x = a * d, y = b * d;
        if (x * x + y * y > R * R) continue;
        e.particles.add(id, x, y, z, r, mass);
        if (flowing) {
          const std::size_t i = e.particles.size() - 1;
          e.particles.vx(i) = rng.uniform(-0.1, 0.1);
          e.particles.vy(i) = rng.uniform(-0.1, 0.1);
          e.particles.vz(i) = -1.0 + rng.uniform(-0.1, 0.1);
        }
        ++id;
      }
  }
  e.walls[0].open = true;
  e.particles_changed();
}

hg::Backend backend_of(const std::string& b) {
  if (b == "cuda") return hg::Backend::cuda;
  if (b == "host") return hg::Backend::host_emulation;
  throw std::runtime_error("backend must be cuda, host or cpu: " + b);
}

std::string device_name(const std::string& backend) {
  if (backend == "cuda") return hg::cuda_device_name();
  return backend == "host" ? "host emulation" : "CPU";
}

int rate(const hd::SiloConfig& c, long grains, long steps, const std::string& backend, int threads) {
  hd::SiloSimulation sim(c, threads);
  packed_column(sim, c, grains, false);
  hd::Engine& e = sim.engine();
  double seconds = 0.0;
  std::int64_t rebuilds = 0;
  // One warm-up step (the first list build and forces), then `steps` timed; either engine.
  auto timed_steps = [&](auto& engine) {
    engine.run(1);
    const std::int64_t b0 = engine.rebuild_count();
    const auto t0 = std::chrono::steady_clock::now();
    engine.run(steps);
    seconds = seconds_since(t0);
    rebuilds = engine.rebuild_count() - b0;
  };
  if (backend == "cpu") {
    timed_steps(e);
  } else {
    hg::DeviceEngine dev(e.settings, backend_of(backend));
    dev.load(e.export_state(), e.walls);
    timed_steps(dev);
    e.import_state(dev.state());
  }
  std::printf("{\"mode\": \"rate\", \"backend\": \"%s\", \"device\": \"%s\", \"threads\": %d, \"grains\": %ld, "
              "\"steps\": %ld, \"dt\": %g, \"seconds\": %.6f, \"particle_steps_per_s\": %.6e, \"list_builds\": %lld, "
              "\"contacts\": %zu}\n",
              backend.c_str(), device_name(backend).c_str(), threads, grains, steps, c.dt, seconds,
              static_cast<double>(grains) * static_cast<double>(steps) / seconds, static_cast<long long>(rebuilds),
              e.contact_count());
  return 0;
}

int compare(const hd::SiloConfig& c, long grains, long steps, const std::string& backend, int threads) {
  hd::SiloSimulation cpu_sim(c, threads), dev_sim(c, threads);
  packed_column(cpu_sim, c, grains, true);
  packed_column(dev_sim, c, grains, true);
  hd::Engine& cpu = cpu_sim.engine();
  auto t0 = std::chrono::steady_clock::now();
  cpu.run(steps);
  const double cpu_seconds = seconds_since(t0);
  hd::Engine& host = dev_sim.engine();
  hg::DeviceEngine dev(host.settings, backend_of(backend));
  dev.load(host.export_state(), host.walls);
  t0 = std::chrono::steady_clock::now();
  dev.run(steps);
  const double dev_seconds = seconds_since(t0);
  const hd::EngineState a = dev.state(), b = cpu.export_state();
  const bool same_order = a.particles.id == b.particles.id;
  // Values compared by grain id (the orders may differ if the sorts did).
  std::vector<std::size_t> at(a.particles.size());
  for (std::size_t i = 0; i < a.particles.size(); ++i) at[static_cast<std::size_t>(a.particles.id[i])] = i;
  std::size_t differ = 0;
  double max_dx = 0.0, max_rel = 0.0;
  for (int f = 0; f < hd::ParticleStore::kFieldCount; ++f)
    for (std::size_t j = 0; j < b.particles.size(); ++j) {
      const std::size_t i = at[static_cast<std::size_t>(b.particles.id[j])];
      const double x = a.particles.field(f, i), y = b.particles.field(f, j);
      if (x == y) continue;
      ++differ;
      max_rel = std::max(max_rel, std::abs(x - y) / std::max(std::abs(y), 1e-300));
      if (f < 3) max_dx = std::max(max_dx, std::abs(x - y));
    }
  std::printf("{\"mode\": \"compare\", \"backend\": \"%s\", \"device\": \"%s\", \"cpu_threads\": %d, \"grains\": %ld, "
              "\"steps\": %ld, \"same_order\": %s, \"values_differ\": %zu, \"values\": %zu, \"max_position_difference_m\": "
              "%.3e, \"max_relative_difference\": %.3e, \"cpu_seconds\": %.3f, \"device_seconds\": %.3f, "
              "\"device_list_builds\": %lld, \"cpu_list_builds\": %lld}\n",
              backend.c_str(), device_name(backend).c_str(), threads, grains, steps, same_order ? "true" : "false",
              differ, static_cast<std::size_t>(hd::ParticleStore::kFieldCount) * b.particles.size(), max_dx, max_rel,
              cpu_seconds, dev_seconds, static_cast<long long>(dev.rebuild_count()),
              static_cast<long long>(cpu.rebuild_count()));
  return differ == 0 ? 0 : 3;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 6) {
    std::fprintf(stderr,
                 "usage: bench_gpu_steps rate CONFIG GRAINS STEPS cuda|host|cpu [THREADS]\n"
                 "       bench_gpu_steps compare CONFIG GRAINS STEPS cuda|host THREADS\n");
    return 2;
  }
  try {
    const std::string mode = argv[1];
    const hd::SiloConfig config = hd::parse_silo_config(hourglass::ConfigFile::load(argv[2]));
    const long grains = std::atol(argv[3]), steps = std::atol(argv[4]);
    const std::string backend = argv[5];
    const int threads = argc > 6 ? std::atoi(argv[6]) : 2;
    if (grains <= 0 || steps <= 0 || threads <= 0) throw std::runtime_error("GRAINS, STEPS and THREADS must be positive");
    if (mode == "rate") return rate(config, grains, steps, backend, threads);
    if (mode == "compare") return compare(config, grains, steps, backend, threads);
    throw std::runtime_error("mode must be rate or compare: " + mode);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_gpu_steps: %s\n", e.what());
    return 1;
  }
}
