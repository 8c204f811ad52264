#include "hourglass/analysis/ramp_fit.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "hourglass/core/error.hpp"

namespace hourglass::analysis {

RampFit ramp_fit_at(std::span<const double> x, std::span<const double> y, double break_x) {
  if (x.size() != y.size()) throw Error("ramp fit: x and y differ in length");
  // Straight line in u = min(x, x_b).
  double su = 0, sy = 0, suu = 0, suy = 0;
  const auto n = static_cast<double>(x.size());
  for (std::size_t k = 0; k < x.size(); ++k) {
    const double u = std::min(x[k], break_x);
    su += u;
    sy += y[k];
    suu += u * u;
    suy += u * y[k];
  }
  const double det = n * suu - su * su;
  if (x.size() < 2 || !(det > 1e-12 * n * suu))
    throw Error("ramp fit: fewer than two distinct points below the break at " + std::to_string(break_x));
  RampFit f;
  f.gradient = (n * suy - su * sy) / det;
  f.intercept = (sy - f.gradient * su) / n;
  f.break_x = break_x;
  f.points = x.size();
  for (std::size_t k = 0; k < x.size(); ++k) {
    const double r = y[k] - f.intercept - f.gradient * std::min(x[k], break_x);
    f.rss += r * r;
  }
  return f;
}

RampFit ramp_plateau_fit(std::span<const double> x, std::span<const double> y,
                         std::span<const double> break_candidates) {
  RampFit best;
  best.rss = std::numeric_limits<double>::infinity();
  for (double b : break_candidates) {
    std::size_t below = 0, above = 0;
    for (double v : x) (v < b ? below : above) += 1;
    if (below < 2 || above < 1) continue;
    const RampFit f = ramp_fit_at(x, y, b);
    if (f.rss < best.rss) best = f;
  }
  if (!std::isfinite(best.rss)) throw Error("ramp fit: no break candidate leaves two points on the ramp and one above");
  return best;
}

}  // namespace hourglass::analysis
