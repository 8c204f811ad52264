#pragma once
// The second half kick of a run of grains (the sweep's kick behind each chunk), with the range check
// of the exact sums on their loads. Internal to engine_step.cpp.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>

#include "hourglass/dem/integrator.hpp"
#include "hourglass/dem/simd.hpp"

namespace hourglass::dem {
namespace {

// How many grains ahead the kick of a head asks for their records (kick_grains).
constexpr std::uint32_t kSharedKickAhead = 32;

// The largest magnitudes of the forces and torques of the grains seen, for the check that their
// sums stayed in the range where they are exact. As bit patterns: for doubles without sign the
// integer order is the order of the values, with infinity and NaN above all finite ones (so they
// fail the check too); 3 vector operations per grain on the whole 64-byte record (lane 3, 1/m, and
// lane 7, 1/I, are not checked), where 6 compares and branches cost 3-3.5 % of a one-thread step with
// exact sums forced on.
class LoadMagnitude {
 public:
  void add(const GrainLoad& l) {
#if HOURGLASS_DEM_AVX512
    const __m512i magnitude = _mm512_set1_epi64(0x7fffffffffffffffLL);
    // maskz (lanes 3 and 7 kept at zero): GCC 12 warns on the unmasked forms' pass-through.
    max_ = _mm512_maskz_max_epu64(0x77, max_, _mm512_maskz_and_epi64(0x77, _mm512_load_si512(&l.fx), magnitude));
#else
    const double f[6] = {l.fx, l.fy, l.fz, l.tx, l.ty, l.tz};
    for (int c = 0; c < 6; ++c) max_[c] = std::max(max_[c], std::bit_cast<std::uint64_t>(std::abs(f[c])));
#endif
  }
  // Whether every force component seen is below f_limit and every torque component below t_limit.
  bool within(double f_limit, double t_limit) const {
    std::uint64_t m[6];
#if HOURGLASS_DEM_AVX512
    alignas(64) std::uint64_t lanes[8];
    _mm512_store_si512(lanes, max_);
    for (int c = 0; c < 3; ++c) { m[c] = lanes[c]; m[3 + c] = lanes[4 + c]; }  // lane 3: 1/m; lane 7: 1/I
#else
    for (int c = 0; c < 6; ++c) m[c] = max_[c];
#endif
    const std::uint64_t lf = std::bit_cast<std::uint64_t>(f_limit), lt = std::bit_cast<std::uint64_t>(t_limit);
    return m[0] < lf && m[1] < lf && m[2] < lf && m[3] < lt && m[4] < lt && m[5] < lt;
  }

 private:
#if HOURGLASS_DEM_AVX512
  __m512i max_ = _mm512_setzero_si512();
#else
  std::uint64_t max_[6] = {0, 0, 0, 0, 0, 0};
#endif
};

// The second half kick of grains [a, e), and what it tells of their next drift (the largest into
// `next`, and the squared drift speed) and of their loads' magnitudes (the exact sums' range). One
// copy for every sweep, as for the pair kernel: a grain must get the same bits whichever part of
// a range it is in (HOURGLASS_DEM_ONE_COPY). The maxima are carried in locals: through the
// caller's memory each grain's maximum waited for the store of the one before (4-5 % of a
// one-thread step). `shared`: the records were read by other threads in this step (a head, read
// by the lower ranges' tails), and each store would wait until their copies are dropped; they are
// asked for ahead (a head's kick took 53 cycles a grain, ~30 with that).
[[HOURGLASS_DEM_ONE_COPY]] inline void kick_grains(GrainMotion* __restrict gm, GrainSpin* __restrict gs, const GrainLoad* __restrict gl,
                                   const double* rx, const double* ry, const double* rz, std::uint32_t a, std::uint32_t e,
                                   double h, double dt, const double (&g)[3], bool shared, NextDrift& next,
                                   LoadMagnitude& magnitude) {
  double worst = next.disp2, speed2 = next.speed2;
  LoadMagnitude m = magnitude;
  for (std::uint32_t i = a; i < e; ++i) {
    if (shared && i + kSharedKickAhead < e) {
      __builtin_prefetch(&gm[i + kSharedKickAhead], 1, 3);
      __builtin_prefetch(&gs[i + kSharedKickAhead], 1, 3);
    }
    m.add(gl[i]);
    const NextDrift d = kick_grain<true>(gm[i], gs[i], gl[i], h, dt, g, rx[i], ry[i], rz[i]);
    worst = std::max(worst, d.disp2);
    speed2 = std::max(speed2, d.speed2);
  }
  next.disp2 = worst;
  next.speed2 = speed2;
  magnitude = m;
}

}  // namespace
}  // namespace hourglass::dem
