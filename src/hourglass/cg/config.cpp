#include "hourglass/cg/config.hpp"

#include <cmath>

#include <fmt/format.h>

#include "hourglass/core/error.hpp"

namespace hourglass::cg {

namespace {

// An axis from <name>_min, <name>_max and either <name>_points or <name>_spacing (not both; a
// single point when min == max and neither is given).
Axis read_axis(const ConfigSection& grid, const std::string& name, bool non_negative) {
  const Range range = non_negative ? Range::non_negative() : Range::any();
  const double lo = grid.required_number(name + "_min", range, "m");
  const double hi = grid.required_number(name + "_max", range, "m");
  if (hi < lo)
    throw ConfigError(fmt::format("{}: must be >= {}_min ({:g} m)", grid.where(name + "_max"), name, lo));
  const bool has_points = grid.has(name + "_points"), has_spacing = grid.has(name + "_spacing");
  if (has_points && has_spacing)
    throw ConfigError(fmt::format("{}: give {}_points or {}_spacing, not both", grid.where(name + "_spacing"), name, name));
  if (has_spacing) {
    const double sp = grid.number(name + "_spacing", 0.0, Range::positive(), "m");
    if ((hi - lo) / sp > 1e6)
      throw ConfigError(fmt::format("{}: {:g} m gives more than 1e6 points over [{:g}, {:g}] m",
                                    grid.where(name + "_spacing"), sp, lo, hi));
    return Axis::with_spacing(lo, hi, sp);
  }
  if (!has_points && hi == lo) return Axis{lo, hi, 1};
  if (!has_points)
    throw ConfigError(fmt::format("{}: missing {}_points or {}_spacing for the axis from {:g} to {:g} m",
                                  grid.where(name + "_points"), name, name, lo, hi));
  const auto n = static_cast<int>(grid.integer(name + "_points", 1, 1, 1'000'000));
  if (n > 1 && hi == lo)
    throw ConfigError(fmt::format("{}: {} points need {}_max > {}_min", grid.where(name + "_points"), n, name, name));
  return Axis{lo, hi, n};
}

Vec3 read_point(const ConfigSection& sec, const std::string& key) {
  const auto v = sec.number_list(key, {}, Range::any(), "m");
  if (v.size() != 3) throw ConfigError(fmt::format("{}: must be [x, y, z] in m", sec.where(key)));
  return {v[0], v[1], v[2]};
}

}  // namespace

Settings settings_from_config(const ConfigSection& root, std::size_t n_snapshots) {
  Settings s;
  const ConfigSection kernel = root.section("kernel");
  s.kernel = kernel.string("type", "gaussian", {"gaussian", "lucy"}) == "lucy" ? KernelKind::lucy : KernelKind::gaussian;
  s.width = kernel.required_number("width", Range::positive(), "m");
  s.cutoff = kernel.number("cutoff", 3.0, Range::closed(1.0, 10.0), "widths");
  s.contact_integral =
      kernel.string("contact_integral", "exact", {"exact", "nodes"}) == "nodes" ? ContactIntegral::nodes : ContactIntegral::exact;
  s.segment_order = static_cast<int>(kernel.integer("segment_order", s.contact_integral == ContactIntegral::nodes ? 3 : 6,
                                                    s.contact_integral == ContactIntegral::nodes ? 1 : 2, 32));

  const ConfigSection grid = root.section("grid");
  const std::string kind = grid.required_string("kind", {"cartesian", "planar", "axisymmetric", "line"});
  if (kind == "cartesian") {
    s.grid = GridSpec::cartesian(read_axis(grid, "x", false), read_axis(grid, "y", false), read_axis(grid, "z", false));
  } else if (kind == "planar") {
    const std::string plane = grid.string("plane", "xz", {"xz", "xy"});
    const Plane p = plane == "xz" ? Plane::xz : Plane::xy;
    s.grid = GridSpec::planar(p, read_axis(grid, "x", false), read_axis(grid, p == Plane::xz ? "z" : "y", false));
  } else if (kind == "axisymmetric") {
    const double ax = grid.number("axis_x", 0.0, Range::any(), "m");
    const double ay = grid.number("axis_y", 0.0, Range::any(), "m");
    s.grid = GridSpec::axisymmetric(read_axis(grid, "r", true), read_axis(grid, "z", false), ax, ay);
  } else {
    const Vec3 a = read_point(grid, "start"), b = read_point(grid, "end");
    const auto n = static_cast<int>(grid.integer("points", 2, 1, 1'000'000));
    const auto dim = static_cast<int>(grid.integer("dim", 3, 2, 3));
    const std::string plane = grid.string("plane", "xz", {"xz", "xy"});
    s.grid = GridSpec::line(a, b, n, dim, plane == "xz" ? Plane::xz : Plane::xy);
  }

  const ConfigSection fields = root.section("fields");
  s.fields.momentum = fields.boolean("momentum", true);
  s.fields.kinetic_stress = fields.boolean("kinetic_stress", true);
  s.fields.contact_stress = fields.boolean("contact_stress", true);
  s.axisymmetric_kinetic = fields.string("axisymmetric_kinetic", "exact", {"exact", "ring_velocity"}) == "ring_velocity"
                               ? AxisymmetricKinetic::ring_velocity
                               : AxisymmetricKinetic::exact;

  const ConfigSection stats = root.section("statistics");
  if (stats.has("blocks") && stats.has("block_size"))
    throw ConfigError(fmt::format("{}: give statistics.blocks or statistics.block_size, not both", stats.where("block_size")));
  if (stats.has("block_size")) {
    s.block_size = static_cast<std::size_t>(stats.integer("block_size", 1, 1, 1'000'000));
  } else {
    const auto blocks = static_cast<std::size_t>(stats.integer("blocks", 10, 1, 1'000'000));
    s.block_size = std::max<std::size_t>(1, n_snapshots / blocks);
  }
  s.threads = static_cast<int>(root.integer("threads", 0, 0, 1024));
  if (const std::string why = kernel_resolution_problem(s); !why.empty())
    throw ConfigError(fmt::format("{}: {}", kernel.where("width"), why));
  s.validate();
  return s;
}

}  // namespace hourglass::cg
