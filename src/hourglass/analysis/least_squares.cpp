#include "hourglass/analysis/least_squares.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "hourglass/core/error.hpp"

namespace hourglass::analysis {
namespace {

std::vector<double> weights_of(std::span<const double> sigma, std::size_t n_points) {
  std::vector<double> w(n_points, 1.0);
  if (sigma.empty()) return w;
  if (sigma.size() != n_points)
    throw Error("least squares: " + std::to_string(sigma.size()) + " sigmas for " + std::to_string(n_points) +
                " points");
  for (std::size_t i = 0; i < n_points; ++i) {
    if (!(sigma[i] > 0.0) || !std::isfinite(sigma[i]))
      throw Error("least squares: sigma of point " + std::to_string(i) + " must be positive and finite");
    w[i] = 1.0 / (sigma[i] * sigma[i]);
  }
  return w;
}

// Fills covariance and errors from the normal matrix at the solution.
void finish(FitResult& fit, const std::vector<double>& normal, std::size_t n_params, bool scale) {
  fit.covariance = invert_matrix(normal, n_params);
  if (scale && fit.dof > 0) {
    const double s = fit.reduced_chi2();
    for (double& c : fit.covariance) c *= s;
  }
  fit.errors.resize(n_params);
  for (std::size_t k = 0; k < n_params; ++k) fit.errors[k] = std::sqrt(std::max(0.0, fit.covariance[k * n_params + k]));
}

// Solves normal * delta = rhs by inversion (the matrices here are a few by a few).
std::vector<double> solve(const std::vector<double>& normal, const std::vector<double>& rhs, std::size_t n) {
  const auto inverse = invert_matrix(normal, n);
  std::vector<double> x(n, 0.0);
  for (std::size_t r = 0; r < n; ++r)
    for (std::size_t c = 0; c < n; ++c) x[r] += inverse[r * n + c] * rhs[c];
  return x;
}

}  // namespace

std::vector<double> invert_matrix(std::vector<double> a, std::size_t n) {
  if (a.size() != n * n) throw Error("invert_matrix: size mismatch");
  std::vector<double> inv(n * n, 0.0);
  for (std::size_t k = 0; k < n; ++k) inv[k * n + k] = 1.0;
  double scale = 0.0;
  for (double v : a) scale = std::max(scale, std::abs(v));
  for (std::size_t col = 0; col < n; ++col) {
    std::size_t pivot = col;
    for (std::size_t r = col + 1; r < n; ++r)
      if (std::abs(a[r * n + col]) > std::abs(a[pivot * n + col])) pivot = r;
    if (!(std::abs(a[pivot * n + col]) > 1e-300 + 1e-14 * scale))
      throw Error("least squares: the normal matrix is singular (parameters not determined by the data)");
    if (pivot != col)
      for (std::size_t c = 0; c < n; ++c) {
        std::swap(a[pivot * n + c], a[col * n + c]);
        std::swap(inv[pivot * n + c], inv[col * n + c]);
      }
    const double d = a[col * n + col];
    for (std::size_t c = 0; c < n; ++c) {
      a[col * n + c] /= d;
      inv[col * n + c] /= d;
    }
    for (std::size_t r = 0; r < n; ++r) {
      if (r == col) continue;
      const double f = a[r * n + col];
      if (f == 0.0) continue;
      for (std::size_t c = 0; c < n; ++c) {
        a[r * n + c] -= f * a[col * n + c];
        inv[r * n + c] -= f * inv[col * n + c];
      }
    }
  }
  return inv;
}

FitResult linear_least_squares(std::span<const double> design, std::size_t n_params, std::span<const double> y,
                               std::span<const double> sigma, const FitOptions& options) {
  const std::size_t n = y.size();
  if (design.size() != n * n_params) throw Error("linear least squares: design matrix size mismatch");
  if (n < n_params)
    throw Error("linear least squares: " + std::to_string(n) + " points cannot determine " +
                std::to_string(n_params) + " parameters");
  const auto w = weights_of(sigma, n);
  std::vector<double> normal(n_params * n_params, 0.0), rhs(n_params, 0.0);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t r = 0; r < n_params; ++r) {
      rhs[r] += w[i] * design[i * n_params + r] * y[i];
      for (std::size_t c = 0; c < n_params; ++c)
        normal[r * n_params + c] += w[i] * design[i * n_params + r] * design[i * n_params + c];
    }
  FitResult fit;
  fit.parameters = solve(normal, rhs, n_params);
  fit.dof = n - n_params;
  for (std::size_t i = 0; i < n; ++i) {
    double model = 0.0;
    for (std::size_t k = 0; k < n_params; ++k) model += design[i * n_params + k] * fit.parameters[k];
    fit.chi2 += w[i] * (y[i] - model) * (y[i] - model);
  }
  finish(fit, normal, n_params, options.scale_by_reduced_chi2 || sigma.empty());
  return fit;
}

