#include "hourglass/dem/engine.hpp"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <omp.h>
#if defined(__AVX512F__)
#include <immintrin.h>
#define HOURGLASS_DEM_AVX512 1
#endif

namespace hourglass::dem {

namespace {
// List entries per chunk of the touch test (the block is flushed between chunks, never inside one).
constexpr std::uint32_t kMaxTouch = 64;
// Work of a grain in the sweep (drift, kick), of a wall candidate and of a touching candidate beyond
// the touch test (kernel, scatter), in units of one list entry's touch test (partition()). Fitted
// to per-thread sweep times of the 5k column on 2 threads (bench/README.md).
constexpr double kGrainWeight = 1.5;
constexpr double kWallWeight = 4.0;
constexpr double kTouchWeight = 2.6;
constexpr std::uint32_t kNoIndex = ~std::uint32_t{0};
// How far ahead (list entries) the touch test prefetches the springs and the list: the hardware
// prefetcher alone lets these streams stall from 60k grains on (+5 % there, +2 % at 100k, 20k
// unchanged; bench/README.md).
constexpr std::uint32_t kListPrefetch = 1024;
// Touching pairs evaluated together in SIMD lanes.
constexpr std::uint32_t kBlock = 512;
// Grains per chunk of the sweep: the drift runs ahead of the chunk to its partners' end, and the
// chunk's grains are kicked behind it.
constexpr std::uint32_t kChunk = 1024;
// How many grains ahead the kick of a head asks for their records (sweep()).
constexpr std::uint32_t kSharedKickAhead = 32;
// Steps between two adjustments of the threads' ranges to their measured speeds.
constexpr std::int64_t kBalanceSteps = 128;
// On several threads the rebuild decision may look two steps back (run()) where the reach of
// one step's acceleration is below this fraction of the half skin.
constexpr double kLagMarginOfSkin = 0.05;
// Exact sums on several threads: every contribution to a force or torque is rounded to a multiple
// of a quantum, a power of two 2^-kQuantumBits of the one at or above the reference (stiffness x
// largest radius: the force of an overlap of a whole radius). Sums of such multiples stay below
// 2^53 quanta, where a double holds every multiple exactly, so each addition is exact and a sum is
// the same bits in any order: whatever the split of the grains among threads. The rounding is
// (x + M) - M with M = 1.5 2^52 quanta, right for |x| < 2^51 quanta (1-2x the reference); a sum
// beyond that means grains inside one another and stops the run. The resolution is 2^-51 of the
// reference: ~1e-9 N for the paper's grains, whose weight is 1.2 N.
constexpr int kQuantumBits = 51;
constexpr double kLimitQuanta = 0x1p51;
inline double quantized(double x, double magic) { return (x + magic) - magic; }

// A block of touching pairs (i < j in list order, so i never decreases along the block) and the
// per-contact arrays the SIMD kernel reads and writes with unit stride.
struct PairBlock {
  // Fields of each side staged per contact: x y z radius vx vy vz mass (GrainMotion) wx wy wz.
  static constexpr int kFields = 11;
  alignas(64) std::uint32_t i[kBlock + 8], j[kBlock + 8], k[kBlock + 8];  // 8 spare for the vector tail
  alignas(64) double own[kFields][kBlock], other[kFields][kBlock];
  alignas(64) double spring[3][kBlock];  // the contacts' springs after the step
  alignas(64) double f[3][kBlock], ti[3][kBlock], tj[3][kBlock];
};

#if HOURGLASS_DEM_AVX512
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
#endif

#if HOURGLASS_DEM_AVX512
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
#endif

// Stages the fields of grains idx[0..nb) (idx padded to a multiple of 8 with valid indices) into
// out[field][q]. Each grain's motion is one cache line and its spin half of one: 8 grains are 8 +
// 8 contiguous loads and a transpose in registers (24 + 12 shuffles), where 11 8-lane gathers cost
// ~14 cycles each here.
void stage_fields(std::uint32_t nb, const std::uint32_t* idx, const GrainMotion* motion, const GrainSpin* spin,
                  double (*out)[kBlock]) {
#if HOURGLASS_DEM_AVX512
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
#else
  for (std::uint32_t q = 0; q < nb; ++q) {
    const GrainMotion& g = motion[idx[q]];
    const GrainSpin& w = spin[idx[q]];
    const double v[PairBlock::kFields] = {g.x, g.y, g.z, g.radius, g.vx, g.vy, g.vz, g.mass, w.wx, w.wy, w.wz};
    for (int f = 0; f < PairBlock::kFields; ++f) out[f][q] = v[f];
  }
#endif
}

// The touch test of list entries [k0, k1): appends the touching ones (i, j, entry) to the block at
// nb and returns the new count; zeroes the springs of the others (a contact that has ended). The
// block needs room for k1 - k0 + 8 more entries. It prefetches the entries ahead up to k_end (the
// end of the thread's range: the springs beyond are the next thread's, which writes them).
std::uint32_t touch_test(std::uint32_t k0, std::uint32_t k1, std::uint32_t k_end, const std::uint32_t* __restrict owner,
                         const std::uint32_t* __restrict nbr, const GrainMotion* __restrict motion,
                         double* __restrict S, PairBlock& blk, std::uint32_t nb) {
#if HOURGLASS_DEM_AVX512 && defined(__BMI2__)
  // 8 entries at a time, no branch on the outcome. The springs of the entries not touching are
  // cleared by one masked store; most are zero already, but loading them to store only the set
  // ones was slower (bench/README.md).
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  const __m512d zero = _mm512_setzero_pd();
  alignas(32) std::uint32_t iv[8], jv[8];
  for (std::uint32_t k = k0; k < k1; k += 8) {
    if (k + kListPrefetch < k_end) {
      const char* ps = reinterpret_cast<const char*>(S + 3 * static_cast<std::size_t>(k + kListPrefetch));
      _mm_prefetch(ps, _MM_HINT_T0);
      _mm_prefetch(ps + 64, _MM_HINT_T0);
      _mm_prefetch(ps + 128, _MM_HINT_T0);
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
    // Entry q's spring is lanes 3q..3q+2 of the 24 doubles from S + 3k.
    const std::uint32_t miss = _pdep_u32(static_cast<std::uint32_t>(valid & ~hit), 0x249249u) * 7u;
    for (int c = 0; c < 3; ++c)
      _mm512_mask_storeu_pd(S + 3 * static_cast<std::size_t>(k) + 8 * c, static_cast<__mmask8>(miss >> (8 * c)), zero);
  }
#else
  (void)k_end;  // no prefetch: the scalar path is not tuned
  for (std::uint32_t k = k0; k < k1; ++k) {
    const std::uint32_t i = owner[k], j = nbr[k];
    const GrainMotion &a = motion[i], &b = motion[j];
    const double dx = a.x - b.x, dy = a.y - b.y, dz = a.z - b.z;
    const double rsum = a.radius + b.radius;
    const bool hit = dx * dx + dy * dy + dz * dz < rsum * rsum;
    const double keep = hit ? 1.0 : 0.0;
    S[3 * static_cast<std::size_t>(k)] *= keep;
    S[3 * static_cast<std::size_t>(k) + 1] *= keep;
    S[3 * static_cast<std::size_t>(k) + 2] *= keep;
    blk.i[nb] = i;
    blk.j[nb] = j;
    blk.k[nb] = k;
    nb += hit ? 1u : 0u;
  }
#endif
  return nb;
}

// Evaluates a block of touching pairs into per-contact outputs, then writes the springs back with
// scalar stores (an 8-lane scatter is slower still than a gather). No writes to shared particle
// data in the SIMD loop, so the lanes are independent. Flattened: the loop runs in SIMD lanes only
// if the contact law is inlined into it, which GCC's size heuristics do not guarantee once the
// caller has several instantiations. Out of line: one copy of the machine code for every sweep,
// so that a contact's force is the same bits wherever the thread split puts it (GCC may contract
// a * b + c into fused multiply-adds differently in separately optimised copies; the exact
// multi-thread sums rely on every contribution being the same).
[[gnu::flatten, gnu::noinline]] void evaluate_pair_block(std::uint32_t nb, PairBlock& blk, const GrainMotion* motion,
                                          const GrainSpin* spin, double* __restrict S, const ContactParams pp,
                                          const double dt) {
  for (std::uint32_t q = nb; q < nb + 8; ++q) {
    blk.i[q] = nb > 0 ? blk.i[nb - 1] : 0;
    blk.j[q] = nb > 0 ? blk.j[nb - 1] : 0;
  }
  stage_fields(nb, blk.i, motion, spin, blk.own);
  stage_fields(nb, blk.j, motion, spin, blk.other);
  const std::uint32_t* __restrict bk = blk.k;
  const double* __restrict xi = blk.own[0]; const double* __restrict yi = blk.own[1];
  const double* __restrict zi = blk.own[2]; const double* __restrict ri = blk.own[3];
  const double* __restrict vxi = blk.own[4]; const double* __restrict vyi = blk.own[5];
  const double* __restrict vzi = blk.own[6]; const double* __restrict mi = blk.own[7];
  const double* __restrict wxi = blk.own[8]; const double* __restrict wyi = blk.own[9];
  const double* __restrict wzi = blk.own[10];
  const double* __restrict xj = blk.other[0]; const double* __restrict yj = blk.other[1];
  const double* __restrict zj = blk.other[2]; const double* __restrict rj = blk.other[3];
  const double* __restrict vxj = blk.other[4]; const double* __restrict vyj = blk.other[5];
  const double* __restrict vzj = blk.other[6]; const double* __restrict mj = blk.other[7];
  const double* __restrict wxj = blk.other[8]; const double* __restrict wyj = blk.other[9];
  const double* __restrict wzj = blk.other[10];
  double* __restrict sp0 = blk.spring[0]; double* __restrict sp1 = blk.spring[1];
  double* __restrict sp2 = blk.spring[2];
  double* __restrict ofx = blk.f[0]; double* __restrict ofy = blk.f[1]; double* __restrict ofz = blk.f[2];
  double* __restrict otix = blk.ti[0]; double* __restrict otiy = blk.ti[1]; double* __restrict otiz = blk.ti[2];
  double* __restrict otjx = blk.tj[0]; double* __restrict otjy = blk.tj[1]; double* __restrict otjz = blk.tj[2];
#pragma omp simd
  for (std::uint32_t q = 0; q < nb; ++q) {
    const int k3 = 3 * static_cast<int>(bk[q]);
    const double dx = xi[q] - xj[q], dy = yi[q] - yj[q], dz = zi[q] - zj[q];
    const double dist = std::sqrt(dx * dx + dy * dy + dz * dz);
    const double inv = 1.0 / dist;
    const double rs = ri[q] + rj[q];
    double s0 = S[k3], s1 = S[k3 + 1], s2 = S[k3 + 2];
    const ContactOutput c = evaluate_contact(pp, mi[q] * mj[q] / (mi[q] + mj[q]), dt, dx * inv, dy * inv, dz * inv,
                                             rs - dist, ri[q], rj[q], vxi[q], vyi[q], vzi[q], wxi[q], wyi[q], wzi[q],
                                             vxj[q], vyj[q], vzj[q], wxj[q], wyj[q], wzj[q], s0, s1, s2);
    sp0[q] = s0; sp1[q] = s1; sp2[q] = s2;
    ofx[q] = c.fx; ofy[q] = c.fy; ofz[q] = c.fz;
    otix[q] = c.tix; otiy[q] = c.tiy; otiz[q] = c.tiz;
    otjx[q] = c.tjx; otjy[q] = c.tjy; otjz[q] = c.tjz;
  }
  for (std::uint32_t q = 0; q < nb; ++q) {
    double* sk = S + 3 * static_cast<std::size_t>(bk[q]);
    sk[0] = sp0[q]; sk[1] = sp1[q]; sk[2] = sp2[q];
  }
}

}  // namespace

Engine::Engine(EngineSettings s) : settings(s) {}

void Engine::set_threads(int n) {
  threads_ = std::max(1, n);
  if (ready_) partition();
}

Engine::SweepFn Engine::sweep_of(bool record, bool drift, bool exact) {
  // Indexed by record * 4 + drift * 2 + exact.
  static constexpr SweepFn kSweeps[8] = {
      [](Engine* e, int t, std::uint64_t ep, NextDrift& w) { e->sweep<false, false, false>(t, ep, w); },
      [](Engine* e, int t, std::uint64_t ep, NextDrift& w) { e->sweep<false, false, true>(t, ep, w); },
      [](Engine* e, int t, std::uint64_t ep, NextDrift& w) { e->sweep<false, true, false>(t, ep, w); },
      [](Engine* e, int t, std::uint64_t ep, NextDrift& w) { e->sweep<false, true, true>(t, ep, w); },
      [](Engine* e, int t, std::uint64_t ep, NextDrift& w) { e->sweep<true, false, false>(t, ep, w); },
      [](Engine* e, int t, std::uint64_t ep, NextDrift& w) { e->sweep<true, false, true>(t, ep, w); },
      [](Engine* e, int t, std::uint64_t ep, NextDrift& w) { e->sweep<true, true, false>(t, ep, w); },
      [](Engine* e, int t, std::uint64_t ep, NextDrift& w) { e->sweep<true, true, true>(t, ep, w); },
  };
  return kSweeps[(record ? 4 : 0) + (drift ? 2 : 0) + (exact ? 1 : 0)];
}

void Engine::set_work_shares(std::vector<double> shares) {
  if (!shares.empty()) {
    if (shares.size() != static_cast<std::size_t>(threads_))
      throw std::invalid_argument("set_work_shares: one share per thread is needed");
    double sum = 0.0;
    for (double v : shares) {
      if (!(v >= 0.0)) throw std::invalid_argument("set_work_shares: a share is negative or not a number");
      sum += v;
    }
    if (!(std::abs(sum - 1.0) < 1e-9)) throw std::invalid_argument("set_work_shares: the shares must sum to 1");
    share_ = std::move(shares);
    fixed_shares_ = true;
  } else {
    share_.clear();  // partition() starts again from equal shares
    fixed_shares_ = false;
  }
  if (ready_) partition();
}

namespace {

// Waits until flag reaches epoch: a short spin (the other thread is normally microseconds away),
// then yielding the core, in case the thread it waits for shares it (more threads than free cores).
inline void wait_for_epoch(const std::atomic<std::uint64_t>& flag, std::uint64_t epoch) {
  for (int spin = 0; flag.load(std::memory_order_acquire) < epoch; ++spin) {
    if (spin < 2000) {
#if defined(__x86_64__) || defined(__i386__)
      __builtin_ia32_pause();
#endif
    } else {
      std::this_thread::yield();
    }
  }
}

}  // namespace

void Engine::ensure_ready() {
  if (ready_) return;
  rebuild();
  // First evaluation: forces at the starting positions, with no drift, no kick and no spring
  // advance.
  const double dt = settings.dt;
  const double g[3] = {settings.gravity[0], settings.gravity[1], settings.gravity[2]};
  settings.gravity[0] = settings.gravity[1] = settings.gravity[2] = 0.0;
  settings.dt = 0.0;
  std::vector<double> shear_keep = pair_shear_, wall_keep = wall_shear_;
  const int T = static_cast<int>(part_begin_.size()) - 1;
  load_out_of_range_.assign(static_cast<std::size_t>(T), 0);
  const std::uint64_t epoch = ++epoch_;
#pragma omp parallel num_threads(T) if (T > 1)
  {
    const int t = omp_get_thread_num();
    NextDrift next;
    sweep_of(false, false, T > 1)(this, t, epoch, next);
  }
  check_loads_in_range();
  pair_shear_ = std::move(shear_keep);
  wall_shear_ = std::move(wall_keep);
  settings.dt = dt;
  for (int k = 0; k < 3; ++k) settings.gravity[k] = g[k];
  ready_ = true;
}

void Engine::run(std::int64_t n) {
  ensure_ready();
  if (n <= 0) return;
  // Recomputed at every call: the caller may have changed velocities or forces between calls.
  max_disp2_ = predicted_displacement();
  const int T = static_cast<int>(part_begin_.size()) - 1;
  const bool record_first = record_;
  if (record_first) {
    rec_pairs_.assign(static_cast<std::size_t>(T), PairContacts{});
    rec_walls_.assign(static_cast<std::size_t>(T), WallContacts{});
    rec_tail_pairs_.assign(static_cast<std::size_t>(T), PairContacts{});
    rec_tail_walls_.assign(static_cast<std::size_t>(T), WallContacts{});
  }
  const double dt = settings.dt, skin = settings.skin;
  // The list is rebuilt before a step after whose drift some grain would be more than skin / 2
  // from where it was at the last rebuild. On several threads that decision for step s is taken
  // from what the sweeps of step s - 2 told, so that no thread waits for the others to end step
  // s - 1 (a barrier per step cost 5 % on two threads at 5k grains: the cores stall for ~25 us
  // about once a millisecond, each on its own, and a barrier makes both pay for each stall). The
  // drift of step s - 1 is known then; that of step s moves a grain by dt times its drift
  // velocity of step s - 1 plus dt of its acceleration in step s - 1, which is below
  // max_accel while the exact sums are in range (past that the run stops: check_loads_in_range).
  // Only where that margin is small next to the skin; otherwise every step ends at a barrier.
  double max_inv_mass = 0.0;
  for (std::size_t i = 0; T > 1 && i < particles.n_owned; ++i)
    max_inv_mass = std::max(max_inv_mass, particles.load[i].inv_mass);
  const double max_accel = std::sqrt(3.0) * kLimitQuanta * force_quantum_ * max_inv_mass +
                           std::sqrt(settings.gravity[0] * settings.gravity[0] + settings.gravity[1] * settings.gravity[1] +
                                     settings.gravity[2] * settings.gravity[2]);
  const double accel_reach = dt * dt * max_accel;  // [m]
  const bool lagged = T > 1 && accel_reach < kLagMarginOfSkin * 0.5 * skin;
  load_out_of_range_.assign(static_cast<std::size_t>(T), 0);
  const std::uint64_t epoch0 = epoch_;
  StepReport* reports = reports_.get();
#pragma omp parallel num_threads(T) if (T > 1)
  {
    const int t = omp_get_thread_num();
    // Every thread takes the same decisions from the same values: the shared flags change only
    // in the `single`s below, and the reports of a step are read once all are there.
    auto newest = [&](std::uint64_t epoch) {
      NextDrift all;
      for (int u = 0; u < T; ++u) {
        const StepReport& r = reports[u];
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
      bool rebuild_now = rebuild_pending_ || offsets_.size() != particles.size() + 1;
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
      sweep_of(record_first && s == 0, !rebuild_now, T > 1)(this, t, epoch, next);
      StepReport& mine = reports[t];
      mine.step[epoch & 3] = next;
      mine.epoch.store(epoch, std::memory_order_release);
      const bool balance_now = T > 1 && (step_ + s + 1) % kBalanceSteps == 0;
      // After a rebuild the reports of the steps before it are of the old reference positions.
      after_barrier = !lagged || s == 0 || rebuild_now || balance_now;
      if (after_barrier) {
#pragma omp barrier
      }
      if (balance_now) {
        // Every thread is past the barrier: nobody reads the ranges until the single is done.
#pragma omp single
        rebalance();
      }
    }
  }
  epoch_ = epoch0 + static_cast<std::uint64_t>(n);
  check_loads_in_range();
  max_disp2_ = 0.0;
  for (int u = 0; u < T; ++u) max_disp2_ = std::max(max_disp2_, reports[u].step[epoch_ & 3].disp2);
  recorded_valid_ = record_first && n == 1;
  record_ = false;
  step_ += n;
  time_ = time_origin_ + static_cast<double>(step_ - step_origin_) * settings.dt;
}

namespace {

// Half a time step h of the grain's force (and gravity) and torque on its velocities.
inline void half_kick(GrainMotion& m, GrainSpin& w, const GrainLoad& l, double h, const double (&g)[3]) {
  m.vx += h * (l.fx * l.inv_mass + g[0]);
  m.vy += h * (l.fy * l.inv_mass + g[1]);
  m.vz += h * (l.fz * l.inv_mass + g[2]);
  w.wx += h * l.tx * w.inv_inertia;
  w.wy += h * l.ty * w.inv_inertia;
  w.wz += h * l.tz * w.inv_inertia;
}

inline void clear_load(GrainLoad& l) { l.fx = l.fy = l.fz = l.tx = l.ty = l.tz = 0.0; }

// The largest magnitudes of the forces and torques of the grains seen, for the check that their
// sums stayed in the range where they are exact. As bit patterns: for doubles without sign the
// integer order is the order of the values, with infinity and NaN above all finite ones (so they
// fail the check too); 3 vector operations per grain on the whole 64-byte record (lane 3, 1/m, and
// lane 7 are not checked), where 6 compares and branches cost 3-3.5 % of a one-thread step with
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
    for (int c = 0; c < 3; ++c) { m[c] = lanes[c]; m[3 + c] = lanes[4 + c]; }  // lane 3: 1/m; lane 7: spare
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

// First half kick and drift of one grain; its force and torque are then cleared for the sweep to
// accumulate the new ones.
inline void drift_grain(GrainMotion& m, GrainSpin& w, GrainLoad& l, double h, double dt, const double (&g)[3]) {
  half_kick(m, w, l, h, g);
  m.x += dt * m.vx;
  m.y += dt * m.vy;
  m.z += dt * m.vz;
  clear_load(l);
}

// Grains [a, e) ready for a sweep: with Drift, first half kick and drift; the forces of all of
// them (ghosts, from own_n on, are not integrated) cleared.
template <bool Drift>
inline void prepare_grains(GrainMotion* gm, GrainSpin* gs, GrainLoad* gl, std::uint32_t a, std::uint32_t e,
                           std::uint32_t own_n, double h, double dt, const double (&g)[3]) {
  const std::uint32_t owned_end = std::min(e, own_n);
  for (std::uint32_t i = a; i < owned_end; ++i) {
    if constexpr (Drift) drift_grain(gm[i], gs[i], gl[i], h, dt, g);
    else clear_load(gl[i]);
  }
  for (std::uint32_t i = std::max(a, own_n); i < e; ++i) clear_load(gl[i]);
}

// What drift_grain will do to the grain: its drift velocity (the same operations in the same
// order as the drift's, so that the rebuild decision is the one the drift itself would take) and
// the squared distance of its new position from (rx, ry, rz).
struct DriftAhead {
  double v[3];
  double offset2;
};
inline DriftAhead drift_ahead(const GrainMotion& m, const GrainLoad& l, double h, double dt, const double (&g)[3],
                              double rx, double ry, double rz) {
  DriftAhead a;
  a.v[0] = m.vx + h * (l.fx * l.inv_mass + g[0]);
  a.v[1] = m.vy + h * (l.fy * l.inv_mass + g[1]);
  a.v[2] = m.vz + h * (l.fz * l.inv_mass + g[2]);
  const double dx = (m.x + dt * a.v[0]) - rx, dy = (m.y + dt * a.v[1]) - ry, dz = (m.z + dt * a.v[2]) - rz;
  a.offset2 = dx * dx + dy * dy + dz * dz;
  return a;
}

// Second half kick from the grain's complete force; returns what its next drift will do (the
// squared speed only WithSpeed).
template <bool WithSpeed>
inline NextDrift kick_grain(GrainMotion& m, GrainSpin& w, const GrainLoad& l, double h, double dt, const double (&g)[3],
                            double rx, double ry, double rz) {
  half_kick(m, w, l, h, g);
  const DriftAhead a = drift_ahead(m, l, h, dt, g, rx, ry, rz);
  NextDrift d;
  d.disp2 = a.offset2;
  if constexpr (WithSpeed) d.speed2 = a.v[0] * a.v[0] + a.v[1] * a.v[1] + a.v[2] * a.v[2];
  return d;
}

}  // namespace

void Engine::drift_all() {
  const double dt = settings.dt, h = 0.5 * dt;
  const double g[3] = {settings.gravity[0], settings.gravity[1], settings.gravity[2]};
  ParticleStore& p = particles;
  prepare_grains<true>(p.motion.data(), p.spin.data(), p.load.data(), 0, static_cast<std::uint32_t>(p.size()),
                       static_cast<std::uint32_t>(p.n_owned), h, dt, g);
}

double Engine::largest_list_offset() const {
  const ParticleStore& p = particles;
  if (ref_x_.size() < p.n_owned) return 0.0;
  double worst = 0.0;
  for (std::size_t i = 0; i < p.n_owned; ++i) {
    const double dx = p.x(i) - ref_x_[i], dy = p.y(i) - ref_y_[i], dz = p.z(i) - ref_z_[i];
    worst = std::max(worst, dx * dx + dy * dy + dz * dz);
  }
  return std::sqrt(worst);
}

double Engine::predicted_displacement() const {
  const ParticleStore& p = particles;
  if (ref_x_.size() < p.n_owned) return 0.0;  // no list yet: a rebuild is due anyway
  const double dt = settings.dt, h = 0.5 * dt;
  const double g[3] = {settings.gravity[0], settings.gravity[1], settings.gravity[2]};
  double worst = 0.0;
  for (std::size_t i = 0; i < p.n_owned; ++i)
    worst = std::max(worst, drift_ahead(p.motion[i], p.load[i], h, dt, g, ref_x_[i], ref_y_[i], ref_z_[i]).offset2);
  return worst;
}

namespace {

// The second half kick of grains [a, e), and what it tells of their next drift (the largest into
// `next`, the squared drift speed only with Exact) and of their loads' magnitudes (Exact). One
// out-of-line copy for every sweep, as for the pair kernel: inlined copies may contract the
// arithmetic differently, and a grain must get the same bits whichever part of a range it is in. The maxima are carried in
// locals: through the caller's memory each grain's maximum waited for the store of the one
// before (4-5 % of a one-thread step). `shared`: the records were read by other threads in this
// step (a head, read by the lower ranges' tails), and each store would wait until their copies
// are dropped; they are asked for ahead (a head's kick took 53 cycles a grain, ~30 with that).
template <bool Exact>
[[gnu::noinline]] void kick_grains(GrainMotion* __restrict gm, GrainSpin* __restrict gs, const GrainLoad* __restrict gl,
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
    if constexpr (Exact) m.add(gl[i]);
    const NextDrift d = kick_grain<Exact>(gm[i], gs[i], gl[i], h, dt, g, rx[i], ry[i], rz[i]);
    worst = std::max(worst, d.disp2);
    if constexpr (Exact) speed2 = std::max(speed2, d.speed2);
  }
  next.disp2 = worst;
  next.speed2 = speed2;
  magnitude = m;
}

// The wall contacts of candidates from wc on whose grain is below g1; returns the next candidate.
// Out of line, so that every sweep runs the same machine code (see evaluate_pair_block).
template <bool Exact>
[[gnu::noinline]] std::uint32_t wall_contacts(std::uint32_t wc, std::uint32_t g1, const std::vector<std::uint32_t>& wall_particle,
                                              const std::int32_t* wall_index, const Wall* walls, const GrainMotion* gm,
                                              const GrainSpin* gs, GrainLoad* gl, double* WS, const ContactParams& pw,
                                              double dt, double magic_f, double magic_t, WallContacts* record,
                                              const std::int64_t* ids) {
  for (; wc < wall_particle.size() && wall_particle[wc] < g1; ++wc) {
    const std::uint32_t i = wall_particle[wc];
    const Wall& w = walls[static_cast<std::size_t>(wall_index[wc])];
    const GrainMotion& m = gm[i];
    const GrainSpin& sp = gs[i];
    double* s = WS + 3 * static_cast<std::size_t>(wc);
    double qx, qy, qz;
    const double ri = m.radius;
    bool touching = w.closest_point(m.x, m.y, m.z, qx, qy, qz);
    double dx = 0, dy = 0, dz = 0, r2 = 0;
    if (touching) {
      dx = m.x - qx; dy = m.y - qy; dz = m.z - qz;
      r2 = dx * dx + dy * dy + dz * dz;
      touching = r2 < ri * ri && r2 > 0.0;
    }
    if (!touching) {
      if (s[0] != 0.0 || s[1] != 0.0 || s[2] != 0.0) s[0] = s[1] = s[2] = 0.0;
      continue;
    }
    const double dist = std::sqrt(r2);
    const double inv = 1.0 / dist;
    const ContactOutput co = evaluate_contact(pw, m.mass, dt, dx * inv, dy * inv, dz * inv, ri - dist, ri, 0.0, m.vx,
                                              m.vy, m.vz, sp.wx, sp.wy, sp.wz, 0, 0, 0, 0, 0, 0, s[0], s[1], s[2]);
    GrainLoad& l = gl[i];
    if constexpr (Exact) {
      l.fx += quantized(co.fx, magic_f); l.fy += quantized(co.fy, magic_f); l.fz += quantized(co.fz, magic_f);
      l.tx += quantized(co.tix, magic_t); l.ty += quantized(co.tiy, magic_t); l.tz += quantized(co.tiz, magic_t);
    } else {
      (void)magic_f; (void)magic_t;
      l.fx += co.fx; l.fy += co.fy; l.fz += co.fz;
      l.tx += co.tix; l.ty += co.tiy; l.tz += co.tiz;
    }
    if (record) {
      record->id.push_back(ids[i]); record->wall.push_back(wall_index[wc]);
      record->force.insert(record->force.end(), {co.fx, co.fy, co.fz});
      record->point.insert(record->point.end(), {qx, qy, qz});
    }
  }
  return wc;
}

}  // namespace

template <bool Record, bool Drift, bool Exact>
void Engine::sweep(const int t, const std::uint64_t epoch, NextDrift& next) {
  const int T = static_cast<int>(part_begin_.size()) - 1;
  ParticleStore& p = particles;
  const double dt = settings.dt, h = 0.5 * dt;
  const double g[3] = {settings.gravity[0], settings.gravity[1], settings.gravity[2]};
  const ContactParams pp = settings.particle, pw = settings.wall;
  GrainMotion* __restrict gm = p.motion.data();
  GrainSpin* __restrict gs = p.spin.data();
  GrainLoad* __restrict gl = p.load.data();
  const std::uint32_t* __restrict off = offsets_.data();
  const std::uint32_t* __restrict nbr = partners_.data();
  const std::uint32_t* __restrict owner = owner_.data();
  double* __restrict S = pair_shear_.data();
  double* __restrict WS = wall_shear_.data();
  const double* __restrict rx = ref_x_.data();
  const double* __restrict ry = ref_y_.data();
  const double* __restrict rz = ref_z_.data();
  const std::size_t ts = static_cast<std::size_t>(t);
  const std::uint32_t b0 = part_begin_[ts], b1 = part_begin_[ts + 1];
  const std::uint32_t own_n = static_cast<std::uint32_t>(p.n_owned);
  // [b0, head_end): grains lower ranges add forces to; [tail_begin, b1): grains with partners in
  // later ranges. Either may be empty; they overlap only in ranges shorter than the pairs' reach.
  const std::uint32_t head_end = head_end_[ts], tail_begin = tail_begin_[ts];
  std::vector<double>& spill_rows = spill_[ts];
  double* __restrict spill = spill_rows.data();
  const double magic_f = 0x1.8p52 * force_quantum_, magic_t = 0x1.8p52 * torque_quantum_;
  const double f_limit = kLimitQuanta * force_quantum_, t_limit = kLimitQuanta * torque_quantum_;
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
    kick_grains<Exact>(gm, gs, gl, rx, ry, rz, a, std::min(e, own_n), h, dt, g, shared, next, load_magnitude);
  };

