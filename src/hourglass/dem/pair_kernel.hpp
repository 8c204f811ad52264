#pragma once
// The pair kernel: a block of touching pairs (found by the touch test) staged, evaluated by the
// contact law in SIMD lanes and its springs written back; its forces are then added into the
// grains' records (add_block_loads). The AVX-512 and portable pieces are in pair_kernel_avx512.hpp
// and pair_kernel_portable.hpp. Internal to engine_step.cpp.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "hourglass/dem/contact/models.hpp"
#include "hourglass/dem/pair_block.hpp"
#include "hourglass/dem/pair_kernel_avx512.hpp"
#include "hourglass/dem/pair_kernel_portable.hpp"
#include "hourglass/dem/simd.hpp"

namespace hourglass::dem {
namespace {

// The history of lane q as the model sees it: h[c] is spring[c][q] of the block, so the SIMD loop
// reads and writes it with unit stride (a per-lane local array would become a scatter).
struct LaneHistory {
  double (*rows)[kBlock];  // blk.spring (+ the rows before this piece's)
  std::uint32_t q;
  HOURGLASS_HD_INLINE double& operator[](int c) const { return rows[c][q]; }
  HOURGLASS_HD_INLINE LaneHistory operator+(int n) const { return {rows + n, q}; }
};

// Several species: sorts the block's contacts by species pair (counting sort, stable) and gives
// the runs of each pair present: contacts [group[g], group[g + 1]) are of pair pair_of[g]; returns
// the number of runs.
inline std::uint32_t sort_by_species_pair(std::uint32_t nb, PairBlock& blk, const GrainSpin* spin,
                                          std::uint32_t species, std::uint32_t* group, std::uint32_t* pair_of) {
  const std::uint32_t types = species * species;
  std::uint32_t count[kMaxPairTypes + 1] = {};
  for (std::uint32_t q = 0; q < nb; ++q) {
    blk.pair[q] = std::uint32_t{spin[blk.i[q]].species} * species + spin[blk.j[q]].species;
    ++count[blk.pair[q] + 1];
  }
  std::uint32_t groups = 0;
  for (std::uint32_t t = 0; t < types; ++t) {
    if (count[t + 1] > 0) {
      group[groups] = count[t];
      pair_of[groups++] = t;
    }
    count[t + 1] += count[t];
  }
  group[groups] = nb;
  std::uint32_t i[kBlock], j[kBlock], k[kBlock];
  for (std::uint32_t q = 0; q < nb; ++q) {
    const std::uint32_t at = count[blk.pair[q]]++;
    i[at] = blk.i[q]; j[at] = blk.j[q]; k[at] = blk.k[q];
  }
  std::copy(i, i + nb, blk.i);
  std::copy(j, j + nb, blk.j);
  std::copy(k, k + nb, blk.k);
  return groups;
}

// Evaluates a block of touching pairs with the contact model into per-contact outputs, then
// writes the histories back with scalar stores (an 8-lane scatter is slower still than a gather).
// No writes to shared particle data in the SIMD loop, so the lanes are independent. Flattened: the
// loop runs in SIMD lanes only if the model is inlined into it, which GCC's size heuristics do not
// guarantee once the caller has several instantiations. One copy of the machine code per model
// for every sweep, so that a contact's force is the same bits wherever the thread split puts it
// (the exact multi-thread sums rely on every contribution being the same): see
// HOURGLASS_DEM_ONE_COPY.
//
// Mixed (several species): the block is first sorted by the contacts' species pair (species_i *
// species + species_j; stable, so each pair's contacts keep their order), and the SIMD loop runs
// over each pair's run of contacts with that pair's Params, table[pair]; otherwise over the whole
// block with pp. (GCC makes no gathers of a gathered struct's fields: a per-lane table[pair] ran
// the loop scalar.) A contact's outputs are the same bits in either order.
template <ContactLaw Model, bool Mixed>
[[gnu::flatten, HOURGLASS_DEM_ONE_COPY]] void evaluate_pair_block(std::uint32_t nb, PairBlock& blk,
                                                                  const GrainMotion* motion, const GrainSpin* spin,
                                                                  double* __restrict S,
                                                                  const typename Model::Params pp,
                                                                  const typename Model::Params* __restrict table,
                                                                  const std::uint32_t species, const double dt) {
  constexpr int H = Model::kHistory;
  static_assert(H <= kHistoryWidth, "the history is stored kHistoryWidth doubles per contact");
  using Params = typename Model::Params;
  // Contacts [group[g], group[g + 1]) are of species pair pair_of[g] (one group without Mixed).
  constexpr std::uint32_t kGroups = Mixed ? kMaxPairTypes : 1;
  std::uint32_t groups = 1, group[kGroups + 1], pair_of[kGroups];
  group[0] = 0; group[1] = nb; pair_of[0] = 0;
  if constexpr (Mixed) groups = sort_by_species_pair(nb, blk, spin, species, group, pair_of);
  else (void)table, (void)species;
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
  double* __restrict ofx = blk.f[0]; double* __restrict ofy = blk.f[1]; double* __restrict ofz = blk.f[2];
  double* __restrict otix = blk.ti[0]; double* __restrict otiy = blk.ti[1]; double* __restrict otiz = blk.ti[2];
  double* __restrict otjx = blk.tj[0]; double* __restrict otjy = blk.tj[1]; double* __restrict otjz = blk.tj[2];
  for (std::uint32_t g = 0; g < groups; ++g) {
    const Params p = Mixed ? table[pair_of[g]] : pp;
    const std::uint32_t q1 = group[g + 1];
#pragma omp simd
    for (std::uint32_t q = group[g]; q < q1; ++q) {
      const int kh = kHistoryWidth * static_cast<int>(bk[q]);
      const double dx = xi[q] - xj[q], dy = yi[q] - yj[q], dz = zi[q] - zj[q];
      const double dist = std::sqrt(dx * dx + dy * dy + dz * dz);
      const double inv = 1.0 / dist;
      const double rs = ri[q] + rj[q];
      for (int c = 0; c < H; ++c) blk.spring[c][q] = S[kh + c];
      const ContactInput in{dx * inv, dy * inv, dz * inv, rs - dist, ri[q], rj[q], ri[q] * rj[q] / rs,
                            mi[q] * mj[q] / (mi[q] + mj[q]), vxi[q] - vxj[q], vyi[q] - vyj[q], vzi[q] - vzj[q],
                            wxi[q], wyi[q], wzi[q], wxj[q], wyj[q], wzj[q], dt};
      const ContactOutput c = Model::evaluate(p, in, LaneHistory{blk.spring, q});
      ofx[q] = c.fx; ofy[q] = c.fy; ofz[q] = c.fz;
      otix[q] = c.tix; otiy[q] = c.tiy; otiz[q] = c.tiz;
      otjx[q] = c.tjx; otjy[q] = c.tjy; otjz[q] = c.tjz;
    }
  }
  for (std::uint32_t q = 0; q < nb; ++q) {
    double* sk = S + kHistoryWidth * static_cast<std::size_t>(bk[q]);
    for (int e = 0; e < H; ++e) sk[e] = blk.spring[e][q];
  }
}

}  // namespace
}  // namespace hourglass::dem
