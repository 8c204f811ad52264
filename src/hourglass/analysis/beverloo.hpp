#pragma once
// Beverloo's correlation for the mass flow rate through an orifice of width D:
//   3D, circular orifice (D = 2R):      W = C rho_b sqrt(g) (D - k d)^(5/2)
//   quasi-2D slab, slit (D = 2R):       W = C rho_b sqrt(g) (D - k d)^(3/2) * T
// with rho_b the bulk density of the packing, d the grain diameter and T the slab depth (the 2D
// law is per unit depth; Mankoc et al., Granular Matter 9, 407 (2007)). C and k come from a
// nonlinear weighted least-squares fit with errors from the covariance.
#include <cstddef>
#include <span>

#include "hourglass/analysis/least_squares.hpp"

namespace hourglass::analysis {

struct BeverlooSetup {
  double bulk_density = 0.0;    // [kg/m^3] rho_b = solid fraction * particle density
  double gravity = 9.81;        // [m/s^2]
  double grain_diameter = 0.0;  // [m] d
  int dim = 3;                  // 3: exponent 5/2; 2: exponent 3/2 times slab_depth
  double slab_depth = 1.0;      // [m] T, used when dim == 2
};

struct BeverlooFit {
  double c = 0.0, c_error = 0.0;
  double k = 0.0, k_error = 0.0;
  double covariance_ck = 0.0;
  double reduced_chi2 = 0.0;
  FitResult fit;
};

// The law's prediction for an orifice width D with given C and k; 0 once D <= k d.
double beverloo_rate(const BeverlooSetup& setup, double orifice_width, double c, double k);

// Fits C and k to flow rates W_i (errors sigma_i, may be empty) measured at orifice widths D_i.
// The start point comes from the straight line W^(1/p) against D. Errors trust the sigmas unless
// the fit's chi2/dof exceeds 1, in which case they are inflated by sqrt(chi2/dof).
BeverlooFit fit_beverloo(const BeverlooSetup& setup, std::span<const double> orifice_width,
                         std::span<const double> rate, std::span<const double> rate_error = {});

}  // namespace hourglass::analysis