  PairBlock blk;  // ~150 kB of the thread's stack
  std::uint32_t* __restrict blk_i = blk.i;
  std::uint32_t* __restrict blk_j = blk.j;
  std::uint32_t nb = 0;
  // Evaluates the block and adds its forces to the grains in contact order: the owner i is always
  // in this range, the partner j may be in a later one (then into the spill rows).
  auto flush = [&]() __attribute__((always_inline)) {
    evaluate_pair_block(nb, blk, gm, gs, S, pp, dt);
    const double* o_fx = blk.f[0]; const double* o_fy = blk.f[1]; const double* o_fz = blk.f[2];
    const double* const o_ti[3] = {blk.ti[0], blk.ti[1], blk.ti[2]};
    const double* const o_tj[3] = {blk.tj[0], blk.tj[1], blk.tj[2]};
    // On several threads every contribution is first rounded to a multiple of the quantum, which
    // makes the sums exact.
#if HOURGLASS_DEM_AVX512
    // 8 contacts at a time: their outputs transposed into (x, y, z, 0) quads, each added to a
    // record's force or torque half (x y z 1/m | x y z -) by one 4-lane add; the 0 leaves 1/m
    // as it is. Same additions in the same order as the scalar loop below, 4 instead of 12.
    alignas(64) double quads[3][32];
    const __m512d vmf = _mm512_set1_pd(magic_f), vmt = _mm512_set1_pd(magic_t);
    for (std::uint32_t q0 = 0; q0 < nb; q0 += 8) {
      auto lanes = [&](const double* x, const __m512d magic) {
        if constexpr (Exact) return quantized_lanes(x, magic);
        else return _mm512_load_pd(x);
      };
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
#else
    auto value = [&](double x, double magic) { return Exact ? quantized(x, magic) : x; };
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
#endif
    if constexpr (Record) {
      PairContacts& rp = *rec_p;
      for (std::uint32_t q = 0; q < nb; ++q) {
        const GrainMotion &a = gm[blk_i[q]], &b = gm[blk_j[q]];
        rp.i.push_back(p.id[blk_i[q]]); rp.j.push_back(p.id[blk_j[q]]);
        rp.force.insert(rp.force.end(), {o_fx[q], o_fy[q], o_fz[q]});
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
    wc = wall_contacts<Exact>(wc, g1, wall_particle_, wall_index_.data(), walls.data(), gm, gs, gl, WS, pw, dt, magic_f,
                              magic_t, Record ? rec_w : nullptr, p.id.data());
  };

  // 1. The head (which lower ranges' tails reach) drifts first, for them to start on it.
  prepare(b0, head_end);
  head_ready_[t].value.store(epoch, std::memory_order_release);
  // 2. The tail, whose pairs reach into later ranges: drifted, and its contacts evaluated once
  //    those ranges' heads have drifted, so that the spill rows are complete early.
  prepare(std::max(tail_begin, head_end), b1);
  std::uint32_t wc_tail = static_cast<std::uint32_t>(
      std::lower_bound(wall_particle_.begin() + wall_begin_[ts], wall_particle_.begin() + wall_begin_[ts + 1], tail_begin) -
      wall_particle_.begin());
  if (tail_begin < b1) {
    for (int u = t + 1; u < T && part_begin_[static_cast<std::size_t>(u)] < touch_hi_[ts]; ++u)
      wait_for(head_ready_[u].value);
    // Not before: the threads those heads belong to read the rows of the last step until they
    // start this one.
    std::fill(spill_rows.begin(), spill_rows.end(), 0.0);
    contacts(tail_begin, b1, wc_tail);
  }
  spill_ready_[t].value.store(epoch, std::memory_order_release);
  if constexpr (Record) {
    rec_p = &rec_pairs_[ts];
    rec_w = &rec_walls_[ts];
  }
  // 3. The body, chunk by chunk: drift ahead to the chunk's partners, contacts, kick behind. Its
  //    pairs stay inside the range (those that leave it belong to the tail).
  std::uint32_t wc = wall_begin_[ts];
  std::uint32_t prepared = head_end;  // [head_end, prepared) of the body has drifted
  std::uint32_t hi = b0;
  for (std::uint32_t g0 = b0; g0 < tail_begin;) {
    const std::uint32_t g1 = std::min(tail_begin, g0 + kChunk);
    for (std::uint32_t i = g0; i < g1; ++i)
      if (off[i + 1] > off[i]) hi = std::max(hi, nbr[off[i + 1] - 1] + 1);
    hi = std::min(std::max(hi, g1), tail_begin);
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
      const std::uint32_t s0 = part_begin_[us + 1], s1 = std::min(touch_hi_[us], head_end);
      if (s1 <= std::max(s0, b0)) continue;
      wait_for(spill_ready_[u].value);
    }
    for (std::uint32_t i = b0; i < head_end; ++i) {
      GrainLoad& l = gl[i];
      double f[8] = {0, 0, 0, 0, 0, 0, 0, 0};
      for (int u = 0; u < t; ++u) {
        const std::size_t us = static_cast<std::size_t>(u);
        const std::uint32_t s0 = part_begin_[us + 1];
        if (i < s0 || i >= touch_hi_[us]) continue;
        const double* row = spill_[us].data() + 8 * static_cast<std::size_t>(i - s0);
        for (int c = 0; c < 8; ++c) f[c] += row[c];
      }
      l.fx = f[0] + l.fx; l.fy = f[1] + l.fy; l.fz = f[2] + l.fz;
      l.tx = f[4] + l.tx; l.ty = f[5] + l.ty; l.tz = f[6] + l.tz;
    }
    kick(b0, head_end, true);
  }
  if (Exact && !load_magnitude.within(f_limit, t_limit)) load_out_of_range_[ts] = 1;
  if (timed) {
    ThreadClock& clock = thread_clock_[ts];
    clock.busy += std::chrono::duration<double>(std::chrono::steady_clock::now() - sweep_start - waited).count();
    clock.work += work_prefix_[b1] - work_prefix_[b0];
  }
}

void Engine::capture_history() {
  if (history_captured_) return;
  carried_pairs_.clear();
  carried_walls_.clear();
  const std::size_t n = std::min(particles.size() + 1, offsets_.size()) ;
  // Dense ids (the usual case): the old list is kept whole and the new one finds its springs through
  // the old index of each id, a scan of one short old row. Otherwise sorted (id, id) keys and a
  // binary search per new entry, which took half of a list rebuild at 100k grains.
  std::int64_t id_min = 0, id_max = -1;
  for (std::size_t i = 0; i + 1 < n; ++i) {
    id_min = std::min(id_min, particles.id[i]);
    id_max = std::max(id_max, particles.id[i]);
  }
  carry_by_index_ = id_min >= 0 && id_max < 4 * static_cast<std::int64_t>(particles.size()) + 1024;
  if (carry_by_index_) {
    old_index_of_id_.assign(static_cast<std::size_t>(id_max + 1), kNoIndex);
    for (std::size_t i = 0; i + 1 < n; ++i) old_index_of_id_[static_cast<std::size_t>(particles.id[i])] = static_cast<std::uint32_t>(i);
    old_offsets_.assign(offsets_.begin(), offsets_.begin() + static_cast<std::ptrdiff_t>(n));
    old_partners_.swap(partners_);
    old_shear_.swap(pair_shear_);
  }
  for (std::size_t i = 0; !carry_by_index_ && i + 1 < n; ++i) {
    for (std::uint32_t k = offsets_[i]; k < offsets_[i + 1]; ++k) {
      const double* s = &pair_shear_[3 * static_cast<std::size_t>(k)];
      if (s[0] == 0.0 && s[1] == 0.0 && s[2] == 0.0) continue;
      const std::int64_t a = particles.id[i], b = particles.id[partners_[k]];
      PairKey key{};
      const double sign = a < b ? 1.0 : -1.0;
      key.lo = std::min(a, b); key.hi = std::max(a, b);
      for (int q = 0; q < 3; ++q) key.s[q] = sign * s[q];
      carried_pairs_.push_back(key);
    }
  }
  for (std::size_t c = 0; c < wall_particle_.size(); ++c) {
    const double* s = &wall_shear_[3 * c];
    if (s[0] == 0.0 && s[1] == 0.0 && s[2] == 0.0) continue;
    WallKey key{};
    key.id = particles.id[wall_particle_[c]];
    key.wall = wall_index_[c];
    for (int q = 0; q < 3; ++q) key.s[q] = s[q];
    carried_walls_.push_back(key);
  }
  std::sort(carried_pairs_.begin(), carried_pairs_.end(),
            [](const PairKey& l, const PairKey& r) { return l.lo != r.lo ? l.lo < r.lo : l.hi < r.hi; });
  std::sort(carried_walls_.begin(), carried_walls_.end(),
            [](const WallKey& l, const WallKey& r) { return l.id != r.id ? l.id < r.id : l.wall < r.wall; });
  history_captured_ = true;
  // The old list no longer matches once indices change.
  offsets_.clear();
  partners_.clear();
  pair_shear_.clear();
  wall_particle_.clear();
  wall_index_.clear();
  wall_shear_.clear();
}

void Engine::remove_particles(const std::vector<char>& keep) {
  capture_history();
  particles.compact(keep);
  // Rebuild now: the list must match the indices whenever a checkpoint may be taken.
  if (ready_) rebuild();
  else rebuild_pending_ = true;
}

void Engine::invalidate_forces() {
  // A state taken over from another run may have had another time step: time goes on from here.
  time_origin_ = time_;
  step_origin_ = step_;
  ready_ = false;
  rebuild_pending_ = true;
}

namespace {

// Rows [0, n) in chunks, for work shared among the threads as OpenMP tasks: inside the `single`
// of a parallel region the other threads, waiting at its end, take them; elsewhere the one thread
// runs them all. Chunk c is rows [begin(c), begin(c + 1)).
struct RowChunks {
  std::size_t n, count;
  explicit RowChunks(std::size_t rows) : n(rows), count(std::clamp<std::size_t>(rows / 1024, 1, 32)) {}
  std::size_t begin(std::size_t c) const { return c * n / count; }
  // body(c, first row, end row) for every chunk, a task each; returns once all are done.
  template <class Body>
  void each(const Body& body) const {
    for (std::size_t c = 0; c < count; ++c) {
#pragma omp task default(shared) firstprivate(c)
      body(c, begin(c), begin(c + 1));
    }
#pragma omp taskwait
  }
};

}  // namespace

void Engine::rebuild() {
  capture_history();
  ParticleStore& p = particles;
  const std::size_t n = p.size();
  const double rmax = p.max_radius();
  const double cell = std::max(2.0 * rmax + settings.skin, 1e-12);
  set_quanta(rmax);
  int dims[3];
  for (int k = 0; k < 3; ++k) {
    const double span = settings.domain_hi[k] - settings.domain_lo[k];
    dims[k] = std::clamp(static_cast<int>(std::floor(span / cell)), 1, 1 << 10);
  }
  // Cells are at least `cell` wide; a huge domain gets wider cells, so that the grid stays under
  // ~64M cells (256 MB of cell starts).
  const double kMaxCells = 64.0 * 1024 * 1024;
  const double cells = static_cast<double>(dims[0]) * dims[1] * dims[2];
  if (cells > kMaxCells) {
    const double shrink = std::cbrt(kMaxCells / cells);
    for (int k = 0; k < 3; ++k) dims[k] = std::max(1, static_cast<int>(dims[k] * shrink));
  }
  double width[3];
  for (int k = 0; k < 3; ++k) width[k] = (settings.domain_hi[k] - settings.domain_lo[k]) / dims[k];
  const std::size_t ncell = static_cast<std::size_t>(dims[0]) * dims[1] * dims[2];
  auto cell_coord = [&](double v, int k) {
    const int c = static_cast<int>(std::floor((v - settings.domain_lo[k]) / width[k]));
    return std::clamp(c, 0, dims[k] - 1);
  };
  // The cells are ordered slab by slab along the axis on which the grains spread over the most
  // cells (then the next). A pair reaches at most one slab ahead in index order, so the thinnest
  // slabs make the shortest reach: the sweep's drift-ahead window, and the head and tail a thread
  // shares with its neighbour's range (on a flat bed of 5 cell layers, slabs across z made each
  // of two ranges ~40 % head or tail; across x, ~10 %).
  int c_lo[3] = {dims[0], dims[1], dims[2]}, c_hi[3] = {-1, -1, -1};
  for (std::size_t i = 0; i < n; ++i) {
    const double v[3] = {p.x(i), p.y(i), p.z(i)};
    for (int k = 0; k < 3; ++k) {
      const int c = cell_coord(v[k], k);
      c_lo[k] = std::min(c_lo[k], c);
      c_hi[k] = std::max(c_hi[k], c);
    }
  }
  int axis[3] = {2, 1, 0};  // slowest-varying first; ties keep z, y, x
  std::stable_sort(axis, axis + 3, [&](int a, int b) { return c_hi[a] - c_lo[a] > c_hi[b] - c_lo[b]; });
  auto cell_key = [&](int cx, int cy, int cz) {
    const int c[3] = {cx, cy, cz};
    return (static_cast<std::size_t>(c[axis[0]]) * dims[axis[1]] + c[axis[1]]) * dims[axis[2]] + c[axis[2]];
  };
  cell_of_.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    cell_of_[i] = static_cast<std::uint32_t>(cell_key(cell_coord(p.x(i), 0), cell_coord(p.y(i), 1), cell_coord(p.z(i), 2)));
  // Counting sort by cell: particles of a cell become contiguous, neighbours close in memory.
  cell_start_.assign(ncell + 1, 0);
  for (std::size_t i = 0; i < n; ++i) ++cell_start_[cell_of_[i] + 1];
  for (std::size_t c = 0; c < ncell; ++c) cell_start_[c + 1] += cell_start_[c];
  order_.resize(n);
  {
    fill_.assign(cell_start_.begin(), cell_start_.end() - 1);
    for (std::size_t i = 0; i < n; ++i) order_[fill_[cell_of_[i]]++] = static_cast<std::uint32_t>(i);
  }
  p.permute(order_, permute_scratch_);
  // Cell of each (reordered) particle.
  for (std::size_t c = 0; c < ncell; ++c)
    for (std::uint32_t k = cell_start_[c]; k < cell_start_[c + 1]; ++k) cell_of_[k] = static_cast<std::uint32_t>(c);

  // The list in chunks of rows, each a task: on several threads the others, waiting at the end
  // of the `single` that runs this, take them. Joined in row order, so that the list is the same
  // whoever built which chunk.
  const RowChunks chunks(n);
  chunk_partners_.resize(chunks.count);
  offsets_.assign(n + 1, 0);
  auto build_rows = [&](std::size_t c, std::size_t a, std::size_t e) {
    std::vector<std::uint32_t>& out = chunk_partners_[c];
    out.clear();
    for (std::size_t i = a; i < e; ++i) {
      const std::size_t row_start = out.size();
      const std::uint32_t cl = cell_of_[i];
      int ci[3];
      ci[axis[2]] = static_cast<int>(cl % dims[axis[2]]);
      ci[axis[1]] = static_cast<int>((cl / dims[axis[2]]) % dims[axis[1]]);
      ci[axis[0]] = static_cast<int>(cl / (static_cast<std::size_t>(dims[axis[2]]) * dims[axis[1]]));
      const double xi = p.x(i), yi = p.y(i), zi = p.z(i), ri = p.radius(i);
      for (int dz = -1; dz <= 1; ++dz) {
        const int zz = ci[2] + dz;
        if (zz < 0 || zz >= dims[2]) continue;
        for (int dy = -1; dy <= 1; ++dy) {
          const int yy = ci[1] + dy;
          if (yy < 0 || yy >= dims[1]) continue;
          for (int dx = -1; dx <= 1; ++dx) {
            const int xx = ci[0] + dx;
            if (xx < 0 || xx >= dims[0]) continue;
            const std::size_t cc = cell_key(xx, yy, zz);
            for (std::uint32_t j = std::max<std::uint32_t>(cell_start_[cc], static_cast<std::uint32_t>(i + 1));
                 j < cell_start_[cc + 1]; ++j) {
              const double ex = xi - p.x(j), ey = yi - p.y(j), ez = zi - p.z(j);
              const double cut = ri + p.radius(j) + settings.skin;
              if (ex * ex + ey * ey + ez * ez < cut * cut) out.push_back(j);
            }
          }
        }
      }
      // Keep partners ascending so memory access walks forward.
      std::sort(out.begin() + static_cast<std::ptrdiff_t>(row_start), out.end());
      offsets_[i + 1] = static_cast<std::uint32_t>(out.size() - row_start);  // the row's length, for now
    }
  };
  // Wall candidates, ordered by particle index: the same chunks, in the same tasks' wave.
  chunk_walls_.resize(chunks.count);
  auto wall_rows = [&](std::size_t c, std::size_t a, std::size_t e) {
    std::vector<std::pair<std::uint32_t, std::int32_t>>& out = chunk_walls_[c];
    out.clear();
    for (std::size_t i = a; i < e; ++i) {
      for (std::size_t w = 0; w < walls.size(); ++w) {
        double qx, qy, qz;
        if (!walls[w].closest_point(p.x(i), p.y(i), p.z(i), qx, qy, qz)) continue;
        const double ex = p.x(i) - qx, ey = p.y(i) - qy, ez = p.z(i) - qz;
        const double cut = p.radius(i) + settings.skin;
        if (ex * ex + ey * ey + ez * ez < cut * cut) out.emplace_back(static_cast<std::uint32_t>(i), static_cast<std::int32_t>(w));
      }
    }
  };
  chunks.each([&](std::size_t c, std::size_t a, std::size_t e) {
    build_rows(c, a, e);
    wall_rows(c, a, e);
  });
  for (std::size_t i = 0; i < n; ++i) offsets_[i + 1] += offsets_[i];
  partners_.resize(offsets_[n]);
  for (std::size_t c = 0; c < chunks.count; ++c)
    std::copy(chunk_partners_[c].begin(), chunk_partners_[c].end(), partners_.begin() + offsets_[chunks.begin(c)]);
  set_owners();
  pair_shear_.assign(3 * partners_.size(), 0.0);
  if (carry_by_index_) {
    const std::size_t ids = old_index_of_id_.size();
    auto old_index = [&](std::int64_t pid) {
      return static_cast<std::size_t>(pid) < ids ? old_index_of_id_[static_cast<std::size_t>(pid)] : kNoIndex;
    };
    // Rows are independent: the same chunks as the list, as tasks.
    chunks.each([&](std::size_t, std::size_t a, std::size_t e) {
      for (std::size_t i = a; i < e; ++i) {
        const std::uint32_t oi = old_index(p.id[i]);
        if (oi == kNoIndex) continue;
        for (std::uint32_t k = offsets_[i]; k < offsets_[i + 1]; ++k) {
          const std::uint32_t oj = old_index(p.id[partners_[k]]);
          if (oj == kNoIndex) continue;
          const std::uint32_t lo = std::min(oi, oj), hi = std::max(oi, oj);
          for (std::uint32_t q = old_offsets_[lo]; q < old_offsets_[lo + 1]; ++q) {
            if (old_partners_[q] != hi) continue;
            const double* s = &old_shear_[3 * static_cast<std::size_t>(q)];
            if (s[0] == 0.0 && s[1] == 0.0 && s[2] == 0.0) break;  // as if not carried: +0, not -0
            // The old entry's spring points from its row's grain to its partner's.
            const double sign = oi < oj ? 1.0 : -1.0;
            for (int q3 = 0; q3 < 3; ++q3) pair_shear_[3 * static_cast<std::size_t>(k) + q3] = sign * s[q3];
            break;
          }
        }
      }
    });
    old_offsets_.clear();
    old_partners_.clear();
    old_shear_.clear();
  } else if (!carried_pairs_.empty()) {
    chunks.each([&](std::size_t, std::size_t first, std::size_t end) {
      for (std::size_t i = first; i < end; ++i) {
        for (std::uint32_t k = offsets_[i]; k < offsets_[i + 1]; ++k) {
          const std::int64_t a = p.id[i], b = p.id[partners_[k]];
          const PairKey probe{std::min(a, b), std::max(a, b), {0, 0, 0}};
          auto it = std::lower_bound(carried_pairs_.begin(), carried_pairs_.end(), probe,
                                     [](const PairKey& l, const PairKey& r) { return l.lo != r.lo ? l.lo < r.lo : l.hi < r.hi; });
          if (it == carried_pairs_.end() || it->lo != probe.lo || it->hi != probe.hi) continue;
          const double sign = a < b ? 1.0 : -1.0;
          for (int q = 0; q < 3; ++q) pair_shear_[3 * static_cast<std::size_t>(k) + q] = sign * it->s[q];
        }
      }
    });
  }
  wall_particle_.clear();
  wall_index_.clear();
  for (const auto& out : chunk_walls_)
    for (const auto& [i, w] : out) {
      wall_particle_.push_back(i);
      wall_index_.push_back(w);
    }
  wall_shear_.assign(3 * wall_particle_.size(), 0.0);
  if (!carried_walls_.empty()) {
    for (std::size_t c = 0; c < wall_particle_.size(); ++c) {
      const WallKey probe{p.id[wall_particle_[c]], wall_index_[c], {0, 0, 0}};
      auto it = std::lower_bound(carried_walls_.begin(), carried_walls_.end(), probe,
                                 [](const WallKey& l, const WallKey& r) { return l.id != r.id ? l.id < r.id : l.wall < r.wall; });
      if (it == carried_walls_.end() || it->id != probe.id || it->wall != probe.wall) continue;
      for (int q = 0; q < 3; ++q) wall_shear_[3 * c + q] = it->s[q];
    }
  }
  carried_pairs_.clear();
  carried_walls_.clear();
  history_captured_ = false;
  ref_x_.resize(n); ref_y_.resize(n); ref_z_.resize(n);
  for (std::size_t i = 0; i < n; ++i) { ref_x_[i] = p.x(i); ref_y_[i] = p.y(i); ref_z_[i] = p.z(i); }
  max_disp2_ = 0.0;
  rebuild_pending_ = false;
  ++rebuilds_;
  partition();
}

void Engine::set_quanta(double rmax) {
  const double kn = std::max(settings.particle.kn, settings.wall.kn);
  auto quantum = [](double reference) {
    if (!(reference > 0.0) || !std::isfinite(reference)) reference = 1.0;
    int e = 0;
    std::frexp(reference, &e);  // reference <= 2^e
    return std::ldexp(1.0, e - kQuantumBits);
  };
  force_quantum_ = quantum(kn * rmax);
  torque_quantum_ = quantum(kn * rmax * rmax);
}

void Engine::check_loads_in_range() const {
  if (std::find(load_out_of_range_.begin(), load_out_of_range_.end(), 1) == load_out_of_range_.end()) return;
  std::ostringstream msg;
  msg << "DEM step " << step_ << ": a grain's contact force reached " << kLimitQuanta * force_quantum_
      << " N (or its torque " << kLimitQuanta * torque_quantum_
      << " N m), that of an overlap of a radius or more: grains were placed inside one another, or the time "
         "step is too long for the stiffness (the run cannot go on)";
  throw std::runtime_error(msg.str());
}

bool Engine::pair_touches(std::uint32_t i, std::uint32_t j) const {
  const ParticleStore& p = particles;
  const double dx = p.x(i) - p.x(j), dy = p.y(i) - p.y(j), dz = p.z(i) - p.z(j);
  const double rs = p.radius(i) + p.radius(j);
  return dx * dx + dy * dy + dz * dz < rs * rs;
}

bool Engine::touched_at_build(std::uint32_t i, std::uint32_t j) const {
  const double dx = ref_x_[i] - ref_x_[j], dy = ref_y_[i] - ref_y_[j], dz = ref_z_[i] - ref_z_[j];
  const double rs = particles.radius(i) + particles.radius(j);
  return dx * dx + dy * dy + dz * dz < rs * rs;
}

void Engine::set_owners() {
  owner_.resize(partners_.size());
  for (std::size_t i = 0; i + 1 < offsets_.size(); ++i)
    std::fill(owner_.begin() + offsets_[i], owner_.begin() + offsets_[i + 1], static_cast<std::uint32_t>(i));
}

void Engine::partition() {
  const std::size_t n = particles.size();
  const int T = threads_;
  // The work model: per grain kGrainWeight, per pair candidate one, per wall candidate kWallWeight
  // and per candidate touching at the last build kTouchWeight more. By candidates alone, the
  // compressed bottom of a column (lower indices) gave thread 0 ~40 % more contacts. One thread
  // takes everything: no weights needed.
  work_prefix_.assign(T > 1 ? n + 1 : 0, 0.0);
  if (T > 1) {
    // Grain i's work in work_prefix_[i + 1], then the running sum in place.
    double* work = work_prefix_.data() + 1;
    for (std::size_t i = 0; i < n; ++i) work[i] = kGrainWeight;
    for (std::uint32_t i : wall_particle_) work[i] += kWallWeight;
    // Rows in chunks, as tasks (see rebuild()).
    RowChunks(std::min(n, offsets_.size() > 0 ? offsets_.size() - 1 : 0)).each([&](std::size_t, std::size_t a, std::size_t e) {
      for (std::size_t i = a; i < e; ++i)
        for (std::uint32_t k = offsets_[i]; k < offsets_[i + 1]; ++k)
          work[i] += 1.0 + (touched_at_build(static_cast<std::uint32_t>(i), partners_[k]) ? kTouchWeight : 0.0);
    });
    for (std::size_t i = 0; i < n; ++i) work_prefix_[i + 1] += work_prefix_[i];
  }
  if (share_.size() != static_cast<std::size_t>(T)) {
    fixed_shares_ = false;
    share_.assign(static_cast<std::size_t>(T), 1.0 / T);
  }
  thread_clock_ = std::make_unique<ThreadClock[]>(static_cast<std::size_t>(T));
  split_work();
}

void Engine::rebalance() {
  if (fixed_shares_) return;
  const std::size_t T = share_.size();
  // Each thread's speed over the last steps, in model work per second of its own sweep (waits
  // excluded). The new shares go halfway to the speeds' proportions: one slow interval (the
  // thread was interrupted) moves the split only partly.
  std::vector<double> speed(T, 0.0);
  double speed_sum = 0.0;
  for (std::size_t t = 0; t < T; ++t) {
    const ThreadClock& c = thread_clock_[t];
    if (!(c.busy > 0.0) || !(c.work > 0.0)) return;  // nothing measured yet
    speed[t] = c.work / c.busy;
    speed_sum += speed[t];
  }
  for (std::size_t t = 0; t < T; ++t) {
    share_[t] = 0.5 * share_[t] + 0.5 * speed[t] / speed_sum;
    thread_clock_[t].busy = thread_clock_[t].work = 0.0;
  }
  split_work();
}

void Engine::split_work() {
  const std::size_t n = particles.size();
  const int T = threads_;
  part_begin_.assign(static_cast<std::size_t>(T) + 1, 0);
  // Contiguous ranges holding share_[t] of the modelled work each.
  int t = 1;
  if (T > 1) {
    const double total = work_prefix_[n];
    double target = 0.0;
    for (std::size_t i = 0; i < n && t < T; ++i) {
      while (t < T && work_prefix_[i + 1] >= (target + share_[static_cast<std::size_t>(t) - 1]) * total) {
        target += share_[static_cast<std::size_t>(t) - 1];
        part_begin_[static_cast<std::size_t>(t++)] = static_cast<std::uint32_t>(i + 1);
      }
    }
  }
  for (; t <= T; ++t) part_begin_[static_cast<std::size_t>(t)] = static_cast<std::uint32_t>(n);
  part_begin_[static_cast<std::size_t>(T)] = static_cast<std::uint32_t>(n);
  wall_begin_.assign(static_cast<std::size_t>(T) + 1, 0);
  touch_hi_.assign(static_cast<std::size_t>(T), 0);
  head_end_.assign(static_cast<std::size_t>(T), 0);
  tail_begin_.assign(static_cast<std::size_t>(T), 0);
  for (int u = 0; u <= T; ++u) {
    wall_begin_[static_cast<std::size_t>(u)] = static_cast<std::uint32_t>(
        std::lower_bound(wall_particle_.begin(), wall_particle_.end(), part_begin_[static_cast<std::size_t>(u)]) -
        wall_particle_.begin());
  }
  for (int u = 0; u < T; ++u) {
    const std::uint32_t b0 = part_begin_[static_cast<std::size_t>(u)], b1 = part_begin_[static_cast<std::size_t>(u) + 1];
    std::uint32_t hi = b1, tail = b1;  // tail: the first grain with a partner at b1 or beyond
    for (std::uint32_t i = b0; i < b1; ++i) {
      if (offsets_[i + 1] == offsets_[i]) continue;
      const std::uint32_t last = partners_[offsets_[i + 1] - 1];
      hi = std::max(hi, last + 1);
      if (last >= b1 && tail == b1) tail = i;
    }
    touch_hi_[static_cast<std::size_t>(u)] = hi;
    tail_begin_[static_cast<std::size_t>(u)] = tail;
  }
  std::uint32_t reach = 0;  // end of the window the lower ranges' pairs reach
  spill_.resize(static_cast<std::size_t>(T));
  for (int u = 0; u < T; ++u) {
    const std::uint32_t b0 = part_begin_[static_cast<std::size_t>(u)], b1 = part_begin_[static_cast<std::size_t>(u) + 1];
    head_end_[static_cast<std::size_t>(u)] = std::clamp(reach, b0, b1);
    reach = std::max(reach, touch_hi_[static_cast<std::size_t>(u)]);
    spill_[static_cast<std::size_t>(u)].assign(8 * static_cast<std::size_t>(touch_hi_[static_cast<std::size_t>(u)] - b1), 0.0);
  }
  if (flag_count_ != T) {
    head_ready_ = std::make_unique<EpochFlag[]>(static_cast<std::size_t>(T));
    spill_ready_ = std::make_unique<EpochFlag[]>(static_cast<std::size_t>(T));
    reports_ = std::make_unique<StepReport[]>(static_cast<std::size_t>(T));
    flag_count_ = T;
  }
}

Snapshot Engine::snapshot(bool with_contacts) const {
  Snapshot s;
  const ParticleStore& p = particles;
  const std::size_t n = p.n_owned;
  s.time = time_;
  s.step = step_;
  s.id.assign(p.id.begin(), p.id.begin() + static_cast<std::ptrdiff_t>(n));
  s.position.resize(3 * n);
  s.velocity.resize(3 * n);
  s.angular_velocity.resize(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    s.position[3 * i] = p.x(i); s.position[3 * i + 1] = p.y(i); s.position[3 * i + 2] = p.z(i);
    s.velocity[3 * i] = p.vx(i); s.velocity[3 * i + 1] = p.vy(i); s.velocity[3 * i + 2] = p.vz(i);
    s.angular_velocity[3 * i] = p.wx(i); s.angular_velocity[3 * i + 1] = p.wy(i);
    s.angular_velocity[3 * i + 2] = p.wz(i);
  }
  s.radius.resize(n);
  s.mass.resize(n);
  for (std::size_t i = 0; i < n; ++i) { s.radius[i] = p.radius(i); s.mass[i] = p.mass(i); }
  if (with_contacts && recorded_valid_) {
    s.has_contacts = true;
    // Each range's body, then its tail: the contacts in the order of their owners' indices.
    for (std::size_t t = 0; t < rec_pairs_.size(); ++t) {
      for (const PairContacts* rp : {&rec_pairs_[t], &rec_tail_pairs_[t]}) {
        s.pair_contacts.i.insert(s.pair_contacts.i.end(), rp->i.begin(), rp->i.end());
        s.pair_contacts.j.insert(s.pair_contacts.j.end(), rp->j.begin(), rp->j.end());
        s.pair_contacts.force.insert(s.pair_contacts.force.end(), rp->force.begin(), rp->force.end());
        s.pair_contacts.branch.insert(s.pair_contacts.branch.end(), rp->branch.begin(), rp->branch.end());
      }
      for (const WallContacts* rw : {&rec_walls_[t], &rec_tail_walls_[t]}) {
        s.wall_contacts.id.insert(s.wall_contacts.id.end(), rw->id.begin(), rw->id.end());
        s.wall_contacts.wall.insert(s.wall_contacts.wall.end(), rw->wall.begin(), rw->wall.end());
        s.wall_contacts.force.insert(s.wall_contacts.force.end(), rw->force.begin(), rw->force.end());
        s.wall_contacts.point.insert(s.wall_contacts.point.end(), rw->point.begin(), rw->point.end());
      }
    }
  }
  return s;
}

double Engine::translational_energy() const {
  double e = 0.0;
  const ParticleStore& p = particles;
  for (std::size_t i = 0; i < p.n_owned; ++i)
    e += 0.5 * p.mass(i) * (p.vx(i) * p.vx(i) + p.vy(i) * p.vy(i) + p.vz(i) * p.vz(i));
  return e;
}

double Engine::rotational_energy() const {
  double e = 0.0;
  const ParticleStore& p = particles;
  for (std::size_t i = 0; i < p.n_owned; ++i)
    e += 0.5 / p.inv_inertia(i) * (p.wx(i) * p.wx(i) + p.wy(i) * p.wy(i) + p.wz(i) * p.wz(i));
  return e;
}

double Engine::elastic_energy() const {
  const ParticleStore& p = particles;
  double e = 0.0;
  for (std::size_t i = 0; i + 1 < offsets_.size(); ++i) {
    for (std::uint32_t k = offsets_[i]; k < offsets_[i + 1]; ++k) {
      const std::uint32_t j = partners_[k];
      const double dx = p.x(i) - p.x(j), dy = p.y(i) - p.y(j), dz = p.z(i) - p.z(j);
      const double d = std::sqrt(dx * dx + dy * dy + dz * dz);
      const double ov = p.radius(i) + p.radius(j) - d;
      if (ov <= 0.0) continue;
      const double* s = &pair_shear_[3 * static_cast<std::size_t>(k)];
      e += 0.5 * settings.particle.kn * ov * ov + 0.5 * settings.particle.kt * (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
    }
  }
  for (std::size_t c = 0; c < wall_particle_.size(); ++c) {
    const std::uint32_t i = wall_particle_[c];
    double qx, qy, qz;
    if (!walls[static_cast<std::size_t>(wall_index_[c])].closest_point(p.x(i), p.y(i), p.z(i), qx, qy, qz)) continue;
    const double d = std::sqrt((p.x(i) - qx) * (p.x(i) - qx) + (p.y(i) - qy) * (p.y(i) - qy) + (p.z(i) - qz) * (p.z(i) - qz));
    const double ov = p.radius(i) - d;
    if (ov <= 0.0) continue;
    const double* s = &wall_shear_[3 * c];
    e += 0.5 * settings.wall.kn * ov * ov + 0.5 * settings.wall.kt * (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
  }
  return e;
}

Engine::Overlap Engine::largest_overlap() const {
  const ParticleStore& p = particles;
  Overlap worst;
  for (std::size_t i = 0; i + 1 < offsets_.size(); ++i) {
    for (std::uint32_t k = offsets_[i]; k < offsets_[i + 1]; ++k) {
      const std::uint32_t j = partners_[k];
      const double dx = p.x(i) - p.x(j), dy = p.y(i) - p.y(j), dz = p.z(i) - p.z(j);
      const double ov = p.radius(i) + p.radius(j) - std::sqrt(dx * dx + dy * dy + dz * dz);
      if (ov > worst.overlap) worst = Overlap{ov, static_cast<std::uint32_t>(i), j, -1};
    }
  }
  for (std::size_t c = 0; c < wall_particle_.size(); ++c) {
    const std::uint32_t i = wall_particle_[c];
    double qx, qy, qz;
    if (!walls[static_cast<std::size_t>(wall_index_[c])].closest_point(p.x(i), p.y(i), p.z(i), qx, qy, qz)) continue;
    const double d = std::sqrt((p.x(i) - qx) * (p.x(i) - qx) + (p.y(i) - qy) * (p.y(i) - qy) + (p.z(i) - qz) * (p.z(i) - qz));
    const double ov = p.radius(i) - d;
    if (ov > worst.overlap) worst = Overlap{ov, i, 0, wall_index_[c]};
  }
  return worst;
}

void Engine::contacts_per_particle(std::vector<std::uint32_t>& out) const {
  const ParticleStore& p = particles;
  out.assign(p.size(), 0);
  for (std::size_t i = 0; i + 1 < offsets_.size(); ++i) {
    for (std::uint32_t k = offsets_[i]; k < offsets_[i + 1]; ++k) {
      const std::uint32_t j = partners_[k];
      if (pair_touches(static_cast<std::uint32_t>(i), j)) { ++out[i]; ++out[j]; }
    }
  }
  for (std::size_t c = 0; c < wall_particle_.size(); ++c) {
    const std::uint32_t i = wall_particle_[c];
    double qx, qy, qz;
    if (!walls[static_cast<std::size_t>(wall_index_[c])].closest_point(p.x(i), p.y(i), p.z(i), qx, qy, qz)) continue;
    const double d2 = (p.x(i) - qx) * (p.x(i) - qx) + (p.y(i) - qy) * (p.y(i) - qy) + (p.z(i) - qz) * (p.z(i) - qz);
    if (d2 < p.radius(i) * p.radius(i)) ++out[i];
  }
}

std::size_t Engine::contact_count() const {
  std::vector<std::uint32_t> per;
  contacts_per_particle(per);
  // Pairs count twice, walls once: recount directly.
  std::size_t pairs = 0, wallc = 0;
  for (std::size_t i = 0; i + 1 < offsets_.size(); ++i)
    for (std::uint32_t k = offsets_[i]; k < offsets_[i + 1]; ++k)
      if (pair_touches(static_cast<std::uint32_t>(i), partners_[k])) ++pairs;
  std::size_t total = 0;
  for (auto c : per) total += c;
  wallc = total - 2 * pairs;
  return pairs + wallc;
}

std::vector<Engine::ThreadShare> Engine::thread_shares() const {
  std::vector<ThreadShare> out;
  for (std::size_t t = 0; t + 1 < part_begin_.size(); ++t) {
    ThreadShare sh;
    sh.grains = part_begin_[t + 1] - part_begin_[t];
    for (std::uint32_t i = part_begin_[t]; i < part_begin_[t + 1] && i + 1 < offsets_.size(); ++i)
      for (std::uint32_t k = offsets_[i]; k < offsets_[i + 1]; ++k) {
        ++sh.candidates;
        if (pair_touches(i, partners_[k])) ++sh.contacts;
      }
    sh.wall_candidates = wall_begin_[t + 1] - wall_begin_[t];
    out.push_back(sh);
  }
  return out;
}

EngineState Engine::export_state() const {
  EngineState s;
  s.time = time_;
  s.step = step_;
  s.time_origin = time_origin_;
  s.step_origin = step_origin_;
  s.particles = particles;
  s.ref_x = ref_x_; s.ref_y = ref_y_; s.ref_z = ref_z_;
  s.offsets = offsets_; s.partners = partners_; s.pair_shear = pair_shear_;
  s.wall_particle = wall_particle_; s.wall_index = wall_index_; s.wall_shear = wall_shear_;
  s.ready = ready_ && offsets_.size() == particles.size() + 1;
  s.rebuild_pending = rebuild_pending_;
  s.rebuilds = rebuilds_;
  return s;
}

void Engine::import_state(EngineState s) {
  time_ = s.time;
  step_ = s.step;
  time_origin_ = s.time_origin;
  step_origin_ = s.step_origin;
  particles = std::move(s.particles);
  rebuilds_ = s.rebuilds;
  history_captured_ = false;
  carried_pairs_.clear();
  carried_walls_.clear();
  if (s.ready && s.offsets.size() == particles.size() + 1) {
    ref_x_ = std::move(s.ref_x); ref_y_ = std::move(s.ref_y); ref_z_ = std::move(s.ref_z);
    offsets_ = std::move(s.offsets); partners_ = std::move(s.partners); pair_shear_ = std::move(s.pair_shear);
    wall_particle_ = std::move(s.wall_particle); wall_index_ = std::move(s.wall_index);
    wall_shear_ = std::move(s.wall_shear);
    set_owners();
    set_quanta(particles.max_radius());
    ready_ = true;
    rebuild_pending_ = s.rebuild_pending;
    partition();
  } else {
    offsets_ = std::move(s.offsets); partners_ = std::move(s.partners); pair_shear_ = std::move(s.pair_shear);
    wall_particle_ = std::move(s.wall_particle); wall_index_ = std::move(s.wall_index);
    wall_shear_ = std::move(s.wall_shear);
    if (offsets_.size() != particles.size() + 1) {
      offsets_.clear(); partners_.clear(); pair_shear_.clear();
      wall_particle_.clear(); wall_index_.clear(); wall_shear_.clear();
    }
    ready_ = false;
    rebuild_pending_ = true;
  }
}

}  // namespace hourglass::dem
