#include "hourglass/analysis/beverloo.hpp"

#include <cmath>
#include <vector>

#include "hourglass/core/error.hpp"

namespace hourglass::analysis {
namespace {
double exponent(const BeverlooSetup& s) { return s.dim == 2 ? 1.5 : 2.5; }
double prefactor(const BeverlooSetup& s) {
  return s.bulk_density * std::sqrt(s.gravity) * (s.dim == 2 ? s.slab_depth : 1.0);
}
void check(const BeverlooSetup& s) {
  if (!(s.bulk_density > 0.0)) throw Error("Beverloo fit: bulk density must be positive");
  if (!(s.gravity > 0.0)) throw Error("Beverloo fit: gravity must be positive");
  if (!(s.grain_diameter > 0.0)) throw Error("Beverloo fit: grain diameter must be positive");
  if (s.dim != 2 && s.dim != 3) throw Error("Beverloo fit: dim must be 2 or 3");
  if (s.dim == 2 && !(s.slab_depth > 0.0)) throw Error("Beverloo fit: slab depth must be positive");
}
}  // namespace

double beverloo_rate(const BeverlooSetup& setup, double width, double c, double k) {
  const double free_width = width - k * setup.grain_diameter;
  if (free_width <= 0.0) return 0.0;
  return c * prefactor(setup) * std::pow(free_width, exponent(setup));
}

BeverlooFit fit_beverloo(const BeverlooSetup& setup, std::span<const double> width, std::span<const double> rate,
                         std::span<const double> rate_error) {
  check(setup);
  if (width.size() != rate.size()) throw Error("Beverloo fit: orifice widths and flow rates differ in length");
  if (width.size() < 2) throw Error("Beverloo fit: needs flow rates at two orifice sizes at least");
  const double p = exponent(setup), pre = prefactor(setup), d = setup.grain_diameter;
  // W^(1/p) = (C pre)^(1/p) (D - k d) is a straight line in D: slope s, intercept -s k d.
  std::vector<double> linearised(rate.size());
  for (std::size_t i = 0; i < rate.size(); ++i) {
    if (!(rate[i] > 0.0)) throw Error("Beverloo fit: flow rate " + std::to_string(i) + " is not positive");
    linearised[i] = std::pow(rate[i], 1.0 / p);
  }
  const auto line = straight_line_fit(width, linearised);
  const double slope = line.parameters[1];
  if (!(slope > 0.0)) throw Error("Beverloo fit: the flow rate does not grow with the orifice size");
  std::vector<double> start = {std::pow(slope, p) / pre, -line.parameters[0] / (slope * d)};

  const Model model = [&](double x, std::span<const double> q) {
    const double free_width = x - q[1] * d;
    // Continued smoothly below zero so the iteration can cross it; the optimum never sits there.
    return free_width > 0.0 ? q[0] * pre * std::pow(free_width, p) : -q[0] * pre * std::pow(-free_width, p);
  };
  FitResult fit = nonlinear_least_squares(model, width, rate, rate_error, start);
  if (rate_error.empty() && fit.dof == 0) {
    // Two points without errors: the curve passes through both and says nothing about its errors.
    for (double& e : fit.errors) e = std::nan("");
  }
  BeverlooFit out;
  out.fit = fit;
  out.c = fit.parameters[0];
  out.k = fit.parameters[1];
  out.reduced_chi2 = fit.reduced_chi2();
  const double inflate = (!rate_error.empty() && out.reduced_chi2 > 1.0) ? std::sqrt(out.reduced_chi2) : 1.0;
  out.c_error = fit.errors[0] * inflate;
  out.k_error = fit.errors[1] * inflate;
  out.covariance_ck = fit.covariance[1] * inflate * inflate;
  return out;
}

}  // namespace hourglass::analysis
