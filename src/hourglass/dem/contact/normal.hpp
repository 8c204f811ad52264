#pragma once
// Normal pieces: the elastic normal force of an overlap.
#include <cmath>

#include "hourglass/dem/contact/model.hpp"

namespace hourglass::dem {

// Linear spring: F = kn overlap.
struct LinearNormal {
  struct Params {
    double kn;  // [N/m]
  };
  static constexpr int kHistory = 0;
  static Params make(const PairProperties& pp) { return {pp.kn}; }
  static HOURGLASS_HD_INLINE NormalState elastic(const Params& p, double overlap, double /*r_eff*/) {
    return {p.kn * overlap, p.kn};
  }
  static double energy(const Params& p, double overlap, double /*r_eff*/) { return 0.5 * p.kn * overlap * overlap; }
  // The force at an overlap of r_max.
  static double reference_force(const Params& p, double r_max) { return p.kn * r_max; }
};

// The stiffness LIGGGHTS `hooke` gives the linear spring from E*, R*, m* and a characteristic impact
// speed v (its `characteristicVelocity`): kn = 16/15 sqrt(R*) E* (15 m* v^2 / (16 sqrt(R*) E*))^(1/5).
// A collision at v then reaches the Hertz collision's largest overlap (kn delta^2 = m* v^2).
inline double hooke_stiffness(double e_star, double r_eff, double m_eff, double v) {
  const double s = std::sqrt(r_eff);
  return 16.0 / 15.0 * s * e_star * std::pow(15.0 * m_eff * v * v / (16.0 * s * e_star), 0.2);
}

// Hertz: F = 4/3 E* sqrt(R* overlap) overlap, contact stiffness S_n = dF/d(overlap) = 2 E* sqrt(R* overlap).
struct HertzNormal {
  struct Params {
    double e_star;  // [Pa]
  };
  static constexpr int kHistory = 0;
  static Params make(const PairProperties& pp) { return {pp.e_star}; }
  static HOURGLASS_HD_INLINE NormalState elastic(const Params& p, double overlap, double r_eff) {
    const double a = std::sqrt(r_eff * overlap);  // contact radius
    return {(4.0 / 3.0) * p.e_star * a * overlap, 2.0 * p.e_star * a};
  }
  // Integral of F: 8/15 E* sqrt(R*) overlap^(5/2).
  static double energy(const Params& p, double overlap, double r_eff) {
    return (8.0 / 15.0) * p.e_star * std::sqrt(r_eff * overlap) * overlap * overlap;
  }
  // The force at an overlap of r_max with R* = r_max (far beyond any real contact).
  static double reference_force(const Params& p, double r_max) { return (4.0 / 3.0) * p.e_star * r_max * r_max; }
};

}  // namespace hourglass::dem
