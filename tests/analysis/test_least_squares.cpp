#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "hourglass/analysis/least_squares.hpp"
#include "hourglass/analysis/statistics.hpp"
#include "hourglass/core/error.hpp"

using namespace hourglass::analysis;

TEST(Statistics, MeanAndStandardError) {
  const std::vector<double> s = {1.0, 2.0, 3.0, 4.0};
  const auto m = mean_with_error(s);
  EXPECT_DOUBLE_EQ(m.mean, 2.5);
  // sample sd = sqrt(5/3), error = sd / 2
  EXPECT_NEAR(m.error, std::sqrt(5.0 / 3.0) / 2.0, 1e-14);
  EXPECT_TRUE(std::isnan(mean_with_error(std::vector<double>{1.0}).error));
}

TEST(Statistics, BlockAverageOfCorrelatedSeriesGivesHonestError) {
  // AR(1) series with correlation 0.95: the naive error is far too small, block averages are not.
  std::mt19937_64 gen(7);
  std::normal_distribution<double> noise(0.0, 1.0);
  const double rho = 0.95;
  std::vector<double> means;
  std::vector<double> block_errors;
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<double> x(4000);
    double v = 0.0;
    for (auto& e : x) e = v = rho * v + std::sqrt(1 - rho * rho) * noise(gen);
    means.push_back(mean_with_error(x).mean);
    block_errors.push_back(block_average(x, 20).error);
  }
  const auto spread = mean_with_error(means);
  const double true_error = spread.error * std::sqrt(static_cast<double>(means.size()));
  const double typical_block_error = mean_with_error(block_errors).mean;
  // Expected sd of the mean: sqrt((1+rho)/(1-rho) / n) = 0.0986.
  EXPECT_NEAR(true_error, 0.0986, 0.015);
  EXPECT_NEAR(typical_block_error / true_error, 1.0, 0.2);
}

TEST(LeastSquares, StraightLineRecoversSlopeAndErrors) {
  std::mt19937_64 gen(3);
  std::normal_distribution<double> noise(0.0, 0.1);
  std::vector<double> x, y, s;
  for (int i = 0; i < 50; ++i) {
    x.push_back(0.1 * i);
    y.push_back(2.0 - 3.0 * x.back() + noise(gen));
    s.push_back(0.1);
  }
  const auto fit = straight_line_fit(x, y, s);
  // Analytic slope error for equal weights: sigma / sqrt(sum (x - xbar)^2).
  double xbar = 0, sxx = 0;
  for (double v : x) xbar += v / 50.0;
  for (double v : x) sxx += (v - xbar) * (v - xbar);
  EXPECT_NEAR(fit.errors[1], 0.1 / std::sqrt(sxx), 1e-12);
  EXPECT_NEAR(fit.parameters[1], -3.0, 4 * fit.errors[1]);
  EXPECT_NEAR(fit.parameters[0], 2.0, 4 * fit.errors[0]);
  EXPECT_NEAR(fit.reduced_chi2(), 1.0, 0.5);
}

TEST(LeastSquares, NonlinearExponentialFit) {
  std::vector<double> x, y;
  for (int i = 0; i < 30; ++i) {
    x.push_back(0.2 * i);
    y.push_back(3.0 * std::exp(-0.7 * x.back()));
  }
  const Model model = [](double t, std::span<const double> p) { return p[0] * std::exp(-p[1] * t); };
  const auto fit = nonlinear_least_squares(model, x, y, {}, {1.0, 0.1});
  EXPECT_TRUE(fit.converged);
  EXPECT_NEAR(fit.parameters[0], 3.0, 1e-7);
  EXPECT_NEAR(fit.parameters[1], 0.7, 1e-7);
}

TEST(LeastSquares, SingularDesignIsAnError) {
  const std::vector<double> x = {1.0, 1.0, 1.0}, y = {1.0, 2.0, 3.0};
  EXPECT_THROW(straight_line_fit(x, y), hourglass::Error);
}

TEST(LeastSquares, MatrixInverse) {
  const std::vector<double> a = {4, 1, 2, 1, 3, 0, 2, 0, 5};
  const auto inv = invert_matrix(a, 3);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      double v = 0;
      for (int k = 0; k < 3; ++k) v += a[3 * r + k] * inv[3 * k + c];
      EXPECT_NEAR(v, r == c ? 1.0 : 0.0, 1e-14);
    }
}
