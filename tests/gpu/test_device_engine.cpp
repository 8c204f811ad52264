// The device engine's algorithm in host emulation (the same kernels, a serial loop over the index)
// against the CPU engine on one and two threads (exact sums): the same bits after many steps, list
// rebuilds, contacts made and broken, for the linear law and Hertz-Mindlin with rolling.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <string>

#include "flowing_box.hpp"
#include "hourglass/gpu/device_engine.hpp"

namespace hd = hourglass::dem;
namespace hg = hourglass::gpu;

namespace {

hd::EngineState cpu_run(bool hertz, const std::vector<std::int64_t>& chunks, int threads = 2) {
  hd::Engine e = hg::test::flowing_box(hertz);
  e.set_threads(threads);
  for (const std::int64_t n : chunks) e.run(n);
  return e.export_state();
}

hd::EngineState device_run(bool hertz, const std::vector<std::int64_t>& chunks, std::int64_t* rebuilds = nullptr) {
  hd::Engine e = hg::test::flowing_box(hertz);
  hg::DeviceEngine d(e.settings, hg::Backend::host_emulation);
  d.load(e.export_state(), e.walls);
  for (const std::int64_t n : chunks) d.run(n);
  if (rebuilds) *rebuilds = d.rebuild_count();
  return d.state();
}

void expect_same_bits(const hd::EngineState& a, const hd::EngineState& b, const std::string& where) {
  ASSERT_EQ(a.step, b.step) << where;
  ASSERT_EQ(a.particles.id, b.particles.id) << where;  // the same cell sort: the same order
  for (int f = 0; f < hd::ParticleStore::kFieldCount; ++f)
    ASSERT_EQ(a.particles.column(f), b.particles.column(f)) << hd::ParticleStore::kFieldNames[f] << ", " << where;
  ASSERT_EQ(a.offsets, b.offsets) << where;
  ASSERT_EQ(a.partners, b.partners) << where;
  ASSERT_EQ(a.pair_shear, b.pair_shear) << where;
  ASSERT_EQ(a.wall_particle, b.wall_particle) << where;
  ASSERT_EQ(a.wall_shear, b.wall_shear) << where;
}

// What makes the comparison worth having: grains moved through contacts, springs were loaded, the
// list was rebuilt.
void expect_flowing(const hd::EngineState& s, std::int64_t rebuilds) {
  EXPECT_GE(rebuilds, 3);
  double spring = 0.0;
  for (const double v : s.pair_shear) spring = std::max(spring, std::abs(v));
  EXPECT_GT(spring, 1e-7);
  std::size_t touching = 0, on_walls = 0;
  for (std::size_t k = 0; k < s.pair_shear.size(); k += hd::kHistoryWidth) touching += s.pair_shear[k] != 0.0;
  for (std::size_t k = 0; k < s.wall_shear.size(); k += hd::kHistoryWidth) on_walls += s.wall_shear[k] != 0.0;
  std::size_t geo = 0;
  for (std::size_t i = 0; i < s.particles.size(); ++i)
    for (std::uint32_t k = s.offsets[i]; k < s.offsets[i + 1]; ++k) {
      const std::size_t j = s.partners[k];
      const double dx = s.particles.x(i) - s.particles.x(j), dy = s.particles.y(i) - s.particles.y(j), dz = s.particles.z(i) - s.particles.z(j);
      const double rs = s.particles.radius(i) + s.particles.radius(j);
      geo += dx * dx + dy * dy + dz * dz < rs * rs;
    }
  // A listed pair has a spring exactly while it touches (cleared when it does not, as on the CPU).
  EXPECT_EQ(touching, geo);
  EXPECT_GT(4 * touching, s.particles.size());
  EXPECT_GE(on_walls, 10u);
  std::cout << s.particles.size() << " grains, " << touching << " pairs and " << on_walls << " wall contacts with a spring, "
            << rebuilds << " list builds\n";
}

// The device run in `chunks` of steps against the CPU engine's on 1 and 2 threads, bit for bit.
void expect_cpu_bits_on_one_and_two_threads(bool hertz, const std::vector<std::int64_t>& chunks,
                                            const std::string& label) {
  std::int64_t rebuilds = 0;
  const hd::EngineState dev = device_run(hertz, chunks, &rebuilds);
  for (const int threads : {1, 2})
    expect_same_bits(dev, cpu_run(hertz, chunks, threads), label + ", 1500 steps, " + std::to_string(threads) + " threads");
  expect_flowing(dev, rebuilds);
}

}  // namespace

TEST(DeviceEngineHost, LinearLawSameBitsAsTheCpuEngineOnOneAndTwoThreads) {
  expect_cpu_bits_on_one_and_two_threads(false, {1, 600, 899}, "linear");
}

TEST(DeviceEngineHost, HertzMindlinWithRollingSameBitsAsTheCpuEngineOnOneAndTwoThreads) {
  expect_cpu_bits_on_one_and_two_threads(true, {500, 1000}, "Hertz-Mindlin");
}

TEST(DeviceEngineHost, SameBitsRunToRunAndAfterAHandOverToTheCpuEngine) {
  const hd::EngineState a = device_run(false, {900});
  const hd::EngineState b = device_run(false, {900});
  expect_same_bits(a, b, "run to run");
  // The device's state taken over by a CPU engine, which goes on as if it had run all along.
  hd::Engine e = hg::test::flowing_box(false);
  e.set_threads(2);
  e.import_state(a);
  e.run(300);
  const hd::EngineState cpu = cpu_run(false, {900, 300});
  expect_same_bits(e.export_state(), cpu, "900 steps on the device, 300 on the CPU");
}

// Asking for the CUDA backend gives one where a device is present, and otherwise an error saying
// why (no device, or a build without CUDA).
TEST(DeviceEngineHost, AskingForCudaGivesItOrSaysWhy) {
  hd::EngineSettings s;
  if (hg::cuda_device_count() > 0) {
    EXPECT_NO_THROW(hg::DeviceEngine(s, hg::Backend::cuda));
    return;
  }
  try {
    hg::DeviceEngine d(s, hg::Backend::cuda);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(hg::cuda_built() ? "no CUDA device" : "no CUDA backend"), std::string::npos) << what;
  }
}
