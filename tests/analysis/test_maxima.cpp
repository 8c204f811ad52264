#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "hourglass/analysis/maxima.hpp"
#include "hourglass/core/error.hpp"

using namespace hourglass::analysis;

namespace {
// A non-monotonic profile like the axial kinetic pressure: rises from the outlet, peaks at z0, then
// decays exponentially (paper Fig. 3b).
double kinetic_like(double z, double z0, double width) {
  const double u = (z - z0) / width;
  return std::exp(-0.5 * u * u) + 0.2 * std::exp(-z / (4 * width));
}
}  // namespace

TEST(RefinedMaximum, ExactForAParabola) {
  std::vector<double> z, f;
  for (int i = 0; i <= 20; ++i) {
    z.push_back(0.1 * i);
    f.push_back(5.0 - 3.0 * (z.back() - 0.737) * (z.back() - 0.737));
  }
  const auto m = refined_maximum(z, f, 0.0, 2.0);
  ASSERT_TRUE(m.has_value());
  EXPECT_NEAR(m->position, 0.737, 1e-12);
  EXPECT_NEAR(m->value, 5.0, 1e-12);
  EXPECT_EQ(m->index, 7u);
}

TEST(RefinedMaximum, NonUniformGrid) {
  const std::vector<double> z = {0.0, 0.3, 0.45, 1.0, 1.2};
  std::vector<double> f;
  for (double v : z) f.push_back(-(v - 0.5) * (v - 0.5));
  const auto m = refined_maximum(z, f, 0.0, 2.0);
  ASSERT_TRUE(m.has_value());
  EXPECT_NEAR(m->position, 0.5, 1e-12);
}

TEST(RefinedMaximum, SubGridAccuracyOnAGaussianPeak) {
  // Grid spacing h = w/4 (CG fields sampled at r_p/4 with w = r_p): the parabola error is O(h^3).
  const double z0 = 0.4321, width = 0.1, h = width / 4;
  std::vector<double> z, f;
  for (int i = 0; i * h <= 1.5; ++i) {
    z.push_back(i * h);
    f.push_back(kinetic_like(z.back(), z0, width));
  }
  const auto m = refined_maximum(z, f, 0.05, 1.5);
  ASSERT_TRUE(m.has_value());
  // The background shifts the true maximum slightly; find it by brute force.
  double best = 0, zbest = 0;
  for (int i = 0; i < 200000; ++i) {
    const double zz = 0.3 + i * 1e-6;
    if (kinetic_like(zz, z0, width) > best) best = kinetic_like(zz, z0, width), zbest = zz;
  }
  EXPECT_NEAR(m->position, zbest, 0.01 * h * 4);  // well below the spacing
  EXPECT_GT(std::abs(m->position - z[m->index]), 0.0);
}

TEST(RefinedMaximum, MonotonicProfileHasNone) {
  std::vector<double> z, f;
  for (int i = 0; i < 10; ++i) z.push_back(i), f.push_back(10.0 - i);
  EXPECT_FALSE(refined_maximum(z, f, 0.0, 10.0).has_value());
}

TEST(RefinedMaximum, WindowExcludesOtherPeaks) {
  std::vector<double> z, f;
  for (int i = 0; i <= 100; ++i) {
    z.push_back(0.01 * i);
    f.push_back(std::exp(-std::pow((z.back() - 0.2) / 0.05, 2)) + 2.0 * std::exp(-std::pow((z.back() - 0.8) / 0.05, 2)));
  }
  const auto all = refined_maximum(z, f, 0.0, 1.0);
  const auto low = refined_maximum(z, f, 0.0, 0.5);
  ASSERT_TRUE(all && low);
  EXPECT_NEAR(all->position, 0.8, 1e-3);
  EXPECT_NEAR(low->position, 0.2, 1e-3);
}

TEST(RefinedMaximum, PropagatedErrorMatchesMonteCarlo) {
  std::vector<double> z, f0;
  for (int i = 0; i <= 10; ++i) z.push_back(i * 0.1), f0.push_back(1.0 - 4.0 * (z.back() - 0.52) * (z.back() - 0.52));
  const double noise_sd = 0.002;
  std::vector<double> errors(z.size(), noise_sd);
  const auto m = refined_maximum(z, f0, 0.0, 1.0, errors);
  ASSERT_TRUE(m);
  std::mt19937_64 gen(11);
  std::normal_distribution<double> noise(0.0, noise_sd);
  double sum = 0, sum2 = 0;
  const int n = 4000;
  for (int t = 0; t < n; ++t) {
    auto f = f0;
    for (auto& v : f) v += noise(gen);
    const auto mt = refined_maximum(z, f, 0.0, 1.0);
    sum += mt->position;
    sum2 += mt->position * mt->position;
  }
  const double sd = std::sqrt(sum2 / n - (sum / n) * (sum / n));
  EXPECT_NEAR(m->error / sd, 1.0, 0.1);
}

