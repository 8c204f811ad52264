#pragma once
// Position of the kinetic-pressure maximum along z, column by column of an (r, z) field, refined
// below the grid spacing by the parabola through the three samples around the largest one; and
// the paper's dome fit z_c/R = a - b (r/R)^2 through those positions (SPEC §4).
#include <cstddef>
#include <optional>
#include <span>
#include <vector>

#include "hourglass/analysis/least_squares.hpp"

namespace hourglass::analysis {

struct RefinedMaximum {
  double position = 0.0;  // [unit of the coordinate] vertex of the parabola
  double value = 0.0;     // field value at the vertex
  double error = 0.0;     // position error propagated from the three samples' errors (0 without errors)
  std::size_t index = 0;  // grid index of the largest sample
};

// The largest interior local maximum of `values` (sampled at strictly increasing `coordinate`)
// among the samples with lo <= coordinate <= hi; nullopt if the window holds none (a profile that
// is monotonic there, or a maximum sitting on the window's edge). `errors`, if given, are the
// standard errors of the samples and give RefinedMaximum::error by linear propagation.
std::optional<RefinedMaximum> refined_maximum(std::span<const double> coordinate, std::span<const double> values,
                                              double lo, double hi, std::span<const double> errors = {});

// A field sampled on an (r, z) grid, stored r-major: values[ir * z.size() + iz].
struct RadialField {
  std::vector<double> r, z;
  std::vector<double> values;
  std::vector<double> errors;  // same layout, optional (empty: unknown)
  std::span<const double> column(std::size_t ir) const {
    return std::span<const double>(values).subspan(ir * z.size(), z.size());
  }
};

struct MaximumLocus {
  std::vector<double> r;        // radii where a maximum was found
  std::vector<double> z;        // z_c(r)
  std::vector<double> z_error;  // its error (propagated, or the block scatter; see below)
  std::vector<double> value;    // field value at z_c
};

// z_c(r) for every radius r <= r_max: the refined maximum of each column within [z_lo, z_hi].
MaximumLocus maximum_locus(const RadialField& field, double z_lo, double z_hi, double r_max);

// As maximum_locus on the mean field, with z_error from the scatter of the maxima of independent
// block fields (standard error over blocks). A radius whose maximum is missing in some block keeps
// the error from the blocks that have one (at least two are needed, else it is dropped).
MaximumLocus maximum_locus_with_blocks(const RadialField& mean_field, std::span<const RadialField> blocks,
                                       double z_lo, double z_hi, double r_max);

struct DomeFit {
  double a = 0.0, a_error = 0.0;  // z_c/R at r = 0
  double b = 0.0, b_error = 0.0;  // curvature of the dome in units of R
  double covariance_ab = 0.0;
  double reduced_chi2 = 0.0;
  std::size_t points = 0;
  FitResult fit;
};

// Weighted least-squares fit of y = a - b x^2 to points (x = r/R, y = z_c/R, sigma). Points with
// x > x_max are left out (the paper fits within the outlet, x_max = 1). Without sigmas (or with a
// zero among them) every point weighs the same and the residual scatter sets the errors.
DomeFit fit_dome(std::span<const double> x, std::span<const double> y, std::span<const double> sigma,
                 double x_max = 1.0, const FitOptions& options = {});

}  // namespace hourglass::analysis
