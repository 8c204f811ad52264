#pragma once
// The pair kernel's portable pieces, for machines without AVX-512 (and the touch test without
// BMI2): the scalar forms of pair_kernel_avx512.hpp, the same additions in the same order.
// Internal to engine_step.cpp (through pair_kernel.hpp).
#include <cstddef>
#include <cstdint>

#include "hourglass/dem/exact_sum.hpp"
#include "hourglass/dem/pair_block.hpp"
#include "hourglass/dem/simd.hpp"

namespace hourglass::dem {
namespace {

#if !HOURGLASS_DEM_AVX512
// Stages the fields of grains idx[0..nb) into out[field][q].
void stage_fields(std::uint32_t nb, const std::uint32_t* idx, const GrainMotion* motion, const GrainSpin* spin,
                  double (*out)[kBlock]) {
  for (std::uint32_t q = 0; q < nb; ++q) {
    const GrainMotion& g = motion[idx[q]];
    const GrainSpin& w = spin[idx[q]];
    const double v[PairBlock::kFields] = {g.x, g.y, g.z, g.radius, g.vx, g.vy, g.vz, g.mass, w.wx, w.wy, w.wz};
    for (int f = 0; f < PairBlock::kFields; ++f) out[f][q] = v[f];
  }
}

// Adds a block's forces and torques into the grains' records (see the AVX-512 form).
[[gnu::always_inline]] inline void add_block_loads(std::uint32_t nb, const PairBlock& blk, GrainLoad* __restrict gl,
                                                   std::uint32_t b1, double* __restrict spill, double magic_f,
                                                   double magic_t) {
  const std::uint32_t* __restrict blk_i = blk.i;
  const std::uint32_t* __restrict blk_j = blk.j;
  const double* o_fx = blk.f[0]; const double* o_fy = blk.f[1]; const double* o_fz = blk.f[2];
  const double* const o_ti[3] = {blk.ti[0], blk.ti[1], blk.ti[2]};
  const double* const o_tj[3] = {blk.tj[0], blk.tj[1], blk.tj[2]};
  auto value = [&](double x, double magic) { return quantized(x, magic); };
  for (std::uint32_t q = 0; q < nb; ++q) {
    double* bi = &gl[blk_i[q]].fx;
    const std::uint32_t j = blk_j[q];
    double* bj = j < b1 ? &gl[j].fx : spill + 8 * static_cast<std::size_t>(j - b1);
    const double f[3] = {value(o_fx[q], magic_f), value(o_fy[q], magic_f), value(o_fz[q], magic_f)};
    bi[0] += f[0]; bi[1] += f[1]; bi[2] += f[2];
    bi[4] += value(o_ti[0][q], magic_t); bi[5] += value(o_ti[1][q], magic_t); bi[6] += value(o_ti[2][q], magic_t);
    bj[0] -= f[0]; bj[1] -= f[1]; bj[2] -= f[2];
    bj[4] += value(o_tj[0][q], magic_t); bj[5] += value(o_tj[1][q], magic_t); bj[6] += value(o_tj[2][q], magic_t);
  }
}
#endif

#if !HOURGLASS_DEM_AVX512_TOUCH
// The touch test of list entries [k0, k1) (see the AVX-512 form); k_end is unused: no prefetch,
// the scalar path is not tuned.
std::uint32_t touch_test(std::uint32_t k0, std::uint32_t k1, std::uint32_t k_end, const std::uint32_t* __restrict owner,
                         const std::uint32_t* __restrict nbr, const GrainMotion* __restrict motion,
                         double* __restrict S, PairBlock& blk, std::uint32_t nb) {
  (void)k_end;
  for (std::uint32_t k = k0; k < k1; ++k) {
    const std::uint32_t i = owner[k], j = nbr[k];
    const GrainMotion &a = motion[i], &b = motion[j];
    const double dx = a.x - b.x, dy = a.y - b.y, dz = a.z - b.z;
    const double rsum = a.radius + b.radius;
    const bool hit = dx * dx + dy * dy + dz * dz < rsum * rsum;
    // An ended contact's spring set to +0 (as the AVX-512 form's store does: a product with 0
    // would leave -0 where the spring was negative, and other bits in the checkpoint).
    for (int c = 0; c < kHistoryWidth; ++c) {
      double& s = S[kHistoryWidth * static_cast<std::size_t>(k) + c];
      s = hit ? s : 0.0;
    }
    blk.i[nb] = i;
    blk.j[nb] = j;
    blk.k[nb] = k;
    nb += hit ? 1u : 0u;
  }
  return nb;
}
#endif

}  // namespace
}  // namespace hourglass::dem
