#pragma once
// The block of touching pairs the pair kernel evaluates together, and the sizes of the sweep's
// contact loop. Internal to engine_step.cpp (through pair_kernel.hpp).
#include <cstdint>

#include "hourglass/dem/contact/models.hpp"
#include "hourglass/dem/particles.hpp"

namespace hourglass::dem {
namespace {

// List entries per chunk of the touch test (the block is flushed between chunks, never inside one).
constexpr std::uint32_t kMaxTouch = 64;
// How far ahead (list entries) the touch test prefetches the springs and the list: the hardware
// prefetcher alone lets these streams stall from 60k grains on (+5 % there, +2 % at 100k, 20k
// unchanged; bench/README.md).
constexpr std::uint32_t kListPrefetch = 1024;
// Touching pairs evaluated together in SIMD lanes.
constexpr std::uint32_t kBlock = 512;
// Species pairs the pair kernel sorts a block by (EngineSettings::materials: at most 16 species).
constexpr std::uint32_t kMaxSpecies = 16, kMaxPairTypes = kMaxSpecies * kMaxSpecies;

// A block of touching pairs (i < j in list order, so i never decreases along the block) and the
// per-contact arrays the SIMD kernel reads and writes with unit stride.
struct PairBlock {
  // Fields of each side staged per contact: x y z radius vx vy vz mass (GrainMotion) wx wy wz.
  static constexpr int kFields = 11;
  alignas(64) std::uint32_t i[kBlock + 8], j[kBlock + 8], k[kBlock + 8];  // 8 spare for the vector tail
  alignas(64) std::uint32_t pair[kBlock];  // several species: each contact's species pair (pair_kernel.hpp)
  alignas(64) double own[kFields][kBlock], other[kFields][kBlock];
  alignas(64) double spring[kHistoryWidth][kBlock];  // the contacts' springs after the step
  alignas(64) double f[3][kBlock], ti[3][kBlock], tj[3][kBlock];
};

}  // namespace
}  // namespace hourglass::dem
