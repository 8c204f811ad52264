// The ramp-plateau fit behind the axial contact-pressure gradient.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "hourglass/analysis/ramp_fit.hpp"
#include "hourglass/core/error.hpp"

using namespace hourglass;
using namespace hourglass::analysis;

namespace {
std::vector<double> grid(double lo, double hi, double step) {
  std::vector<double> v;
  for (double x = lo; x <= hi + 1e-12; x += step) v.push_back(x);
  return v;
}
}  // namespace

TEST(RampFit, RecoversExactRampAndBreak) {
  const auto x = grid(0.0, 0.6, 0.01);
  std::vector<double> y;
  for (double v : x) y.push_back(1200.0 + 7.0e4 * std::min(v, 0.23));
  const auto cands = grid(0.05, 0.55, 0.01);
  const RampFit f = ramp_plateau_fit(x, y, cands);
  EXPECT_NEAR(f.break_x, 0.23, 1e-12);
  EXPECT_NEAR(f.gradient, 7.0e4, 1e-6);
  EXPECT_NEAR(f.intercept, 1200.0, 1e-8);
  EXPECT_LT(f.rss, 1e-12);
}

TEST(RampFit, NoisyRampGradientWithinErrors) {
  // 200 noisy realisations: the mean gradient is unbiased and its scatter is what least squares
  // predicts for the ramp points alone, not spoiled by the plateau.
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 500.0);
  const auto x = grid(0.0, 0.6, 0.01);
  const auto cands = grid(0.05, 0.55, 0.01);
  double sum = 0, sum2 = 0;
  const int n = 200;
  for (int k = 0; k < n; ++k) {
    std::vector<double> y;
    for (double v : x) y.push_back(1000.0 + 5.0e4 * std::min(v, 0.25) + noise(rng));
    const double g = ramp_plateau_fit(x, y, cands).gradient;
    sum += g;
    sum2 += g * g;
  }
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 5.0e4, 4.0 * sd / std::sqrt(n));
  EXPECT_LT(sd, 0.05 * 5.0e4);
}

TEST(RampFit, StraightLineOverPlateauIsBiasedButRampIsNot) {
  // Why the ramp model: a line over a window that reaches into the plateau underestimates G.
  const auto x = grid(0.0, 0.6, 0.01);
  std::vector<double> y;
  for (double v : x) y.push_back(6.0e4 * std::min(v, 0.2));
  const RampFit line = ramp_fit_at(x, y, 1e9);  // break beyond the data: a straight line
  EXPECT_LT(line.gradient, 0.6 * 6.0e4);
  EXPECT_NEAR(ramp_plateau_fit(x, y, grid(0.05, 0.55, 0.01)).gradient, 6.0e4, 1e-6);
}

TEST(RampFit, RejectsDegenerateInput) {
  const std::vector<double> x{0.0, 0.1, 0.2}, y{1.0, 2.0, 3.0};
  EXPECT_THROW(ramp_fit_at(x, y, -1.0), Error);  // every point on the plateau
  const std::vector<double> cands{0.05};           // one point below
  EXPECT_THROW(ramp_plateau_fit(x, y, cands), Error);
  const std::vector<double> short_y{1.0};
  EXPECT_THROW(ramp_fit_at(x, short_y, 0.1), Error);
}