FitResult straight_line_fit(std::span<const double> x, std::span<const double> y, std::span<const double> sigma,
                            const FitOptions& options) {
  if (x.size() != y.size()) throw Error("straight line fit: x and y differ in length");
  std::vector<double> design(2 * x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    design[2 * i] = 1.0;
    design[2 * i + 1] = x[i];
  }
  return linear_least_squares(design, 2, y, sigma, options);
}

FitResult nonlinear_least_squares(const Model& model, std::span<const double> x, std::span<const double> y,
                                  std::span<const double> sigma, std::vector<double> p, const FitOptions& options) {
  const std::size_t n = y.size(), m = p.size();
  if (x.size() != n) throw Error("nonlinear least squares: x and y differ in length");
  if (n < m)
    throw Error("nonlinear least squares: " + std::to_string(n) + " points cannot determine " + std::to_string(m) +
                " parameters");
  const auto w = weights_of(sigma, n);
  auto chi2_of = [&](std::span<const double> params) {
    double c = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const double r = y[i] - model(x[i], params);
      c += w[i] * r * r;
    }
    return c;
  };
  auto normal_equations = [&](std::span<const double> params, std::vector<double>& normal, std::vector<double>& rhs) {
    normal.assign(m * m, 0.0);
    rhs.assign(m, 0.0);
    std::vector<double> jac(m), q(params.begin(), params.end());
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t k = 0; k < m; ++k) {
        const double h = 1e-6 * std::max(std::abs(params[k]), 1e-3);
        q[k] = params[k] + h;
        const double up = model(x[i], q);
        q[k] = params[k] - h;
        const double down = model(x[i], q);
        q[k] = params[k];
        jac[k] = (up - down) / (2.0 * h);
      }
      const double r = y[i] - model(x[i], params);
      for (std::size_t a = 0; a < m; ++a) {
        rhs[a] += w[i] * jac[a] * r;
        for (std::size_t b = 0; b < m; ++b) normal[a * m + b] += w[i] * jac[a] * jac[b];
      }
    }
  };

  FitResult fit;
  double chi2 = chi2_of(p);
  if (!std::isfinite(chi2)) throw Error("nonlinear least squares: the model is not finite at the initial guess");
  double lambda = 1e-3;
  std::vector<double> normal, rhs;
  fit.converged = false;
  for (int it = 0; it < options.max_iterations; ++it) {
    fit.iterations = it + 1;
    normal_equations(p, normal, rhs);
    bool improved = false;
    for (int attempt = 0; attempt < 40 && !improved; ++attempt) {
      auto damped = normal;
      for (std::size_t k = 0; k < m; ++k) damped[k * m + k] *= 1.0 + lambda;
      std::vector<double> step;
      try {
        step = solve(damped, rhs, m);
      } catch (const Error&) {
        lambda *= 10.0;
        continue;
      }
      std::vector<double> trial(p);
      for (std::size_t k = 0; k < m; ++k) trial[k] += step[k];
      const double trial_chi2 = chi2_of(trial);
      if (std::isfinite(trial_chi2) && trial_chi2 <= chi2) {
        const double change = chi2 - trial_chi2;
        p = trial;
        lambda = std::max(lambda / 10.0, 1e-12);
        improved = true;
        if (change <= options.tolerance * std::max(chi2, 1e-300)) fit.converged = true;
        chi2 = trial_chi2;
      } else {
        lambda *= 10.0;
      }
    }
    if (!improved) fit.converged = true;  // no downhill step left: at the minimum to round-off
    if (fit.converged) break;
  }
  fit.parameters = p;
  fit.chi2 = chi2;
  fit.dof = n - m;
  normal_equations(p, normal, rhs);
  finish(fit, normal, m, options.scale_by_reduced_chi2 || sigma.empty());
  return fit;
}

}  // namespace hourglass::analysis
