#include "hourglass/analysis/maxima.hpp"

#include <cmath>
#include <string>

#include "hourglass/analysis/statistics.hpp"
#include "hourglass/core/error.hpp"

namespace hourglass::analysis {
namespace {

// Abscissa of the vertex of the parabola through three points with distinct abscissae.
double vertex(double x0, double f0, double x1, double f1, double x2, double f2) {
  const double d01 = (f1 - f0) / (x1 - x0);
  const double d12 = (f2 - f1) / (x2 - x1);
  const double curvature = (d12 - d01) / (x2 - x0);  // half the second derivative
  if (curvature == 0.0) return x1;
  const double v = 0.5 * (x0 + x1) - d01 / (2.0 * curvature);
  // A maximum bracketed by its neighbours has its vertex between them; clamp round-off.
  return std::min(std::max(v, x0), x2);
}

double parabola_value(double x, double x0, double f0, double x1, double f1, double x2, double f2) {
  const double l0 = (x - x1) * (x - x2) / ((x0 - x1) * (x0 - x2));
  const double l1 = (x - x0) * (x - x2) / ((x1 - x0) * (x1 - x2));
  const double l2 = (x - x0) * (x - x1) / ((x2 - x0) * (x2 - x1));
  return f0 * l0 + f1 * l1 + f2 * l2;
}

}  // namespace

std::optional<RefinedMaximum> refined_maximum(std::span<const double> x, std::span<const double> f, double lo,
                                              double hi, std::span<const double> errors) {
  if (x.size() != f.size()) throw Error("refined_maximum: coordinate and values differ in length");
  if (!errors.empty() && errors.size() != f.size()) throw Error("refined_maximum: errors differ in length");
  std::optional<std::size_t> best;
  for (std::size_t i = 1; i + 1 < x.size(); ++i) {
    if (x[i] < lo || x[i] > hi) continue;
    if (!std::isfinite(f[i]) || !std::isfinite(f[i - 1]) || !std::isfinite(f[i + 1])) continue;
    if (f[i] >= f[i - 1] && f[i] >= f[i + 1] && (f[i] > f[i - 1] || f[i] > f[i + 1])) {
      if (!best || f[i] > f[*best]) best = i;
    }
  }
  if (!best) return std::nullopt;
  const std::size_t i = *best;
  RefinedMaximum m;
  m.index = i;
  m.position = vertex(x[i - 1], f[i - 1], x[i], f[i], x[i + 1], f[i + 1]);
  m.value = parabola_value(m.position, x[i - 1], f[i - 1], x[i], f[i], x[i + 1], f[i + 1]);
  if (!errors.empty()) {
    // Linear propagation: d(vertex)/d(f_k) by central differences, sized by the sample errors.
    double variance = 0.0;
    for (int k = -1; k <= 1; ++k) {
      const std::size_t idx = i + static_cast<std::size_t>(k + 1) - 1;
      const double h = 1e-6 * std::max(std::abs(f[idx]), 1e-300);
      double fk[3] = {f[i - 1], f[i], f[i + 1]};
      fk[k + 1] += h;
      const double up = vertex(x[i - 1], fk[0], x[i], fk[1], x[i + 1], fk[2]);
      fk[k + 1] -= 2.0 * h;
      const double down = vertex(x[i - 1], fk[0], x[i], fk[1], x[i + 1], fk[2]);
      const double derivative = (up - down) / (2.0 * h);
      variance += derivative * derivative * errors[idx] * errors[idx];
    }
    // The vertex cannot be placed better than within the bracket; the clamp bounds the error too.
    m.error = std::min(std::sqrt(variance), 0.5 * (x[i + 1] - x[i - 1]));
  }
  return m;
}

MaximumLocus maximum_locus(const RadialField& field, double z_lo, double z_hi, double r_max) {
  if (field.values.size() != field.r.size() * field.z.size())
    throw Error("maximum_locus: field has " + std::to_string(field.values.size()) + " values for a " +
                std::to_string(field.r.size()) + " x " + std::to_string(field.z.size()) + " grid");
  const bool has_errors = field.errors.size() == field.values.size();
  MaximumLocus locus;
  for (std::size_t ir = 0; ir < field.r.size(); ++ir) {
    if (field.r[ir] > r_max) continue;
    std::span<const double> errs;
    if (has_errors) errs = std::span<const double>(field.errors).subspan(ir * field.z.size(), field.z.size());
    const auto m = refined_maximum(field.z, field.column(ir), z_lo, z_hi, errs);
    if (!m) continue;
    locus.r.push_back(field.r[ir]);
    locus.z.push_back(m->position);
    locus.z_error.push_back(m->error);
    locus.value.push_back(m->value);
  }
  return locus;
}

MaximumLocus maximum_locus_with_blocks(const RadialField& mean_field, std::span<const RadialField> blocks,
                                       double z_lo, double z_hi, double r_max) {
  const auto central = maximum_locus(mean_field, z_lo, z_hi, r_max);
  std::vector<MaximumLocus> per_block;
  per_block.reserve(blocks.size());
  for (const auto& b : blocks) per_block.push_back(maximum_locus(b, z_lo, z_hi, r_max));
  MaximumLocus out;
  for (std::size_t k = 0; k < central.r.size(); ++k) {
    std::vector<double> samples;
    for (const auto& b : per_block)
      for (std::size_t q = 0; q < b.r.size(); ++q)
        if (b.r[q] == central.r[k]) samples.push_back(b.z[q]);
    if (samples.size() < 2) continue;
    // The mean field's maximum is the estimate; the blocks' scatter over sqrt(n) its error.
    const auto stats = mean_with_error(samples);
    out.r.push_back(central.r[k]);
    out.z.push_back(central.z[k]);
    out.z_error.push_back(stats.error);
    out.value.push_back(central.value[k]);
  }
  return out;
}

DomeFit fit_dome(std::span<const double> x, std::span<const double> y, std::span<const double> sigma, double x_max,
                 const FitOptions& options) {
  if (x.size() != y.size()) throw Error("fit_dome: x and y differ in length");
  bool use_sigma = sigma.size() == x.size();
  for (double s : sigma)
    if (!(s > 0.0) || !std::isfinite(s)) use_sigma = false;
  std::vector<double> design, values, sigmas;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (std::abs(x[i]) > x_max) continue;
    design.push_back(1.0);
    design.push_back(-x[i] * x[i]);
    values.push_back(y[i]);
    if (use_sigma) sigmas.push_back(sigma[i]);
  }
  if (values.size() < 3)
    throw Error("fit_dome: " + std::to_string(values.size()) + " maxima within r/R <= " + std::to_string(x_max) +
                "; the dome fit needs at least 3");
  DomeFit dome;
  dome.fit = linear_least_squares(design, 2, values, sigmas, options);
  dome.a = dome.fit.parameters[0];
  dome.b = dome.fit.parameters[1];
  dome.a_error = dome.fit.errors[0];
  dome.b_error = dome.fit.errors[1];
  dome.covariance_ab = dome.fit.covariance[1];
  dome.reduced_chi2 = dome.fit.reduced_chi2();
  dome.points = values.size();
  return dome;
}

}  // namespace hourglass::analysis
