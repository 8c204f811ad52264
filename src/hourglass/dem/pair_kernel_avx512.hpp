#pragma once
// The pair kernel's AVX-512 pieces: staging a block's fields, the touch test (with BMI2) and the
// addition of a block's forces into the grains' records, 8 contacts at a time. The portable forms
// of the same pieces are in pair_kernel_portable.hpp; both give the same additions in the same
// order. Internal to engine_step.cpp (through pair_kernel.hpp).
#include "hourglass/dem/simd.hpp"
#if HOURGLASS_DEM_AVX512
#include <algorithm>
#include <cstddef>
#include <cstdint>

#include "hourglass/dem/exact_sum.hpp"
#include "hourglass/dem/pair_block.hpp"

#if defined(__BMI2__)
#define HOURGLASS_DEM_AVX512_TOUCH 1
#endif

namespace hourglass::dem {
namespace {

// The first 4 doubles of records rec[idx[0..8)] (each 32-byte aligned) in SIMD lanes: out[c] holds
// double c of the 8 records, by 8 loads and 12 shuffles. Serves GrainMotion (x y z radius) and
// GrainSpin (wx wy wz 1/I).
template <class Record>
inline void load_quads(const Record* rec, const std::uint32_t* idx, __m512d (&out)[4]) {
  auto quad = [&](int u) { return _mm256_load_pd(reinterpret_cast<const double*>(rec + idx[u])); };
  // Lanes {0,1} of a, {0,1} of b, {4,5} of a, {4,5} of b (and the same one pair up).
  const __m512i even = _mm512_setr_epi64(0, 1, 8, 9, 4, 5, 12, 13);
  const __m512i odd = _mm512_setr_epi64(2, 3, 10, 11, 6, 7, 14, 15);
  __m512d h[4];  // records u | u+4
  for (int u = 0; u < 4; ++u) h[u] = _mm512_maskz_insertf64x4(0xff, _mm512_castpd256_pd512(quad(u)), quad(u + 4), 1);
  // doubles 0 2 of records 0 1 | 4 5, doubles 1 3 of the same, then of records 2 3 | 6 7.
  const __m512d e01 = _mm512_maskz_unpacklo_pd(0xff, h[0], h[1]), o01 = _mm512_maskz_unpackhi_pd(0xff, h[0], h[1]);
  const __m512d e23 = _mm512_maskz_unpacklo_pd(0xff, h[2], h[3]), o23 = _mm512_maskz_unpackhi_pd(0xff, h[2], h[3]);
  out[0] = _mm512_permutex2var_pd(e01, even, e23);
  out[1] = _mm512_permutex2var_pd(o01, even, o23);
  out[2] = _mm512_permutex2var_pd(e01, odd, e23);
  out[3] = _mm512_permutex2var_pd(o01, odd, o23);
}

// Lanes q of A, B, C as quads (A_q, B_q, C_q, 0) for the 8 lanes: contact q's quad at
// out + kQuadAt[q] (two contacts per register, as the shuffles leave them).
constexpr int kQuadAt[8] = {0, 16, 8, 24, 4, 20, 12, 28};
inline void transposed_quads(const __m512d A, const __m512d B, const __m512d C, double* out) {
  const __m512d Z = _mm512_setzero_pd();
  // a0 b0 a2 b2 ..., a1 b1 a3 b3 ..., c0 0 c2 0 ..., c1 0 c3 0 ... (maskz: GCC 12 warns on the
  // unmasked forms' undefined pass-through)
  const __m512d ab_even = _mm512_maskz_unpacklo_pd(0xff, A, B), ab_odd = _mm512_maskz_unpackhi_pd(0xff, A, B);
  const __m512d c_even = _mm512_maskz_unpacklo_pd(0xff, C, Z), c_odd = _mm512_maskz_unpackhi_pd(0xff, C, Z);
  const __m512i first = _mm512_setr_epi64(0, 1, 8, 9, 4, 5, 12, 13), second = _mm512_setr_epi64(2, 3, 10, 11, 6, 7, 14, 15);
  _mm512_store_pd(out, _mm512_permutex2var_pd(ab_even, first, c_even));        // contacts 0 | 4
  _mm512_store_pd(out + 8, _mm512_permutex2var_pd(ab_even, second, c_even));   // 2 | 6
  _mm512_store_pd(out + 16, _mm512_permutex2var_pd(ab_odd, first, c_odd));     // 1 | 5
  _mm512_store_pd(out + 24, _mm512_permutex2var_pd(ab_odd, second, c_odd));    // 3 | 7
}

// 8 contributions rounded to multiples of the quantum (magic = 1.5 2^52 quanta).
inline __m512d quantized_lanes(const double* x, const __m512d magic) {
  return _mm512_sub_pd(_mm512_add_pd(_mm512_load_pd(x), magic), magic);
}

// Stages the fields of grains idx[0..nb) (idx padded to a multiple of 8 with valid indices) into
// out[field][q]. Each grain's motion is one cache line and its spin half of one: 8 grains are 8 +
// 8 contiguous loads and a transpose in registers (24 + 12 shuffles), where 11 8-lane gathers cost
// ~14 cycles each here.
void stage_fields(std::uint32_t nb, const std::uint32_t* idx, const GrainMotion* motion, const GrainSpin* spin,
                  double (*out)[kBlock]) {
  // Interleave pairs of 128-bit halves: lanes {0,1} of a, {0,1} of b, {4,5} of a, {4,5} of b.
  const __m512i even = _mm512_setr_epi64(0, 1, 8, 9, 4, 5, 12, 13);
  const __m512i odd = _mm512_setr_epi64(2, 3, 10, 11, 6, 7, 14, 15);
  const __m512i low = _mm512_setr_epi64(0, 1, 2, 3, 8, 9, 10, 11);
  const __m512i high = _mm512_setr_epi64(4, 5, 6, 7, 12, 13, 14, 15);
  for (std::uint32_t q0 = 0; q0 < nb; q0 += 8) {
    const std::uint32_t* g = idx + q0;
    __m512d r[8];
    for (int u = 0; u < 8; ++u) r[u] = _mm512_load_pd(&motion[g[u]].x);
    // r[u] = record u; after the three stages c[f] = field f of the 8 records.
    __m512d t[8], m[8];
    for (int u = 0; u < 4; ++u) {
      t[2 * u] = _mm512_maskz_unpacklo_pd(0xff, r[2 * u], r[2 * u + 1]);      // fields 0 2 4 6 of records 2u, 2u+1
      t[2 * u + 1] = _mm512_maskz_unpackhi_pd(0xff, r[2 * u], r[2 * u + 1]);  // fields 1 3 5 7
    }
    for (int h = 0; h < 2; ++h) {  // records 0-3, then 4-7
      const __m512d* a = t + 4 * h;
      m[4 * h + 0] = _mm512_permutex2var_pd(a[0], even, a[2]);  // field 0 | field 4 of 4 records
      m[4 * h + 1] = _mm512_permutex2var_pd(a[1], even, a[3]);  // field 1 | 5
      m[4 * h + 2] = _mm512_permutex2var_pd(a[0], odd, a[2]);   // field 2 | 6
      m[4 * h + 3] = _mm512_permutex2var_pd(a[1], odd, a[3]);   // field 3 | 7
    }
    for (int f = 0; f < 4; ++f) {
      _mm512_store_pd(out[f] + q0, _mm512_permutex2var_pd(m[f], low, m[4 + f]));
      _mm512_store_pd(out[f + 4] + q0, _mm512_permutex2var_pd(m[f], high, m[4 + f]));
    }
    __m512d w[4];
    load_quads(spin, g, w);
    for (int f = 0; f < 3; ++f) _mm512_store_pd(out[8 + f] + q0, w[f]);
  }
}

#if HOURGLASS_DEM_AVX512_TOUCH
// Bit W q for the 8 entries q of a vector: where each entry's history starts in W x 8 lanes.
constexpr std::uint64_t history_starts(int width) {
  std::uint64_t m = 0;
  for (int q = 0; q < 8; ++q) m |= std::uint64_t{1} << (width * q);
  return m;
}
static_assert(kHistoryWidth >= 1 && kHistoryWidth <= 8, "the touch test clears 8 entries' history in 8 x W lanes");

// The touch test of list entries [k0, k1): appends the touching ones (i, j, entry) to the block at
// nb and returns the new count; zeroes the springs of the others (a contact that has ended). The
// block needs room for k1 - k0 + 8 more entries. It prefetches the entries ahead up to k_end (the
// end of the thread's range: the springs beyond are the next thread's, which writes them). 8
// entries at a time, no branch on the outcome. The springs of the entries not touching are
// cleared by one masked store per kHistoryWidth x 8 lanes; most are zero already, but loading them
// to store only the set ones was slower (bench/README.md).
std::uint32_t touch_test(std::uint32_t k0, std::uint32_t k1, std::uint32_t k_end, const std::uint32_t* __restrict owner,
                         const std::uint32_t* __restrict nbr, const GrainMotion* __restrict motion,
                         double* __restrict S, PairBlock& blk, std::uint32_t nb) {
  constexpr int W = kHistoryWidth;
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  const __m512d zero = _mm512_setzero_pd();
  alignas(32) std::uint32_t iv[8], jv[8];
  for (std::uint32_t k = k0; k < k1; k += 8) {
    if (k + kListPrefetch < k_end) {
      const char* ps = reinterpret_cast<const char*>(S + W * static_cast<std::size_t>(k + kListPrefetch));
      for (int c = 0; c < W; ++c) _mm_prefetch(ps + 64 * c, _MM_HINT_T0);  // 8 entries: W cache lines
      if ((k & 15) == 0) {
        _mm_prefetch(reinterpret_cast<const char*>(owner + k + kListPrefetch), _MM_HINT_T0);
        _mm_prefetch(reinterpret_cast<const char*>(nbr + k + kListPrefetch), _MM_HINT_T0);
      }
    }
    const __mmask8 valid = k1 - k >= 8 ? 0xff : static_cast<__mmask8>((1u << (k1 - k)) - 1u);
    const __m256i vi = _mm256_maskz_loadu_epi32(valid, owner + k);
    const __m256i vj = _mm256_maskz_loadu_epi32(valid, nbr + k);
    _mm256_store_si256(reinterpret_cast<__m256i*>(iv), vi);
    _mm256_store_si256(reinterpret_cast<__m256i*>(jv), vj);
    __m512d a[4], b[4];  // x y z radius of the owners, of the partners
    load_quads(motion, iv, a);
    load_quads(motion, jv, b);
    const __m512d dx = _mm512_sub_pd(a[0], b[0]), dy = _mm512_sub_pd(a[1], b[1]), dz = _mm512_sub_pd(a[2], b[2]);
    const __m512d d2 = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)), _mm512_mul_pd(dz, dz));
    const __m512d rs = _mm512_add_pd(a[3], b[3]);
    const __mmask8 hit = _mm512_mask_cmp_pd_mask(valid, d2, _mm512_mul_pd(rs, rs), _CMP_LT_OQ);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(blk.i + nb), _mm256_maskz_compress_epi32(hit, vi));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(blk.j + nb), _mm256_maskz_compress_epi32(hit, vj));
    const __m256i vk = _mm256_add_epi32(_mm256_set1_epi32(static_cast<int>(k)), lane);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(blk.k + nb), _mm256_maskz_compress_epi32(hit, vk));
    nb += static_cast<std::uint32_t>(__builtin_popcount(hit));
    // Entry q's spring is lanes W q .. W q + W - 1 of the 8 W doubles from S + W k.
    const std::uint64_t miss = _pdep_u64(static_cast<std::uint64_t>(valid & ~hit), history_starts(W)) *
                               ((std::uint64_t{1} << W) - 1);
    for (int c = 0; c < W; ++c)
      _mm512_mask_storeu_pd(S + W * static_cast<std::size_t>(k) + 8 * c, static_cast<__mmask8>(miss >> (8 * c)), zero);
  }
  return nb;
}
#endif

