#include "hourglass/dem/silo_geometry.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "hourglass/core/error.hpp"
#include "hourglass/io/config.hpp"

namespace hourglass::dem {

void parse_silo_geometry(const ConfigSection& root, SiloConfig& c, double d) {
  const Range pos = Range::positive(), nonneg = Range::non_negative();
  const ConfigSection silo = root.section("silo");
  const std::string geometry = silo.required_string("geometry", {"cylinder", "slab", "hopper"});
  c.geometry = geometry == "cylinder" ? Geometry::cylinder : geometry == "slab" ? Geometry::slab : Geometry::hopper;
  const ConfigSection outlet = root.section("outlet");
  if (c.geometry != Geometry::slab) {
    c.silo_radius = silo.required_length("radius", pos);
    c.outlet = outlet.required_length("radius", nonneg);
    if (c.silo_radius < 2.0 * d)
      throw ConfigError(fmt::format("{} = {:g} m is too small: the silo must be at least two grain diameters "
                                    "(>= {:g} m) in radius", silo.where("radius"), c.silo_radius, 2.0 * d));
    if (c.outlet >= c.silo_radius)
      throw ConfigError(fmt::format("{} = {:g} m is not smaller than the silo radius silo.radius = {:g} m",
                                    outlet.where("radius"), c.outlet, c.silo_radius));
  } else {
    c.half_width = silo.required_length("half_width", pos);
    c.gap = silo.required_length("gap", pos);
    c.outlet = outlet.required_length("half_width", nonneg);
    if (c.gap <= d)
      throw ConfigError(fmt::format("{} = {:g} m must exceed the grain diameter {:g} m", silo.where("gap"), c.gap, d));
    if (c.half_width < 2.0 * d)
      throw ConfigError(fmt::format("{} = {:g} m is too small: at least two grain diameters ({:g} m)",
                                    silo.where("half_width"), c.half_width, 2.0 * d));
    if (c.outlet >= c.half_width)
      throw ConfigError(fmt::format("{} = {:g} m is not smaller than the silo half-width silo.half_width = {:g} m",
                                    outlet.where("half_width"), c.outlet, c.half_width));
  }
  c.height = silo.required_length("height", pos);
  if (c.geometry == Geometry::hopper) {
    c.hopper_half_angle = silo.required_number("hopper_half_angle", Range{0.0, 90.0, true, true}, "deg");
    const double top = SiloGeometry(c).cone_top();
    if (top + 2.0 * d > c.height)
      throw ConfigError(fmt::format("{}: the hopper's cone ends at z = {:.4g} m (silo.radius, outlet.radius and "
                                    "silo.hopper_half_angle = {:g} deg), which leaves less than two grain diameters "
                                    "below silo.height = {:g} m", silo.where("hopper_half_angle"), top,
                                    c.hopper_half_angle, c.height));
  }
  c.walls = parse_wall_list(root, c.config_name);
}

WallSet silo_walls(const SiloConfig& c) {
  WallSet set;
  if (c.geometry != Geometry::slab) {
    Wall bottom;
    bottom.kind = WallKind::orifice_plane;
    bottom.hole = c.outlet;
    bottom.open = false;
    set.add(bottom, fmt::format("bottom: plane z = 0 with a circular orifice of radius {:g} m on the axis", c.outlet));
    Wall side;
    side.kind = WallKind::cylinder;
    side.radius = c.silo_radius;
    const double z0 = c.geometry == Geometry::hopper ? SiloGeometry(c).cone_top() : 0.0;
    side.lo[2] = z0;
    side.hi[2] = c.height;
    set.add(side, c.geometry == Geometry::hopper
                      ? fmt::format("side: cylinder of radius {:g} m around the z axis, z from {:g} m", c.silo_radius, z0)
                      : fmt::format("side: cylinder of radius {:g} m around the z axis", c.silo_radius));
    if (c.geometry == Geometry::hopper) {
      Wall cone;
      cone.kind = WallKind::cone;
      cone.radius = c.outlet;
      cone.radius_top = c.silo_radius;
      cone.lo[2] = 0.0;
      cone.hi[2] = z0;
      set.add(cone, fmt::format("hopper: cone around the z axis, radius {:g} m at z = 0 to {:g} m at z = {:g} m "
                                "(half-angle {:g} deg)", c.outlet, c.silo_radius, z0, c.hopper_half_angle));
    }
  } else {
    Wall bottom;
    bottom.kind = WallKind::slit_plane;
    bottom.hole = c.outlet;
    set.add(bottom, fmt::format("bottom: plane z = 0 with a slit |x| < {:g} m", c.outlet));
    for (int side = -1; side <= 1; side += 2) {
      Wall plate;
      plate.kind = WallKind::plane;
      plate.origin[1] = side * 0.5 * c.gap;
      plate.normal[0] = 0; plate.normal[1] = 1; plate.normal[2] = 0;
      plate.mu = c.face_wall_mu;
      set.add(plate, fmt::format("plate: plane y = {:g} m", side * 0.5 * c.gap));
    }
    for (int side = -1; side <= 1; side += 2) {
      Wall lateral;
      lateral.kind = WallKind::plane;
      lateral.origin[0] = side * c.half_width;
      lateral.normal[0] = 1; lateral.normal[1] = 0; lateral.normal[2] = 0;
      set.add(lateral, fmt::format("lateral wall: plane x = {:g} m", side * c.half_width));
    }
  }
  add_walls(set, c.walls);
  return set;
}

const char* SiloGeometry::name() const {
  switch (c_.geometry) {
    case Geometry::cylinder: return "cylinder";
    case Geometry::slab: return "slab";
    case Geometry::hopper: return "hopper";
  }
  return "?";
}

double SiloGeometry::cone_top() const {
  if (c_.geometry != Geometry::hopper) return 0.0;
  return (c_.silo_radius - c_.outlet) / std::tan(c_.hopper_half_angle * M_PI / 180.0);
}

double SiloGeometry::cone_radius(double z) const {
  return c_.outlet + z * std::tan(c_.hopper_half_angle * M_PI / 180.0);
}

double SiloGeometry::floor() const { return cone_top(); }

void SiloGeometry::box(double lo[3], double hi[3]) const {
  if (axisymmetric()) {
    lo[0] = lo[1] = -c_.silo_radius;
    hi[0] = hi[1] = c_.silo_radius;
  } else {
    lo[0] = -c_.half_width;
    hi[0] = c_.half_width;
    lo[1] = -0.5 * c_.gap;
    hi[1] = 0.5 * c_.gap;
  }
  lo[2] = 0.0;
  hi[2] = c_.height;
}

void SiloGeometry::domain(double r, double lo[3], double hi[3]) const {
  if (axisymmetric()) {
    lo[0] = lo[1] = -c_.silo_radius - r;
    hi[0] = hi[1] = c_.silo_radius + r;
  } else {
    lo[0] = -c_.half_width - r; hi[0] = c_.half_width + r;
    lo[1] = -0.5 * c_.gap - r; hi[1] = 0.5 * c_.gap + r;
  }
  lo[2] = -c_.reinsert_margin - 4.0 * r;
  hi[2] = c_.height + 2.0 * r;
}

double SiloGeometry::layer_area() const {
  if (axisymmetric()) return M_PI * c_.silo_radius * c_.silo_radius;
  return 2.0 * c_.half_width * c_.gap;
}

double SiloGeometry::gas_height(std::int64_t count, double grain_volume, double fraction, double r) const {
  const double d = 2.0 * r;
  double usable_area = 0.0;
  if (axisymmetric()) usable_area = M_PI * (c_.silo_radius - r) * (c_.silo_radius - r);
  else usable_area = (2.0 * c_.half_width - d) * c_.gap;
  if (c_.geometry != Geometry::hopper) return static_cast<double>(count) * grain_volume / (fraction * usable_area);
  // The hopper: centres within the cone (radius less r / cos(half-angle)) below z_c, then the
  // cylinder; the height whose volume from z = r holds the gas.
  const double volume = static_cast<double>(count) * grain_volume / fraction;
  const double tana = std::tan(c_.hopper_half_angle * M_PI / 180.0);
  const double inset = r / std::cos(c_.hopper_half_angle * M_PI / 180.0);
  const double zc = cone_top();
  auto rho = [&](double z) { return std::max(0.0, c_.outlet + z * tana - inset); };
  auto cumulative = [&](double z) {  // usable volume from z = 0 to z
    const double z0 = std::max(0.0, (inset - c_.outlet) / tana), z1 = std::min(z, zc);
    double v = z1 > z0 ? M_PI / (3.0 * tana) * (std::pow(rho(z1), 3) - std::pow(rho(z0), 3)) : 0.0;
    if (z > zc) v += usable_area * (z - zc);
    return v;
  };
  double a = 0.0, b = zc + volume / usable_area;
  for (int k = 0; k < 200 && b - a > 1e-12 * b; ++k) {
    const double m = 0.5 * (a + b);
    (cumulative(r + m) - cumulative(r) < volume ? a : b) = m;
  }
  return b;
}

void SiloGeometry::sample_section(Rng& rng, double r, double& x, double& y) const {
  if (axisymmetric()) {
    const double R = c_.silo_radius - r;
    do { x = rng.uniform(-R, R); y = rng.uniform(-R, R); } while (x * x + y * y > R * R);
  } else {
    x = rng.uniform(-c_.half_width + r, c_.half_width - r);
    y = rng.uniform(-0.5 * c_.gap + r, 0.5 * c_.gap - r);
  }
}

bool SiloGeometry::inside_shape(double x, double y, double z, double r) const {
  if (c_.geometry != Geometry::hopper || z >= cone_top()) return true;
  // Distance to the cone's surface line in the meridian plane, positive inside.
  const double a = c_.hopper_half_angle * M_PI / 180.0;
  return (cone_radius(z) - std::hypot(x, y)) * std::cos(a) >= r * (1.0 - 1e-9);
}

bool SiloGeometry::outside_section(double x, double y, double margin) const {
  if (axisymmetric()) return std::hypot(x, y) > c_.silo_radius + margin;
  return std::fabs(x) > c_.half_width + margin || std::fabs(y) > 0.5 * c_.gap + margin;
}

std::string SiloGeometry::describe_section() const {
  if (axisymmetric()) return fmt::format("r <= silo.radius = {:g} m", c_.silo_radius);
  return fmt::format("|x| <= silo.half_width = {:g} m, |y| <= silo.gap/2 = {:g} m", c_.half_width, 0.5 * c_.gap);
}

double SiloGeometry::bulk_area(double inset) const {
  if (axisymmetric()) {
    const double R = c_.silo_radius - inset;
    return R > 0.0 ? M_PI * R * R : 0.0;
  }
  const double X = c_.half_width - inset;
  return X > 0.0 ? 2.0 * X * c_.gap : 0.0;
}

bool SiloGeometry::in_bulk(double x, double y, double inset) const {
  if (axisymmetric()) {
    const double R = c_.silo_radius - inset;
    return x * x + y * y < R * R;
  }
  return std::fabs(x) < c_.half_width - inset;
}

}  // namespace hourglass::dem
