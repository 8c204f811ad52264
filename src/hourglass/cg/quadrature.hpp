#pragma once
// Gauss-Legendre rules on [0, 1], computed once (Newton on the Legendre recurrence).
#include <vector>

namespace hourglass::cg {

struct QuadratureRule {
  std::vector<double> x;  // nodes in (0, 1)
  std::vector<double> w;  // weights, summing to 1
};

// The n-point rule (1 <= n <= 64), cached per n; thread-safe.
const QuadratureRule& gauss_legendre(int n);

}  // namespace hourglass::cg
