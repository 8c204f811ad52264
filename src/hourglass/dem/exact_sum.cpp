#include "hourglass/dem/exact_sum.hpp"

#include "hourglass/dem/watchdog.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace hourglass::dem {

void ExactSum::set_quanta(double reference_force, double rmax) {
  auto quantum = [](double reference) {
    if (!(reference > 0.0) || !std::isfinite(reference)) reference = 1.0;
    int e = 0;
    std::frexp(reference, &e);  // reference <= 2^e
    return std::ldexp(1.0, e - kQuantumBits);
  };
  force_quantum = quantum(reference_force);
  torque_quantum = quantum(reference_force * rmax);
}

void ExactSum::check(std::int64_t first_step, std::int64_t last_step) const {
  if (std::find(out_of_range.begin(), out_of_range.end(), 1) == out_of_range.end()) return;
  std::ostringstream fact;
  fact << "in DEM steps " << first_step << " to " << last_step << " a grain's contact force reached " << force_limit()
       << " N (or its torque " << torque_limit() << " N m), that of an overlap of a radius or more, beyond the range of exact sums";
  throw ExactSumRangeError(fact.str());
}

ExactSumRangeError::ExactSumRangeError(const std::string& fact)
    : WatchdogError("the watchdog stopped the run: " + fact +
                    ": grains were placed inside one another, or the time step is too long for the stiffness (the run "
                    "cannot go on)"),
      fact_(fact) {}

}  // namespace hourglass::dem
