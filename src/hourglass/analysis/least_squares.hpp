#pragma once
// Weighted least squares, linear and nonlinear (Levenberg-Marquardt), with parameter errors from
// the covariance matrix. Small problems only (a handful of parameters, dense normal equations).
#include <cstddef>
#include <functional>
#include <span>
#include <vector>

namespace hourglass::analysis {

struct FitResult {
  std::vector<double> parameters;
  std::vector<double> errors;      // sqrt of the covariance diagonal, as chosen by FitOptions
  std::vector<double> covariance;  // row-major, parameters.size()^2
  double chi2 = 0.0;               // sum of squared (weighted) residuals at the solution
  std::size_t dof = 0;             // points - parameters
  double reduced_chi2() const { return dof > 0 ? chi2 / static_cast<double>(dof) : 0.0; }
  bool converged = true;
  int iterations = 0;
};

struct FitOptions {
  // With sigmas given, the covariance is (J^T W J)^-1: errors that trust the sigmas. Setting this
  // multiplies it by chi2/dof, which turns the residual scatter into the error bar. Without sigmas
  // the scaling is always applied (every point gets unit weight).
  bool scale_by_reduced_chi2 = false;
  int max_iterations = 200;
  double tolerance = 1e-12;  // relative change of chi2 that ends the nonlinear iteration
};

// Minimises sum_i w_i (y_i - sum_k A_ik p_k)^2 with w_i = 1/sigma_i^2 (sigma empty: w_i = 1).
// `design` is row-major, y.size() rows by n_params columns.
FitResult linear_least_squares(std::span<const double> design, std::size_t n_params,
                               std::span<const double> y, std::span<const double> sigma,
                               const FitOptions& options = {});

// y = intercept + slope * x. parameters = {intercept, slope}.
FitResult straight_line_fit(std::span<const double> x, std::span<const double> y,
                            std::span<const double> sigma = {}, const FitOptions& options = {});

// model(x, p) -> y. The Jacobian is taken by central differences.
using Model = std::function<double(double x, std::span<const double> p)>;
FitResult nonlinear_least_squares(const Model& model, std::span<const double> x, std::span<const double> y,
                                  std::span<const double> sigma, std::vector<double> initial,
                                  const FitOptions& options = {});

// Inverse of a small dense symmetric positive matrix (row-major, n x n). Throws Error if singular.
std::vector<double> invert_matrix(std::vector<double> matrix, std::size_t n);

}  // namespace hourglass::analysis
