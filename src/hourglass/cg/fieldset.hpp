#pragma once
// The result of a coarse-graining: the grid, and named fields with units, each a time average and
// its standard error, stored point-major with components innermost (see grid.hpp for the order).
//
// Fields (D = kernel dimension; "per volume" reads "per area" and Pa reads N/m when D = 2):
//   density                     rho = sum m_i phi                                  [kg m^-3]
//   solid_fraction              sum V_i phi, V_i = 4/3 pi a_i^3 (pi a_i^2 when D = 2)   [1]
//   momentum_density            P = sum m_i v_i phi                                [kg m^-2 s^-1]
//   velocity                    V = <P> / <rho> (mass-weighted time average)       [m s^-1]
//   contact_stress              sigma^c_ab = -sum f_a b_b int phi ds (Eq. 1)         [Pa]
//   kinetic_stress              sigma^k = -sum m v'v' phi, v' = v - V(r, t) of the same
//                               snapshot (Eq. 2), then time-averaged                 [Pa]
//                               (axisymmetric: averaged over the azimuth with V of the 3D
//                               field at each angle, or the ring's V: Settings::axisymmetric_kinetic)
//   kinetic_stress_mean_flow    the same with v' = v - <V>, <V> the time-averaged velocity [Pa]
//   contact_pressure, kinetic_pressure, kinetic_pressure_mean_flow
//                               p = -trace(sigma): minus the SUM of the D diagonal
//                               components, not divided by D; positive under compression [Pa]
// Tensor component "ab" is sigma_ab: force (or velocity) component a, branch (or velocity)
// component b, in the grid's basis (x y z; r theta z; or the plane's two axes).
// Where <rho> == 0 (no particle within reach) velocity is NaN and the kinetic stresses are 0.
#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include "hourglass/cg/grid.hpp"
#include "hourglass/cg/settings.hpp"

namespace hourglass::cg {

struct Field {
  std::string name;
  std::string unit;
  std::string description;
  std::vector<std::string> components;  // {"scalar"} for scalars
  std::vector<double> mean;             // size() * components
  std::vector<double> stderr_;          // same layout; NaN with fewer than two complete blocks
  std::size_t ncomp() const { return components.size(); }
  double at(std::size_t point, std::size_t comp = 0) const { return mean[point * ncomp() + comp]; }
  double err(std::size_t point, std::size_t comp = 0) const { return stderr_[point * ncomp() + comp]; }
  // Index of a component by name ("zz", "r", ...); throws hourglass::Error if absent.
  std::size_t component(const std::string& comp) const;
};

struct FieldSet {
  Settings settings;
  std::size_t snapshots = 0;     // snapshots averaged
  std::size_t blocks = 0;        // complete blocks behind the standard errors
  double time_first = 0.0, time_last = 0.0;  // [s] of the first and last snapshot
  std::vector<Field> fields;
  // Free-form provenance written as attributes (input, convention notes, ...).
  std::map<std::string, std::string> metadata;

  const GridSpec& grid() const { return settings.grid; }
  bool has(const std::string& name) const;
  const Field& field(const std::string& name) const;  // throws hourglass::Error if absent
  Field& field(const std::string& name);
};

}  // namespace hourglass::cg
