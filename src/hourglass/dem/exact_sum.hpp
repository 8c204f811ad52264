#pragma once
// Exact sums: every contribution to a force or torque is rounded to a multiple of a quantum, a
// power of two 2^-kQuantumBits of the one at or above the reference (the contact model's force at
// an overlap of a whole radius: stiffness x largest radius for the linear law), on one thread as
// on several. Sums of such multiples stay below 2^53 quanta, where a double holds every multiple
// exactly, so each addition is exact and a sum is the same bits in any order: whatever the number
// of threads and the split of the grains among them. The rounding is (x + M) - M with
// M = 1.5 2^52 quanta, right for |x| < 2^51 quanta (1-2x the reference); a sum beyond that means
// grains inside one another and stops the run (ExactSumRangeError, watchdog.hpp). The resolution is 2^-51 of the reference: ~1e-9 N for the paper's grains, whose
// weight is 1.2 N.
#include <cstdint>
#include <vector>

namespace hourglass::dem {

inline constexpr int kQuantumBits = 51;
inline constexpr double kLimitQuanta = 0x1p51;
inline double quantized(double x, double magic) { return (x + magic) - magic; }

struct ExactSum {
  double force_quantum = 1.0, torque_quantum = 1.0;  // [N], [N m]
  // Per thread: set by a sweep that met a sum beyond the range of exact sums.
  std::vector<char> out_of_range;

  // The quanta for a reference force [N] (the contact model's force at an overlap of the largest
  // radius, Model::reference_force) and the largest radius rmax [m] of the grains (torques).
  void set_quanta(double reference_force, double rmax);
  // The magic numbers of quantized() and the limits of the range check.
  double force_magic() const { return 0x1.8p52 * force_quantum; }
  double torque_magic() const { return 0x1.8p52 * torque_quantum; }
  double force_limit() const { return kLimitQuanta * force_quantum; }
  double torque_limit() const { return kLimitQuanta * torque_quantum; }
  void reset(int threads) { out_of_range.assign(static_cast<std::size_t>(threads), 0); }
  // Throws ExactSumRangeError (watchdog.hpp) if a sweep since reset() met a sum beyond the range
  // (the steps since reset(): for the message).
  void check(std::int64_t first_step, std::int64_t last_step) const;
};

}  // namespace hourglass::dem
