#include "hourglass/dem/silo_config.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <utility>

#include <fmt/format.h>

#include "hourglass/core/error.hpp"
#include "hourglass/dem/silo_geometry.hpp"
#include "hourglass/io/config.hpp"

namespace hourglass::dem {

double SiloConfig::mass_of(double r) const { return density * 4.0 / 3.0 * M_PI * r * r * r; }

double SiloConfig::mass_of(double r, std::size_t k) const {
  return (species.size() > 1 ? species.at(k).density : density) * 4.0 / 3.0 * M_PI * r * r * r;
}

double SiloConfig::particle_mass() const { return sizes.mono() ? mass_of(radius) : density * sizes.mean_volume(); }

double SiloConfig::layer_area() const { return SiloGeometry(*this).layer_area(); }

namespace {

const Range kFriction{0.0, 10.0, false, false};
const Range kDensity{1.0, 1e5, false, false};

// The [[wall]] entries' materials (their `material`, or contact.wall_material) into
// c.wall_materials and each Wall::material.
void resolve_wall_materials(SiloConfig& c) {
  for (WallSpec& w : c.walls) {
    if (w.material.empty()) continue;
    if (c.contact_model.normal == NormalModel::linear)
      throw ConfigError(fmt::format("{} is read by contact.model = \"hertz_mindlin\" (with [[material]])", w.material_where));
    const int m = c.materials.find(w.material);
    if (m < 0) throw ConfigError(fmt::format("{} = \"{}\": no [[material]] has that name", w.material_where, w.material));
    const auto at = std::find(c.wall_materials.begin(), c.wall_materials.end(), m);
    w.wall.material = static_cast<std::int32_t>(at - c.wall_materials.begin());
    if (at == c.wall_materials.end()) c.wall_materials.push_back(m);
  }
}

// The linear law's constants as given: contact.kn, kt, nu_n (or restitution), nu_t; walls the same.
void read_linear_constants(const ConfigSection& contact, SiloConfig& c) {
  const Range pos = Range::positive(), nonneg = Range::non_negative();
  c.particle.kn = contact.number("kn", 1e8, pos, "N/m");
  c.particle.kt = contact.number("kt", 2.0 / 7.0 * c.particle.kn, nonneg, "N/m");
  // Damping as a rate, or from the pair restitution a user measures (one of the two).
  if (contact.has("restitution") && contact.has("nu_n"))
    throw ConfigError(fmt::format("{}: give contact.nu_n or contact.restitution, not both (nu_n follows from the "
                                  "restitution)", contact.where("restitution")));
  if (contact.has("restitution")) {
    const double e = contact.number("restitution", 1.0, Range{0.0, 1.0, true, false}, "(dimensionless)");
    // Exact for a pair of r_p grains: with a damping rate, e depends on m_eff (contact_summary).
    const double m_pair = 0.5 * c.density * 4.0 / 3.0 * M_PI * c.radius * c.radius * c.radius;
    c.particle.nu_n = linear_dashpot_nu_n(c.particle.kn, e, m_pair);
  } else {
    c.particle.nu_n = contact.number("nu_n", 1e3, nonneg, "1/s");
  }
  c.particle.nu_t = contact.number("nu_t", c.particle.nu_n / 3.0, nonneg, "1/s");
  c.wall = c.particle;
}

// The linear law from the moduli, as LIGGGHTS `hooke`: kn = hooke_stiffness(E*, R*, m*, v) at the
// impact speed v = contact.impact_velocity, kt = kt_over_kn kn, nu_n from the restitution e; for a
// pair of r_p grains (R* = r_p/2, m* = m/2) and an r_p grain on a plane wall (R* = r_p, m* = m).
void read_linear_moduli(const ConfigSection& contact, SiloConfig& c) {
  for (const char* key : {"kn", "kt", "nu_n"})
    if (contact.has(key))
      throw ConfigError(fmt::format("{}: contact.youngs_modulus is given, and kn, kt and nu_n follow from it (with "
                                    "contact.impact_velocity and contact.restitution): give one or the other",
                                    contact.where(key)));
  const Range modulus{1e3, 1e13, false, false}, poisson{-1.0, 0.5, true, false}, pos = Range::positive();
  Material grain, wall;
  grain.youngs_modulus = contact.number("youngs_modulus", 0.0, modulus, "Pa");
  grain.poisson_ratio = contact.required_number("poisson_ratio", poisson, "(dimensionless)");
  wall.youngs_modulus = contact.number("wall_youngs_modulus", grain.youngs_modulus, modulus, "Pa");
  wall.poisson_ratio = contact.number("wall_poisson_ratio", grain.poisson_ratio, poisson, "(dimensionless)");
  c.impact_velocity = contact.required_number("impact_velocity", pos, "m/s");
  const double e = contact.required_number("restitution", Range{0.0, 1.0, true, false}, "(dimensionless)");
  const double kt_over_kn = contact.number("kt_over_kn", 1.0, Range{0.0, 1.0, false, false}, "(dimensionless)");
  const double m = c.mass_of(c.radius);
  auto spring = [&](PairProperties& p, const Material& other, double r_eff, double m_eff) {
    p.e_star = effective_youngs_modulus(grain, other);
    p.kn = hooke_stiffness(p.e_star, r_eff, m_eff, c.impact_velocity);
    p.kt = kt_over_kn * p.kn;
    p.nu_n = linear_dashpot_nu_n(p.kn, e, m_eff);
    p.restitution = e;
  };
  spring(c.particle, grain, 0.5 * c.radius, 0.5 * m);
  spring(c.wall, wall, c.radius, m);
  // LIGGGHTS' tangential damping: gamma_t = gamma_n (a rate nu_t = nu_n), unless given.
  if (contact.has("nu_t")) {
    c.particle.nu_t = c.wall.nu_t = contact.number("nu_t", 0.0, Range::non_negative(), "1/s");
  } else {
    c.particle.nu_t = c.particle.nu_n;
    c.wall.nu_t = c.wall.nu_n;
  }
}

// [contact]: the model and its constants, for grain pairs and grain-wall contacts. contact.model
// and contact.rolling are read only where given, so the effective config of a linear run without
// them is what it was before these keys (its checkpoints resume).
void read_contact(const ConfigSection& root, const ConfigSection& particles, const ConfigSection& contact, SiloConfig& c) {
  if (contact.has("model"))
    c.contact_model.normal = contact.string("model", "linear", {"linear", "hertz_mindlin"}) == "linear"
                                 ? NormalModel::linear : NormalModel::hertz_mindlin;
  if (contact.has("rolling"))
    c.contact_model.rolling = contact.string("rolling", "none", {"none", "constant_torque"}) == "none"
                                  ? RollingModel::none : RollingModel::constant_torque;
  const bool rolls = c.contact_model.rolling == RollingModel::constant_torque;
  if (c.contact_model.normal == NormalModel::linear) {
    for (const char* list : {"material", "material_pair"})
      if (root.has(list))
        throw ConfigError(fmt::format("{}: [[{}]] is read by contact.model = \"hertz_mindlin\"; the linear law takes "
                                      "contact.kn, contact.kt, ... or contact.youngs_modulus, ...", root.where(list), list));
    for (const char* key : {"particle_material", "wall_material"})
      if (contact.has(key))
        throw ConfigError(fmt::format("{} is a key of contact.model = \"hertz_mindlin\"", contact.where(key)));
    for (const char* key : {"species", "species_number_fractions", "species_mass_fractions"})
      if (particles.has(key))
        throw ConfigError(fmt::format("{} is read by contact.model = \"hertz_mindlin\": species are [[material]]s",
                                      particles.where(key)));
    if (!(c.density > 0.0)) c.density = particles.required_number("density", kDensity, "kg/m^3");
    c.species = {Species{"", -1, c.density, 1.0}};
    c.wall_materials = {-1};
    if (contact.has("youngs_modulus")) {
      read_linear_moduli(contact, c);
    } else {
      for (const char* key : {"impact_velocity", "poisson_ratio", "wall_youngs_modulus", "wall_poisson_ratio",
                              "kt_over_kn"})
        if (contact.has(key))
          throw ConfigError(fmt::format("{} is read with contact.youngs_modulus (the linear law from the moduli) or "
                                        "contact.model = \"hertz_mindlin\"", contact.where(key)));
      read_linear_constants(contact, c);
    }
    c.particle.mu = contact.number("mu", 0.5, kFriction, "(dimensionless)");
    c.wall.mu = contact.number("wall_mu", c.particle.mu, kFriction, "(dimensionless)");
    // Read only where given (slab only, checked with the geometry): the plates as their own material.
    if (contact.has("face_wall_mu"))
      c.face_wall_mu = contact.number("face_wall_mu", c.wall.mu, kFriction, "(dimensionless)");
    if (rolls) {
      c.particle.mu_roll = contact.required_number("rolling_friction", Range{0.0, 1.0, false, false},
                                                          "(dimensionless)");
      c.wall.mu_roll = contact.number("wall_rolling_friction", c.particle.mu_roll,
                                                 Range{0.0, 1.0, false, false}, "(dimensionless)");
    }
    return;
  }
  for (const char* key : {"kn", "kt", "nu_n", "nu_t", "restitution", "mu", "wall_mu", "face_wall_mu",
                          "rolling_friction", "wall_rolling_friction", "youngs_modulus", "poisson_ratio",
                          "wall_youngs_modulus", "wall_poisson_ratio", "kt_over_kn"})
    if (contact.has(key))
      throw ConfigError(fmt::format("{} is a key of the linear law; contact.model = \"hertz_mindlin\" takes its "
                                    "constants from [[material]] (and [[material_pair]])", contact.where(key)));
  c.materials = read_material_table(root);
  if (c.materials.materials.empty())
    throw ConfigError(fmt::format("{} = \"hertz_mindlin\" needs at least one [[material]] (youngs_modulus, "
                                  "poisson_ratio, friction, restitution)", contact.where("model")));
  c.species = read_species(particles, contact, c.materials, c.density);
  c.particle_material = c.species[0].material;
  double mean = 0.0;
  for (const Species& sp : c.species) mean += sp.number_fraction * sp.density;
  c.density = c.species.size() > 1 ? mean : c.species[0].density;
  c.wall_material = contact.string("wall_material", c.particle_material);
  const int grain = c.species[0].material_index, wall = c.materials.find(c.wall_material);
  if (wall < 0)
    throw ConfigError(fmt::format("{} = \"{}\": no [[material]] has that name", contact.where("wall_material"),
                                  c.wall_material));
  c.wall_materials = {wall};
  c.particle = c.materials.mix(grain, grain);
  c.wall = c.materials.mix(grain, wall);
}

// A material with rolling friction needs the rolling piece (or contact.rolling = "none" said).
void check_rolling(const ConfigSection& root, const ConfigSection& contact, const SiloConfig& c) {
  if (c.contact_model.normal == NormalModel::linear || c.contact_model.rolling == RollingModel::constant_torque ||
      contact.has("rolling"))
    return;
  for (const Species& a : c.species) {
    for (const Species& b : c.species)
      if (c.materials.mix(a.material_index, b.material_index).mu_roll > 0.0)
        throw ConfigError(fmt::format("{}: a material has rolling_friction > 0 but contact.rolling is not set: give "
                                      "contact.rolling = \"constant_torque\" (or \"none\" to ignore it)",
                                      root.where("material")));
    for (int m : c.wall_materials)
      if (c.materials.mix(a.material_index, m).mu_roll > 0.0)
        throw ConfigError(fmt::format("{}: a material has rolling_friction > 0 but contact.rolling is not set: give "
                                      "contact.rolling = \"constant_torque\" (or \"none\" to ignore it)",
                                      root.where("material")));
  }
}

}  // namespace

SiloConfig parse_silo_config(const ConfigFile& file) {
  SiloConfig c;
  c.config_text = file.text();
  c.config_name = file.name();
  const ConfigSection root = file.root();
  const Range pos = Range::positive(), nonneg = Range::non_negative();

  const ConfigSection particles = root.section("particles");
  c.count = particles.required_integer("count", 1, 50'000'000);
  c.sizes = parse_size_distribution(particles);
  c.radius = c.sizes.reference_radius();
  // Required by the linear law; with [[material]]s only where a grain material gives no density.
  if (particles.has("density")) c.density = particles.required_number("density", kDensity, "kg/m^3");
  // d = 2 r_p sets the defaults that scale with the grains; d_max = 2 r_max the room a grain needs.
  const double d = 2.0 * c.radius, d_max = 2.0 * c.sizes.radius_max;
  file.set_grain_diameter(d);  // lengths after [particles] may be given as "12 d"

  const ConfigSection run = root.section("run");
  c.seed = static_cast<std::uint64_t>(run.integer("seed", 1, 0, std::numeric_limits<std::int64_t>::max()));
  c.dt = run.number("dt", 1e-6, pos, "s");
  c.gravity = run.number("gravity", 9.81, nonneg, "m/s^2");
  c.discharge_time = run.required_number("discharge_time", nonneg, "s");
  c.on_gpu = run.string("device", "cpu", {"cpu", "gpu"}) == "gpu";

  const ConfigSection contact = root.section("contact");
  read_contact(root, particles, contact, c);

  parse_silo_geometry(root, c, d_max);
  if (c.face_wall_mu >= 0.0 && c.geometry != Geometry::slab)
    throw ConfigError(fmt::format("{} is the friction of the slab's plates: silo.geometry = \"slab\" only",
                                  contact.where("face_wall_mu")));
  resolve_wall_materials(c);
  check_rolling(root, contact, c);

  const ConfigSection fill = root.section("fill");
  c.fill_fraction = fill.number("volume_fraction", 0.3, Range{0.01, 0.35, false, false}, "(dimensionless)");
  const double m = c.particle_mass();
  // Default: the energy of a grain moving at 1% of sqrt(g d).
  c.settle_energy = fill.number("settle_energy", 0.5 * m * 1e-4 * c.gravity * d, pos, "J per grain");
  c.settle_min_time = fill.number("settle_min_time", 0.1, nonneg, "s");
  c.settle_max_time = fill.number("settle_max_time", 5.0, nonneg, "s");
  if (c.settle_max_time < c.settle_min_time)
    throw ConfigError(fmt::format("{} = {:g} s is below fill.settle_min_time = {:g} s", fill.where("settle_max_time"),
                                  c.settle_max_time, c.settle_min_time));

  const ConfigSection reinsert = root.section("reinsert");
  c.reinsert = reinsert.boolean("enabled", true);
  c.reinsert_margin = reinsert.length("margin", 2.0 * d_max, pos);
  c.band_gap = reinsert.length("band_gap", 2.0 * d_max, nonneg);
  c.band_height = reinsert.length("band_height", 4.0 * d_max, Range{d_max, INFINITY, false, false});
  c.reinsert_velocity = reinsert.number("velocity", 0.0, Range{-100.0, 0.0, false, false}, "m/s");
  c.reinsert_interval = reinsert.number("check_interval", 1e-3, pos, "s");

  const ConfigSection neighbor = root.section("neighbor");
  c.skin = neighbor.length("skin", 0.1 * c.radius, Range{0.0, c.radius * 2.0, true, false});

  const ConfigSection output = root.section("output");
  c.log_interval = output.number("log_interval", 0.01, pos, "s");
  c.snapshot_interval = output.number("snapshot_interval", 0.0, nonneg, "s");
  c.snapshot_start = output.number("snapshot_start", 0.0, nonneg, "s");
  c.snapshot_contacts = output.boolean("snapshot_contacts", true);
  c.snapshot_files = output.boolean("snapshot_files", true);
  c.checkpoint_interval = output.number("checkpoint_interval", 0.1, nonneg, "s");
  c.vtk = output.boolean("vtk", false);

  const ConfigSection initial = root.section("initial");
  c.initial_state = initial.string("state", "");

  const ConfigSection watchdog = root.section("watchdog");
  c.watchdog = watchdog.boolean("enabled", true);
  c.watchdog_box_margin = watchdog.length("box_margin", d_max, nonneg);
  c.watchdog_max_overlap = watchdog.number("max_overlap", 0.5, Range{0.0, 1.0, true, false}, "grain diameters");
  c.watchdog_energy_factor = watchdog.number("energy_factor", 2.0, pos, "(dimensionless)");

  // The impact speed of the Hertz contact time: by default a fall through the whole silo height.
  if (c.contact_model.normal == NormalModel::hertz_mindlin) {
    const double fall = std::sqrt(2.0 * c.gravity * c.height);
    c.impact_velocity = fall > 0.0 ? contact.number("impact_velocity", fall, pos, "m/s")
                                   : contact.required_number("impact_velocity", pos, "m/s");
  }

  file.reject_unknown_keys();
  c.effective = file.effective();
  c.effective.erase("initial.state");

  // Times are counted in steps (int64): a time of more than kMaxSteps steps is refused rather
  // than overflowing the count (a run that long is a typo: 1e15 steps are years of CPU).
  constexpr double kMaxSteps = 1e15;
  const std::pair<const ConfigSection*, const char*> times[] = {
      {&run, "discharge_time"},       {&fill, "settle_min_time"},      {&fill, "settle_max_time"},
      {&reinsert, "check_interval"},  {&output, "log_interval"},       {&output, "snapshot_interval"},
      {&output, "snapshot_start"},    {&output, "checkpoint_interval"}};
  const double values[] = {c.discharge_time, c.settle_min_time, c.settle_max_time, c.reinsert_interval,
                           c.log_interval, c.snapshot_interval, c.snapshot_start, c.checkpoint_interval};
  for (std::size_t k = 0; k < std::size(values); ++k)
    if (values[k] / c.dt > kMaxSteps)
      throw ConfigError(fmt::format("{} = {:g} s is {:.3g} steps of run.dt = {:g} s: more than the {:g} steps a run "
                                    "may count", times[k].first->where(times[k].second), values[k], values[k] / c.dt,
                                    c.dt, kMaxSteps));

  // Cross-checks that need several keys.
  // The heaviest pair is the most damped, the lightest the shortest contact (mono: both m/2; the
  // Hertz contact time also grows with the radius).
  const double m_heavy = 0.5 * c.mass_of(c.sizes.radius_max), m_light = 0.5 * c.mass_of(c.sizes.radius_min);
  const char* smallest = c.sizes.mono() ? "" : ", the two smallest grains";
  if (c.contact_model.normal == NormalModel::linear &&
      !std::isfinite(pair_collision(c, c.sizes.radius_max).contact_time))
    throw ConfigError(fmt::format("{}: contact.nu_n = {:g} 1/s overdamps the contact (kn = {:g} N/m, m_eff = {:g} kg): "
                                  "need nu_n < 2 sqrt(kn/m_eff) = {:g} 1/s", file.name(), c.particle.nu_n,
                                  c.particle.kn, m_heavy, 2.0 * std::sqrt(c.particle.kn / m_heavy)));
  // With several species the shortest of their pairs' (the light pairs of the stiff materials).
  CollisionFigures pair = pair_collision(c, c.sizes.radius_min);
  for (std::size_t a = 0; a < c.species.size(); ++a)
    for (std::size_t b = a; b < c.species.size(); ++b) {
      const CollisionFigures f = pair_collision(c, c.sizes.radius_min, a, b);
      if (!(f.contact_time >= pair.contact_time)) pair = f;
    }
  if (!std::isfinite(pair.contact_time))
    throw ConfigError(fmt::format("{}: the Hertz-Mindlin pair collision at contact.impact_velocity = {:g} m/s does not end "
                                  "(restitution {:g})", file.name(), c.impact_velocity, c.particle.restitution));
  const double dt_max = pair.contact_time / 10.0;
  if (c.dt > dt_max) {
    if (c.contact_model.normal == NormalModel::linear)
      throw ConfigError(fmt::format("{}: run.dt = {:g} s is unstable: it must not exceed a tenth of the pair contact "
                                    "time t_c = {:g} s (kn = {:g} N/m, m_eff = {:g} kg{}), i.e. dt <= {:g} s",
                                    run.where("dt"), c.dt, pair.contact_time, c.particle.kn, m_light, smallest, dt_max));
    throw ConfigError(fmt::format("{}: run.dt = {:g} s is unstable: it must not exceed a tenth of the Hertz pair contact "
                                  "time t_c = {:g} s (E* = {:g} Pa, R* = {:g} m, m* = {:g} kg{}, impact speed "
                                  "contact.impact_velocity = {:g} m/s), i.e. dt <= {:g} s",
                                  run.where("dt"), c.dt, pair.contact_time, c.particle.e_star,
                                  0.5 * c.sizes.radius_min, m_light, smallest, c.impact_velocity, dt_max));
  }
  const double gas_height = SiloGeometry(c).gas_height(c.count, c.sizes.mean_volume(), c.fill_fraction, c.sizes.radius_max);
  if (gas_height + d_max > c.height)
    throw ConfigError(fmt::format("{}: particles.count = {} grains do not fit: as a gas at fill.volume_fraction = {:g} "
                                  "they need a column {:.4g} m high, but silo.height = {:g} m",
                                  file.name(), c.count, c.fill_fraction, gas_height + d_max, c.height));
  return c;
}

CollisionFigures pair_collision(const SiloConfig& c, double radius) {
  return dispatch_contact_model(c.contact_model, [&]<class Model>() {
    return Model::collision(Model::make(c.particle), 0.5 * c.mass_of(radius), 0.5 * radius, c.impact_velocity);
  });
}

CollisionFigures pair_collision(const SiloConfig& c, double radius, std::size_t a, std::size_t b) {
  if (c.species.size() <= 1) return pair_collision(c, radius);
  const PairProperties pp = c.materials.mix(c.species.at(a).material_index, c.species.at(b).material_index);
  const double ma = c.mass_of(radius, a), mb = c.mass_of(radius, b);
  return dispatch_contact_model(c.contact_model, [&]<class Model>() {
    return Model::collision(Model::make(pp), pair_m_eff(ma, mb), 0.5 * radius, c.impact_velocity);
  });
}

CollisionFigures wall_collision(const SiloConfig& c) {
  return dispatch_contact_model(c.contact_model, [&]<class Model>() {
    return Model::collision(Model::make(c.wall), c.mass_of(c.radius), wall_r_eff(c.radius, 0.0),
                            c.impact_velocity);
  });
}

namespace {

// Each pair of species: its t_c and e for grains of radius r_p (several species only).
std::string species_summary(const SiloConfig& c) {
  if (c.species.size() <= 1) return "";
  std::string out = "; species pairs (r_p grains):";
  for (std::size_t a = 0; a < c.species.size(); ++a)
    for (std::size_t b = a; b < c.species.size(); ++b) {
      const CollisionFigures f = pair_collision(c, c.radius, a, b);
      out += fmt::format(" {}-{} t_c = {:.4g} s, e = {:.4f};", c.species[a].material, c.species[b].material,
                         f.contact_time, f.restitution);
    }
  out.pop_back();
  return out;
}

}  // namespace

std::string contact_summary(const SiloConfig& c) {
  std::string rolling = species_summary(c);
  if (c.contact_model.rolling == RollingModel::constant_torque)
    rolling += fmt::format("; rolling: constant torque, mu_r = {:g} (wall {:g})", c.particle.mu_roll,
                          c.wall.mu_roll);
  const CollisionFigures wall = wall_collision(c);
  if (c.contact_model.normal == NormalModel::hertz_mindlin) {
    const CollisionFigures pair = pair_collision(c, c.radius), light = pair_collision(c, c.sizes.radius_min);
    return fmt::format("contacts: Hertz-Mindlin at an impact speed of {:.4g} m/s: pair{} t_c = {:.4g} s, e = {:.4f} "
                       "(E* = {:.4g} Pa, G* = {:.4g} Pa, mu = {:g}); wall t_c = {:.4g} s, e = {:.4f} (E* = {:.4g} Pa, "
                       "mu = {:g}); dt = {:g} s (bound t_c/10{} = {:.4g} s, {:.1f} steps per contact){}",
                       c.impact_velocity, c.sizes.mono() ? "" : " of r_p grains", pair.contact_time, pair.restitution,
                       c.particle.e_star, c.particle.g_star, c.particle.mu, wall.contact_time, wall.restitution,
                       c.wall.e_star, c.wall.mu, c.dt, c.sizes.mono() ? "" : " of the lightest pair",
                       light.contact_time / 10.0, light.contact_time / c.dt, rolling);
  }
  // The linear law from the moduli (impact_velocity > 0): the springs it gave.
  const std::string moduli =
      c.impact_velocity > 0.0
          ? fmt::format("linear from the moduli at an impact speed of {:.4g} m/s: pair kn = {:.6g} N/m (E* = {:.4g} Pa), "
                        "wall kn = {:.6g} N/m (E* = {:.4g} Pa), kt/kn = {:g}; ", c.impact_velocity, c.particle.kn,
                        c.particle.e_star, c.wall.kn, c.wall.e_star, c.particle.kt / c.particle.kn)
          : std::string();
  if (c.sizes.mono()) {
    const CollisionFigures pair = pair_collision(c, c.radius);
    return fmt::format("contacts: {}pair t_c = {:.4g} s, e = {:.4f}; wall t_c = {:.4g} s, e = {:.4f}; nu_n = {:.6g} 1/s; "
                       "dt = {:g} s (bound t_c/10 = {:.4g} s, {:.1f} steps per pair contact){}",
                       moduli, pair.contact_time, pair.restitution, wall.contact_time, wall.restitution,
                       c.particle.nu_n, c.dt, pair.contact_time / 10.0, pair.contact_time / c.dt, rolling);
  }
  // A damping rate gives each pair mass its own t_c and e: r_p pairs, and the lightest and heaviest.
  const CollisionFigures pair = pair_collision(c, c.radius), light = pair_collision(c, c.sizes.radius_min),
                         heavy = pair_collision(c, c.sizes.radius_max);
  return fmt::format("contacts: {}pair of r_p grains t_c = {:.4g} s, e = {:.4f} (pairs from r_min to r_max: t_c {:.4g} to "
                     "{:.4g} s, e {:.4f} to {:.4f}); wall t_c = {:.4g} s, e = {:.4f}; nu_n = {:.6g} 1/s; dt = {:g} s "
                     "(bound t_c/10 of the lightest pair = {:.4g} s, {:.1f} steps per contact); sizes: {}{}",
                     moduli, pair.contact_time, pair.restitution, light.contact_time, heavy.contact_time, light.restitution,
                     heavy.restitution, wall.contact_time, wall.restitution, c.particle.nu_n, c.dt,
                     light.contact_time / 10.0, light.contact_time / c.dt, c.sizes.describe(), rolling);
}

}  // namespace hourglass::dem
