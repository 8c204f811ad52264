#pragma once
// The physical-sanity watchdog of a silo run: a state that no valid run can reach (a blow-up, a
// leak, grains thrown out of the silo) stops the run before it is logged, snapshotted or
// checkpointed. Checked at every log row, snapshot and checkpoint: O(N + list) each, far less
// than the steps between them. Keys [watchdog] in docs/config_run.md.
#include "hourglass/core/error.hpp"
#include "hourglass/dem/engine.hpp"
#include "hourglass/dem/silo_config.hpp"

namespace hourglass::dem {

class WatchdogError : public Error {
 public:
  using Error::Error;
};

// A sum of the exact sums beyond their range (ExactSum::check): a blow-up found by the steps
// themselves, often before the state shows its cause, so SiloSimulation::run steps on for the
// checks below to name it. fact(): what was met, in which steps.
class ExactSumRangeError : public WatchdogError {
 public:
  explicit ExactSumRangeError(const std::string& fact);
  const std::string& fact() const { return fact_; }

 private:
  std::string fact_;
};

// Throws WatchdogError naming the first problem, the grain and the key that bounds it:
// non-finite positions or velocities (always); with config.watchdog: a centre more than
// watchdog.box_margin outside the walls' box (top, sides; below the outlet grains are re-inserted
// or removed), a centre below
// the bottom while it is closed (`bottom_closed`: settling, or a zero outlet), an overlap deeper
// than watchdog.max_overlap d, a kinetic energy above watchdog.energy_factor * energy_reference [J].
void check_physical_sanity(const Engine& engine, const SiloConfig& config, bool bottom_closed, double energy_reference);

}  // namespace hourglass::dem
