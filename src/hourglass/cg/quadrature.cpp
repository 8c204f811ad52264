#include "hourglass/cg/quadrature.hpp"

#include <array>
#include <cmath>
#include <mutex>
#include <numbers>

#include "hourglass/core/error.hpp"

namespace hourglass::cg {

namespace {

QuadratureRule make_rule(int n) {
  QuadratureRule rule;
  rule.x.resize(static_cast<std::size_t>(n));
  rule.w.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    // Chebyshev-like first guess, then Newton on P_n.
    double t = std::cos(std::numbers::pi * (i + 0.75) / (n + 0.5));
    double dp = 1.0;
    for (int iter = 0; iter < 100; ++iter) {
      double p0 = 1.0, p1 = t;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2.0 * k - 1.0) * t * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      const double pn = n == 1 ? t : p1;
      const double pnm1 = n == 1 ? 1.0 : p0;
      dp = n * (t * pn - pnm1) / (t * t - 1.0);
      const double step = pn / dp;
      t -= step;
      if (std::abs(step) < 1e-16) break;
    }
    {
      double p0 = 1.0, p1 = t;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2.0 * k - 1.0) * t * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      const double pn = n == 1 ? t : p1;
      const double pnm1 = n == 1 ? 1.0 : p0;
      dp = n * (t * pn - pnm1) / (t * t - 1.0);
    }
    const auto k = static_cast<std::size_t>(i);
    rule.x[k] = 0.5 * (1.0 - t);
    rule.w[k] = 1.0 / ((1.0 - t * t) * dp * dp);  // (2 / ((1-t^2) P'^2)) / 2 on [0, 1]
  }
  return rule;
}

}  // namespace

const QuadratureRule& gauss_legendre(int n) {
  static std::array<QuadratureRule, 65> rules;
  static std::array<std::once_flag, 65> flags;
  if (n < 1 || n > 64) throw Error("Gauss-Legendre order must be in [1, 64]");
  const auto k = static_cast<std::size_t>(n);
  std::call_once(flags[k], [&] { rules[k] = make_rule(n); });
  return rules[k];
}

}  // namespace hourglass::cg
