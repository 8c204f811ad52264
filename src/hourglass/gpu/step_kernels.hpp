#pragma once
// The device engine's kernels: each a HOURGLASS_HD functor over one grain index, launched by CUDA
// on the device (cuda_exec.cuh) and by a serial loop in host emulation (host_exec.hpp). They read
// raw arrays (DeviceView) and write only the grain they are given, so the launch order is free.
//
// Bits: every pair is evaluated by both of its grains' threads in one orientation, the lower index
// as `i` (the CPU's half list has the same orientation), so both get the same force and the same
// spring; every contribution is rounded to the exact-sum quantum (dem/exact_sum.hpp) before it is
// added, so a grain's sum is the same in any order: the CPU engine's bits on several threads.
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "hourglass/core/host_device.hpp"
#include "hourglass/dem/contact/models.hpp"
#include "hourglass/dem/integrator.hpp"
#include "hourglass/dem/particles.hpp"
#include "hourglass/dem/wall_curvature.hpp"
#include "hourglass/dem/wall_touch.hpp"
#include "hourglass/dem/walls.hpp"

namespace hourglass::gpu {

using dem::GrainLoad;
using dem::GrainMotion;
using dem::GrainSpin;
using dem::kHistoryWidth;

inline constexpr std::uint32_t kNone = 0xffffffffu;
// Walls a grain may have as candidates (a bit each).
inline constexpr int kMaxWalls = 32;

// Where the cell grid lies: the CPU list's grid (dem/neighbor_list.cpp), the same cells in the
// same order, so that the sort by cell gives the same grain order as on the CPU.
struct CellGrid {
  int dims[3];
  double lo[3], width[3];
  int axis[3];  // slowest-varying first
  HOURGLASS_HD int coord(double v, int k) const {
    const int c = static_cast<int>(std::floor((v - lo[k]) / width[k]));
    return c < 0 ? 0 : (c > dims[k] - 1 ? dims[k] - 1 : c);
  }
  HOURGLASS_HD std::uint32_t key(int cx, int cy, int cz) const {
    const int c[3] = {cx, cy, cz};
    return static_cast<std::uint32_t>((static_cast<std::uint64_t>(c[axis[0]]) * static_cast<std::uint64_t>(dims[axis[1]]) +
                                       static_cast<std::uint64_t>(c[axis[1]])) *
                                          static_cast<std::uint64_t>(dims[axis[2]]) +
                                      static_cast<std::uint64_t>(c[axis[2]]));
  }
};

// What a step's kicks tell, reduced over the grains as it goes: the largest squared displacement
// of the next drift and its largest squared speed (as bit patterns: for doubles >= 0 the integer
// order is the order of the values), and whether some grain's load left the range of exact sums.
struct StepReport {
  unsigned long long disp2_bits, speed2_bits;
  unsigned int out_of_range;
};

HOURGLASS_HD_INLINE unsigned long long bits_of(double v) {
#if defined(__CUDA_ARCH__)
  return static_cast<unsigned long long>(__double_as_longlong(v));
#else
  return std::bit_cast<unsigned long long>(v);
#endif
}

HOURGLASS_HD_INLINE void report_max(unsigned long long* to, double v) {
  const unsigned long long bits = bits_of(v);
#if defined(__CUDA_ARCH__)
  atomicMax(to, bits);
#else
  if (bits > *to) *to = bits;
#endif
}

HOURGLASS_HD_INLINE void report_flag(unsigned int* to) {
#if defined(__CUDA_ARCH__)
  atomicOr(to, 1u);
#else
  *to = 1u;
#endif
}

// Everything a kernel reads: device (or host-emulation) arrays and the step's constants.
template <class Model>
struct DeviceView {
  std::uint32_t n = 0;  // grains (all owned: the device engine has no ghosts)
  GrainMotion* motion = nullptr;
  GrainSpin* spin = nullptr;
  GrainLoad* load = nullptr;
  double* ref = nullptr;  // 3 per grain: positions at the last list build
  // Full neighbour list (each pair in both grains' rows), CSR; kHistoryWidth doubles per entry.
  const std::uint32_t* offsets = nullptr;
  const std::uint32_t* partners = nullptr;
  double* spring = nullptr;
  // Wall candidates as a bit mask per grain; kHistoryWidth doubles per (grain, wall).
  const std::uint32_t* wall_mask = nullptr;
  double* wall_spring = nullptr;
  const dem::Wall* walls = nullptr;
  int n_walls = 0;
  typename Model::Params pp{}, pw{};
  double dt = 0.0, h = 0.0, g[3] = {0, 0, 0};
  double magic_f = 0.0, magic_t = 0.0, f_limit = 0.0, t_limit = 0.0;
  StepReport* report = nullptr;  // one, zeroed before the kicks
};

HOURGLASS_HD_INLINE double quantized(double x, double magic) { return (x + magic) - magic; }

// First half kick and drift, forces cleared (Drift), or only the forces cleared.
template <class Model, bool Drift>
struct PrepareKernel {
  DeviceView<Model> v;
  HOURGLASS_HD void operator()(std::uint32_t i) const {
    if constexpr (Drift) dem::drift_grain(v.motion[i], v.spin[i], v.load[i], v.h, v.dt, v.g);
    else dem::clear_load(v.load[i]);
  }
};

// The contacts of grain i: its pairs (both orientations' grains compute the same contact) and its
// walls, summed exactly into its load. Springs of listed pairs and walls that do not touch are
// cleared, as on the CPU (a pair's spring lives only while it touches, so the list's rebuild
// cadence cannot change it).
template <class Model>
struct ForceKernel {
  DeviceView<Model> v;
  HOURGLASS_HD void operator()(std::uint32_t i) const {
    constexpr int H = Model::kHistory;
    const GrainMotion& mi = v.motion[i];
    double f[3] = {0.0, 0.0, 0.0}, t[3] = {0.0, 0.0, 0.0};
    for (std::uint32_t k = v.offsets[i]; k < v.offsets[i + 1]; ++k) {
      const std::uint32_t j = v.partners[k];
      const bool own = i < j;  // i is the pair's lower index
      const std::uint32_t lo = own ? i : j, hi = own ? j : i;
      const GrainMotion &a = v.motion[lo], &b = v.motion[hi];
      double* s = v.spring + kHistoryWidth * static_cast<std::size_t>(k);
      const double dx = a.x - b.x, dy = a.y - b.y, dz = a.z - b.z;
      const double rs = a.radius + b.radius;
      const double d2 = dx * dx + dy * dy + dz * dz;
      if (!(d2 < rs * rs)) {
        for (int c = 0; c < kHistoryWidth; ++c) s[c] *= 0.0;  // the CPU's touch test: s * keep
        continue;
      }
      const GrainSpin &sa = v.spin[lo], &sb = v.spin[hi];
      const double dist = std::sqrt(d2);
      const double inv = 1.0 / dist;
      double hist[H > 0 ? H : 1];
      for (int c = 0; c < H; ++c) hist[c] = s[c];
      const dem::ContactInput in{dx * inv, dy * inv, dz * inv, rs - dist, a.radius, b.radius, a.radius * b.radius / rs,
                                 a.mass * b.mass / (a.mass + b.mass), a.vx - b.vx, a.vy - b.vy, a.vz - b.vz,
                                 sa.wx, sa.wy, sa.wz, sb.wx, sb.wy, sb.wz, v.dt};
      const dem::ContactOutput c = Model::evaluate(v.pp, in, hist);
      for (int e = 0; e < H; ++e) s[e] = hist[e];
      const double qf[3] = {quantized(c.fx, v.magic_f), quantized(c.fy, v.magic_f), quantized(c.fz, v.magic_f)};
      if (own) {
        f[0] += qf[0]; f[1] += qf[1]; f[2] += qf[2];
        t[0] += quantized(c.tix, v.magic_t); t[1] += quantized(c.tiy, v.magic_t); t[2] += quantized(c.tiz, v.magic_t);
      } else {
        f[0] -= qf[0]; f[1] -= qf[1]; f[2] -= qf[2];
        t[0] += quantized(c.tjx, v.magic_t); t[1] += quantized(c.tjy, v.magic_t); t[2] += quantized(c.tjz, v.magic_t);
      }
    }
    const GrainSpin& si = v.spin[i];
    const std::uint32_t mask = v.wall_mask[i];
    for (int w = 0; w < v.n_walls; ++w) {
      if (!((mask >> w) & 1u)) continue;
      const dem::Wall& wall = v.walls[w];
      double* s = v.wall_spring + kHistoryWidth * (static_cast<std::size_t>(i) * static_cast<std::size_t>(v.n_walls) +
                                                   static_cast<std::size_t>(w));
      const double ri = mi.radius;
      dem::WallTouch tw;
      if (!dem::wall_touch<H>(wall, mi.x, mi.y, mi.z, ri, s, tw)) continue;
      const dem::ContactInput in{tw.nx, tw.ny, tw.nz, ri - tw.dist, ri, 0.0,
                                 dem::wall_r_eff(ri, dem::wall_curvature(wall)), mi.mass, mi.vx, mi.vy, mi.vz,
                                 si.wx, si.wy, si.wz, 0.0, 0.0, 0.0, v.dt};
      const dem::ContactOutput c = Model::evaluate(dem::params_on_wall(v.pw, wall), in, s);
      f[0] += quantized(c.fx, v.magic_f); f[1] += quantized(c.fy, v.magic_f); f[2] += quantized(c.fz, v.magic_f);
      t[0] += quantized(c.tix, v.magic_t); t[1] += quantized(c.tiy, v.magic_t); t[2] += quantized(c.tiz, v.magic_t);
    }
    GrainLoad& l = v.load[i];
    l.fx = f[0]; l.fy = f[1]; l.fz = f[2];
    l.tx = t[0]; l.ty = t[1]; l.tz = t[2];
  }
};

// Second half kick, what the next drift will do, and the range check of the exact sums.
template <class Model>
struct KickKernel {
  DeviceView<Model> v;
  HOURGLASS_HD void operator()(std::uint32_t i) const {
    const GrainLoad& l = v.load[i];
    const double af = l.fx < 0 ? -l.fx : l.fx, bf = l.fy < 0 ? -l.fy : l.fy, cf = l.fz < 0 ? -l.fz : l.fz;
    const double at = l.tx < 0 ? -l.tx : l.tx, bt = l.ty < 0 ? -l.ty : l.ty, ct = l.tz < 0 ? -l.tz : l.tz;
    // NaN fails every compare, as it fails the CPU's check.
    const bool ok = af < v.f_limit && bf < v.f_limit && cf < v.f_limit && at < v.t_limit && bt < v.t_limit &&
                    ct < v.t_limit;
    if (!ok) report_flag(&v.report->out_of_range);
    const double* r = v.ref + 3 * static_cast<std::size_t>(i);
    const dem::NextDrift d = dem::kick_grain<true>(v.motion[i], v.spin[i], l, v.h, v.dt, v.g, r[0], r[1], r[2]);
    report_max(&v.report->disp2_bits, d.disp2);
    report_max(&v.report->speed2_bits, d.speed2);
  }
};

// What drift_grain would do, without doing it (the rebuild test at the start of a run).
template <class Model>
struct PredictKernel {
  DeviceView<Model> v;
  HOURGLASS_HD void operator()(std::uint32_t i) const {
    const double* r = v.ref + 3 * static_cast<std::size_t>(i);
    report_max(&v.report->disp2_bits, dem::drift_ahead(v.motion[i], v.load[i], v.h, v.dt, v.g, r[0], r[1], r[2]).offset2);
  }
};

}  // namespace hourglass::gpu
