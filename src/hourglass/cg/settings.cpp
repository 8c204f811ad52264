#include "hourglass/cg/settings.hpp"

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
}

}  // namespace hourglass::cg
