#pragma once
// The "ramp then plateau" profile y = a + G min(x, x_b), fitted by least squares.
//
// Why: on the axis of a flat-bottomed silo whose column is only a few outlet sizes high (the
// reduced presets), the contact pressure rises from the outlet and then saturates (Janssen): a
// straight line over a fixed window straddles both regimes, and its slope then depends on where
// the window ends relative to the saturation height of each run. The ramp model measures the
// gradient of the rise itself. Given x_b the model is linear in (a, G); x_b is the candidate with
// the smallest residual sum of squares.
#include <cstddef>
#include <span>

namespace hourglass::analysis {

struct RampFit {
  double intercept = 0.0;  // a: the value at x = 0 (extrapolated along the ramp)
  double gradient = 0.0;   // G: slope of the ramp, below x_b
  double break_x = 0.0;    // x_b: where the ramp meets the plateau a + G x_b
  double rss = 0.0;        // residual sum of squares
  std::size_t points = 0;
};

// With x_b fixed. Needs at least two points with distinct min(x, x_b); throws Error otherwise.
RampFit ramp_fit_at(std::span<const double> x, std::span<const double> y, double break_x);

// x_b chosen among `break_candidates` (each must leave at least two points on the ramp and one on
// the plateau, or it is skipped). Throws Error if no candidate qualifies.
RampFit ramp_plateau_fit(std::span<const double> x, std::span<const double> y,
                         std::span<const double> break_candidates);

}  // namespace hourglass::analysis