// Adds the forces and torques of a block's nb evaluated contacts into the grains' records in
// contact order: the owner i is always in the thread's range, the partner j may be in a later one
// (j >= b1: into the spill rows). Every contribution first rounded to a multiple of the
// quantum. 8 contacts at a time: their outputs transposed into (x, y, z, 0) quads, each added to
// a record's force or torque half (x y z 1/m | x y z -) by one 4-lane add; the 0 leaves 1/m as it
// is. Same additions in the same order as the portable loop, 4 instead of 12.
[[gnu::always_inline]] inline void add_block_loads(std::uint32_t nb, const PairBlock& blk, GrainLoad* __restrict gl,
                                                   std::uint32_t b1, double* __restrict spill, double magic_f,
                                                   double magic_t) {
  const std::uint32_t* __restrict blk_i = blk.i;
  const std::uint32_t* __restrict blk_j = blk.j;
  const double* o_fx = blk.f[0]; const double* o_fy = blk.f[1]; const double* o_fz = blk.f[2];
  const double* const o_ti[3] = {blk.ti[0], blk.ti[1], blk.ti[2]};
  const double* const o_tj[3] = {blk.tj[0], blk.tj[1], blk.tj[2]};
  alignas(64) double quads[3][32];
  const __m512d vmf = _mm512_set1_pd(magic_f), vmt = _mm512_set1_pd(magic_t);
  for (std::uint32_t q0 = 0; q0 < nb; q0 += 8) {
    auto lanes = [&](const double* x, const __m512d magic) { return quantized_lanes(x, magic); };
    transposed_quads(lanes(o_fx + q0, vmf), lanes(o_fy + q0, vmf), lanes(o_fz + q0, vmf), quads[0]);
    transposed_quads(lanes(o_ti[0] + q0, vmt), lanes(o_ti[1] + q0, vmt), lanes(o_ti[2] + q0, vmt), quads[1]);
    transposed_quads(lanes(o_tj[0] + q0, vmt), lanes(o_tj[1] + q0, vmt), lanes(o_tj[2] + q0, vmt), quads[2]);
    const std::uint32_t n = std::min<std::uint32_t>(8, nb - q0);
    for (std::uint32_t u = 0; u < n; ++u) {
      double* bi = &gl[blk_i[q0 + u]].fx;
      const std::uint32_t j = blk_j[q0 + u];
      double* bj = j < b1 ? &gl[j].fx : spill + 8 * static_cast<std::size_t>(j - b1);
      const int at = kQuadAt[u];
      const __m256d f = _mm256_load_pd(quads[0] + at);
      _mm256_storeu_pd(bi, _mm256_add_pd(_mm256_loadu_pd(bi), f));
      _mm256_storeu_pd(bi + 4, _mm256_add_pd(_mm256_loadu_pd(bi + 4), _mm256_load_pd(quads[1] + at)));
      _mm256_storeu_pd(bj, _mm256_sub_pd(_mm256_loadu_pd(bj), f));
      _mm256_storeu_pd(bj + 4, _mm256_add_pd(_mm256_loadu_pd(bj + 4), _mm256_load_pd(quads[2] + at)));
    }
  }
}

}  // namespace
}  // namespace hourglass::dem
#endif  // HOURGLASS_DEM_AVX512