TEST(MaximumLocus, ParabolicDomeRecovered) {
  // A synthetic kinetic-pressure map whose maximum sits on z_c(r) = R (a - b (r/R)^2).
  const double R = 0.125, a = 0.8, b = 0.55, width = 0.3 * R;
  RadialField field;
  for (int i = 0; i <= 24; ++i) field.r.push_back(i * R / 16);
  for (int i = 0; i <= 120; ++i) field.z.push_back(i * R / 40);
  for (double r : field.r)
    for (double z : field.z) {
      const double zc = R * (a - b * (r / R) * (r / R));
      field.values.push_back(std::exp(-0.5 * std::pow((z - zc) / width, 2)));
    }
  const auto locus = maximum_locus(field, 0.01 * R, 2.5 * R, R);
  ASSERT_EQ(locus.r.size(), 17u);
  for (std::size_t k = 0; k < locus.r.size(); ++k)
    EXPECT_NEAR(locus.z[k], R * (a - b * std::pow(locus.r[k] / R, 2)), 2e-3 * R);
  std::vector<double> x, y;
  for (std::size_t k = 0; k < locus.r.size(); ++k) x.push_back(locus.r[k] / R), y.push_back(locus.z[k] / R);
  const auto dome = fit_dome(x, y, {});
  EXPECT_NEAR(dome.a, a, 2e-3);
  EXPECT_NEAR(dome.b, b, 5e-3);
  EXPECT_EQ(dome.points, 17u);
}

TEST(DomeFit, ErrorsFromCovarianceAreCalibrated) {
  // Repeat the fit on noisy data: the scatter of the fitted a and b matches the reported errors.
  const double a = 1.1, b = 0.7, sd = 0.03;
  std::mt19937_64 gen(5);
  std::normal_distribution<double> noise(0.0, sd);
  std::vector<double> as, bs;
  DomeFit last;
  for (int t = 0; t < 2000; ++t) {
    std::vector<double> x, y, s;
    for (int i = 0; i <= 12; ++i) {
      x.push_back(i / 12.0 * 1.2);  // some points beyond r = R are left out of the fit
      y.push_back(a - b * x.back() * x.back() + noise(gen));
      s.push_back(sd);
    }
    last = fit_dome(x, y, s, 1.0);
    as.push_back(last.a);
    bs.push_back(last.b);
  }
  auto sdev = [](const std::vector<double>& v) {
    double m = 0, m2 = 0;
    const double n = static_cast<double>(v.size());
    for (double e : v) m += e / n, m2 += e * e / n;
    return std::make_pair(m, std::sqrt(m2 - m * m));
  };
  const auto [ma, sa] = sdev(as);
  const auto [mb, sb] = sdev(bs);
  EXPECT_EQ(last.points, 11u);
  EXPECT_NEAR(ma, a, 3 * sa / std::sqrt(2000.0));
  EXPECT_NEAR(mb, b, 3 * sb / std::sqrt(2000.0));
  EXPECT_NEAR(last.a_error / sa, 1.0, 0.06);
  EXPECT_NEAR(last.b_error / sb, 1.0, 0.06);
}

TEST(MaximumLocus, BlockScatterGivesError) {
  const double R = 1.0;
  RadialField mean;
  mean.r = {0.0, 0.25, 0.5};
  for (int i = 0; i <= 40; ++i) mean.z.push_back(i * 0.05);
  std::mt19937_64 gen(9);
  std::normal_distribution<double> jitter(0.0, 0.04);
  std::vector<RadialField> blocks;
  for (int bl = 0; bl < 48; ++bl) {
    RadialField f = mean;
    for (double r : f.r) {
      const double zc = 0.9 - 0.5 * r * r + jitter(gen);
      for (double z : f.z) f.values.push_back(-(z - zc) * (z - zc));
    }
    blocks.push_back(f);
  }
  for (double r : mean.r)
    for (double z : mean.z) mean.values.push_back(-(z - (0.9 - 0.5 * r * r)) * (z - (0.9 - 0.5 * r * r)));
  const auto locus = maximum_locus_with_blocks(mean, blocks, 0.0, 2.0, R);
  ASSERT_EQ(locus.r.size(), 3u);
  for (double e : locus.z_error) EXPECT_NEAR(e, 0.04 / std::sqrt(48.0), 0.3 * 0.04 / std::sqrt(48.0));
}

TEST(DomeFit, TooFewPointsIsAnError) {
  const std::vector<double> x = {0.0, 0.5}, y = {1.0, 0.9};
  EXPECT_THROW(fit_dome(x, y, {}), hourglass::Error);
}
