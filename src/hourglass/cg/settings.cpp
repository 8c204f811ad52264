#include "hourglass/cg/settings.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "hourglass/core/error.hpp"

namespace hourglass::cg {

std::string to_string(ContactIntegral c) { return c == ContactIntegral::exact ? "exact" : "nodes"; }
std::string to_string(AxisymmetricKinetic k) { return k == AxisymmetricKinetic::exact ? "exact" : "ring_velocity"; }

void Settings::validate() const {
  if (!(width > 0.0) || !std::isfinite(width))
    throw ConfigError(fmt::format("kernel width must be a positive length in m (got {:g})", width));
  if (!(cutoff >= 1.0 && cutoff <= 10.0))
    throw ConfigError(fmt::format("kernel cutoff must be in [1, 10] widths (got {:g})", cutoff));
  if (block_size < 1) throw ConfigError("statistics block size must be at least 1 snapshot");
  if (segment_order < (contact_integral == ContactIntegral::nodes ? 1 : 2) || segment_order > 32)
    throw ConfigError(fmt::format("segment quadrature order must be in [2, 32] ([1, 32] for contact_integral = nodes) (got {})", segment_order));
  if (threads < 0) throw ConfigError("threads must be >= 0 (0: OpenMP default)");
  grid.validate();
  if (const std::string why = kernel_resolution_problem(*this); !why.empty()) throw ConfigError(why);
}

std::string kernel_resolution_problem(const Settings& st) {
  const GridSpec& g = st.grid;
  double half_diagonal = 0.0;
  if (g.kind == GridKind::points) {
    // Only a line (evenly spaced points along one direction) has a spacing; a free list of probes
    // has none and is not checked.
    if (g.points.size() < 2) return {};
    const Vec3 step = g.points[1] - g.points[0];
    for (std::size_t k = 2; k < g.points.size(); ++k)
      if (norm(g.points[k] - g.points[k - 1] - step) > 1e-9 * norm(step)) return {};
    half_diagonal = 0.5 * norm(step);
  } else {
    double sq = 0.0;
    for (int a = 0; a < g.regular_axes(); ++a) {
      const double h = g.axes[static_cast<std::size_t>(a)].spacing();
      sq += h * h;
    }
    half_diagonal = 0.5 * std::sqrt(sq);
  }
  const double reach = st.cutoff * st.width;
  if (!(reach < half_diagonal * (1.0 - 1e-12))) return {};  // round-off in the spacing is no reason
  return fmt::format("kernel width {:g} m with cut-off {:g} reaches {:g} m, less than half a grid cell's diagonal "
                     "({:g} m): grains in part of every cell reach no grid point, so their mass and momentum are "
                     "missing from the fields (all of it for a width far below the spacing); use a width of at "
                     "least {:g} m or a finer grid",
                     st.width, st.cutoff, reach, half_diagonal, half_diagonal / st.cutoff);
}

}  // namespace hourglass::cg
