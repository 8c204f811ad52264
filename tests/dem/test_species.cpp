// Several grain species and wall materials (EngineSettings::materials, particles.species, [[wall]]
// material): each pair of species and each species-wall pair collides with its own mixed
// material (Hertz closed form), a two-species silo keeps every species' count and mass through a
// run and a restart, and unknown names in a deck are refused by name.
#include <gtest/gtest.h>

#include <atomic>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <string>
#include <unistd.h>

#include "hourglass/core/error.hpp"
#include "hourglass/dem/engine.hpp"
#include "hourglass/dem/materials.hpp"
#include "hourglass/dem/silo_config.hpp"
#include "hourglass/dem/simulation.hpp"
#include "hourglass/dem/species.hpp"
#include "hourglass/io/config.hpp"

namespace hd = hourglass::dem;
namespace fs = std::filesystem;

namespace {

// Hertz elastic head-on collision: t_c = 2 I delta_max / v, delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5),
// I = (2/5) B(2/5, 1/2).
double hertz_contact_time(double e_star, double r_eff, double m_eff, double v) {
  const double integral = 0.4 * std::tgamma(0.4) * std::tgamma(0.5) / std::tgamma(0.9);
  return 2.0 * integral * std::pow(15.0 * m_eff * v * v / (16.0 * e_star * std::sqrt(r_eff)), 0.4) / v;
}

hd::Material material(const char* name, double e_modulus, double nu, double rho, double e) {
  hd::Material m;
  m.name = name;
  m.youngs_modulus = e_modulus;
  m.poisson_ratio = nu;
  m.density = rho;
  m.friction = 0.5;
  m.restitution = e;
  return m;
}

double sphere_mass(double rho, double r) { return rho * 4.0 / 3.0 * M_PI * r * r * r; }

}  // namespace

// Three head-on pairs (A-B, A-A, B-B) and two grains on planes of two wall materials, in one engine:
// the SIMD kernel's lanes hold contacts of different species pairs in the same block, and the wall
// loop indexes the wall's material. Elastic materials: each contact time is the Hertz closed form
// of its pair's E*, R*, m* (1 %). Damped: each restitution is its pair's mixed e (1 %).
TEST(Species, BinaryCollisionsOfTwoSpeciesGiveTheirPairsMixedContactTimeAndRestitution) {
  for (const bool damped : {false, true}) {
    for (const int threads : {1, 2}) {
      SCOPED_TRACE(std::string(damped ? "damped" : "elastic") + ", threads " + std::to_string(threads));
      hd::MaterialTable t;
      t.materials = {material("A", 5e7, 0.25, 2500.0, damped ? 0.95 : 1.0),
                     material("B", 2e8, 0.3, 7800.0, damped ? 0.9 : 1.0),
                     material("W0", 1e8, 0.3, 0.0, damped ? 0.8 : 1.0),
                     material("W1", 2e11, 0.3, 0.0, damped ? 0.85 : 1.0)};
      const double r[2] = {2e-3, 1.5e-3}, rho[2] = {2500.0, 7800.0};
      const double m[2] = {sphere_mass(rho[0], r[0]), sphere_mass(rho[1], r[1])};
      hd::EngineSettings s;
      s.model = {hd::NormalModel::hertz_mindlin, hd::RollingModel::none};
      s.gravity[2] = 0.0;
      s.skin = 2e-4;
      for (int k = 0; k < 3; ++k) { s.domain_lo[k] = -0.05; s.domain_hi[k] = 0.05; }
      hd::MaterialGrid& g = s.materials;
      g.species = 2;
      g.wall_materials = 2;
      for (int a = 0; a < 2; ++a)
        for (int b = 0; b < 2; ++b) g.pair.push_back(t.mix(a, b));
      for (int a = 0; a < 2; ++a)
        for (int w = 0; w < 2; ++w) g.wall.push_back(t.mix(a, 2 + w));
      s.particle = g.pair[0];
      s.wall = g.wall[0];

      // Contact k: grains (species a, b) or a grain of species a on wall material w.
      struct Case { int a, b, wall; double y; };
      const Case cases[5] = {{0, 1, -1, 0.0}, {0, 0, -1, 0.02}, {1, 1, -1, -0.02}, {1, -1, 1, 0.0}, {0, -1, 0, 0.0}};
      const double v = 1.0, gap = 1e-7, zw = 0.03;
      double tc[5], e_want[5];
      for (int k = 0; k < 5; ++k) {
        const Case& c = cases[k];
        const hd::PairProperties& pp = c.wall < 0 ? g.pair[static_cast<std::size_t>(2 * c.a + c.b)]
                                                   : g.wall[static_cast<std::size_t>(2 * c.a + c.wall)];
        const double r_eff = c.wall < 0 ? hd::pair_r_eff(r[c.a], r[c.b]) : r[c.a];
        const double m_eff = c.wall < 0 ? hd::pair_m_eff(m[c.a], m[c.b]) : m[c.a];
        tc[k] = hertz_contact_time(pp.e_star, r_eff, m_eff, v);
        e_want[k] = pp.restitution;
      }
      EXPECT_NEAR(e_want[0], damped ? std::sqrt(0.95 * 0.9) : 1.0, 1e-15);
      // The pairs differ: a test that mixed them up would fail.
      EXPECT_GT(std::fabs(tc[0] / tc[1] - 1.0), 0.05);
      EXPECT_GT(std::fabs(tc[3] / tc[4] - 1.0), 0.05);
      const double dt = *std::min_element(tc, tc + 5) / 500.0;
      s.dt = dt;
      hd::Engine e(s);
      e.set_threads(threads);
      hd::Wall low, high;  // z = -zw (normal +z, material 1), z = +zw (normal -z, material 0)
      low.origin[2] = -zw; low.material = 1;
      high.origin[2] = zw; high.normal[2] = -1.0; high.material = 0;
      e.walls = {low, high};
      std::int64_t id = 0;
      for (int k = 0; k < 3; ++k) {
        const Case& c = cases[k];
        e.particles.add(id++, -r[c.a] - gap, c.y, 0.0, r[c.a], m[c.a], static_cast<std::uint16_t>(c.a));
        e.particles.add(id++, r[c.b] + gap, c.y, 0.0, r[c.b], m[c.b], static_cast<std::uint16_t>(c.b));
      }
      e.particles.add(id++, 0.01, 0.0, -zw + r[1] + gap, r[1], m[1], 1);
      e.particles.add(id++, -0.01, 0.0, zw - r[0] - gap, r[0], m[0], 0);
      for (int k = 0; k < 3; ++k) {
        e.particles.vx(static_cast<std::size_t>(2 * k)) = 0.5 * v;
        e.particles.vx(static_cast<std::size_t>(2 * k + 1)) = -0.5 * v;
      }
      e.particles.vz(6) = -v;
      e.particles.vz(7) = v;
      std::int64_t in_contact[5] = {0, 0, 0, 0, 0};
      const auto steps = static_cast<int>(1.5 * *std::max_element(tc, tc + 5) / dt);
      auto index_of = [&](std::int64_t want) {
        for (std::size_t i = 0; i < e.particles.size(); ++i)
          if (e.particles.id[i] == want) return i;
        return std::size_t{0};
      };
      for (int step = 0; step < steps; ++step) {
        e.run(1);
        const hd::ParticleStore& p = e.particles;
        for (int k = 0; k < 3; ++k) {
          const std::size_t i = index_of(2 * k), j = index_of(2 * k + 1);
          if (p.x(j) - p.x(i) < p.radius(i) + p.radius(j)) ++in_contact[k];
        }
        if (p.z(index_of(6)) + zw < r[1]) ++in_contact[3];
        if (zw - p.z(index_of(7)) < r[0]) ++in_contact[4];
      }
      const hd::ParticleStore& p = e.particles;
      double e_got[5];
      for (int k = 0; k < 3; ++k)
        e_got[k] = (p.vx(index_of(2 * k + 1)) - p.vx(index_of(2 * k))) / v;
      e_got[3] = p.vz(index_of(6)) / v;
      e_got[4] = -p.vz(index_of(7)) / v;
      for (int k = 0; k < 5; ++k) {
        SCOPED_TRACE("contact " + std::to_string(k));
        if (!damped) {
          EXPECT_NEAR(static_cast<double>(in_contact[k]) * dt, tc[k], 0.01 * tc[k]);
          EXPECT_NEAR(e_got[k], 1.0, 1e-3);
        } else {
          EXPECT_NEAR(e_got[k], e_want[k], 0.01 * e_want[k]);
        }
      }
    }
  }
}

namespace {

// A small two-species silo: bead (7520 kg/m^3) and glass (2500 kg/m^3) by mass 0.4 / 0.6 in a steel
// silo, with a rubber catch plane below the re-insertion margin (a second wall material).
std::string two_species_deck(const std::string& extra_particles = "", const std::string& extra = "") {
  return R"([run]
seed = 3
dt = 6e-5
discharge_time = 0.2

[particles]
count = 600
radius = 0.015625
species = ["bead", "glass"]
species_mass_fractions = [0.4, 0.6]
)" + extra_particles + R"(
[contact]
model = "hertz_mindlin"
wall_material = "steel"
impact_velocity = 3.0

[silo]
geometry = "cylinder"
radius = 0.17
height = 0.7

[outlet]
radius = 0.09375

[fill]
settle_min_time = 0.08
settle_max_time = 0.15
settle_energy = 1e-4

[reinsert]
enabled = true
margin = 0.0625
band_gap = 0.0625
band_height = 0.125
check_interval = 0.003

[neighbor]
skin = 0.005

[output]
log_interval = 0.01
checkpoint_interval = 0.0

[[material]]
name = "bead"
youngs_modulus = 5e7
poisson_ratio = 0.3
density = 7520.0
friction = 0.5
restitution = 0.9

[[material]]
name = "glass"
youngs_modulus = 6e7
poisson_ratio = 0.25
density = 2500.0
friction = 0.4
restitution = 0.92

[[material]]
name = "steel"
youngs_modulus = 2e11
poisson_ratio = 0.3
friction = 0.5
restitution = 0.9

[[material]]
name = "rubber"
youngs_modulus = 1e7
poisson_ratio = 0.45
friction = 0.8
restitution = 0.6

[[wall]]
type = "plane"
point = [0.0, 0.0, -0.2]
normal = [0.0, 0.0, 1.0]
material = "rubber"
)" + extra;
}

hd::SiloConfig parse(const std::string& deck) {
  return hd::parse_silo_config(hourglass::ConfigFile::parse(deck, "two_species.toml"));
}

std::string config_error(const std::string& deck) {
  try {
    parse(deck);
  } catch (const hourglass::ConfigError& e) {
    return e.what();
  }
  return "";
}

// Per species: the count and the summed mass of the grains (and each id's species).
struct Census {
  std::int64_t count[2] = {0, 0};
  double mass[2] = {0.0, 0.0};
  std::map<std::int64_t, int> species_of;
};

Census census(const hd::ParticleStore& p) {
  Census c;
  for (std::size_t i = 0; i < p.n_owned; ++i) {
    const int k = p.species(i);
    ++c.count[k];
    c.mass[k] += p.mass(i);
    c.species_of[p.id[i]] = k;
  }
  return c;
}

}  // namespace

TEST(Species, TwoSpeciesSiloKeepsEachSpeciesCountAndMassThroughARunAndARestart) {
  const hd::SiloConfig c = parse(two_species_deck());
  ASSERT_EQ(c.species.size(), 2u);
  // Mass fractions 0.4 / 0.6 at densities 7520 / 2500: number fractions (0.4/7520) : (0.6/2500).
  const double p1 = (0.6 / 2500.0) / (0.4 / 7520.0 + 0.6 / 2500.0);
  EXPECT_NEAR(c.species[1].number_fraction, p1, 1e-14);
  EXPECT_NEAR(c.density, (1.0 - p1) * 7520.0 + p1 * 2500.0, 1e-9);
  ASSERT_EQ(c.wall_materials.size(), 2u);  // steel (the presets), rubber (the [[wall]])
  EXPECT_NE(hd::contact_summary(c).find("bead-glass t_c"), std::string::npos) << hd::contact_summary(c);

  const fs::path dir = fs::temp_directory_path() / ("hourglass_test_species_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string ckpt = (dir / "ck.h5").string();
  const double r = c.radius;
  const double mass_of[2] = {sphere_mass(7520.0, r), sphere_mass(2500.0, r)};
  Census start;
  std::int64_t discharged = 0;
  {
    hd::SiloSimulation sim(c, 2);
    sim.initialize();
    start = census(sim.engine().particles);
    EXPECT_EQ(start.count[1], std::llround(p1 * 600.0));
    EXPECT_EQ(start.count[0] + start.count[1], 600);
    for (int k = 0; k < 2; ++k)
      EXPECT_NEAR(start.mass[k], static_cast<double>(start.count[k]) * mass_of[k], 1e-12 * start.mass[k]);
    std::atomic<int> stop{0};
    hd::SiloSimulation::Hooks hooks;
    hooks.on_poll = [&](double) {
      if (sim.t_open() > 0 && sim.engine().time() > sim.t_open() + 0.02) stop = 1;
    };
    EXPECT_FALSE(sim.run(hooks, &stop));
    const Census mid = census(sim.engine().particles);
    for (int k = 0; k < 2; ++k) {
      EXPECT_EQ(mid.count[k], start.count[k]);
      EXPECT_NEAR(mid.mass[k], start.mass[k], 1e-12 * start.mass[k]);
    }
    EXPECT_EQ(mid.species_of, start.species_of);
    sim.write_checkpoint(ckpt);
  }
  {
    hd::SiloSimulation sim(c, 2);
    sim.restore_checkpoint(ckpt);
    EXPECT_EQ(census(sim.engine().particles).species_of, start.species_of);
    EXPECT_TRUE(sim.run({}));
    discharged = sim.discharged_count();
    const Census end = census(sim.engine().particles);
    for (int k = 0; k < 2; ++k) {
      EXPECT_EQ(end.count[k], start.count[k]);
      EXPECT_NEAR(end.mass[k], start.mass[k], 1e-12 * start.mass[k]);
    }
    EXPECT_EQ(end.species_of, start.species_of);
    // Snapshots say each grain's species.
    const hourglass::Snapshot snap = sim.engine().snapshot(false);
    ASSERT_EQ(snap.species.size(), snap.size());
    for (std::size_t n = 0; n < snap.size(); ++n) EXPECT_EQ(snap.species[n], start.species_of.at(snap.id[n]));
  }
  EXPECT_GT(discharged, 0);  // grains left and came back as themselves
  fs::remove_all(dir);
}

TEST(Species, DeckNamesAreCheckedAndUnknownOnesNamed) {
  // An unknown species, an unknown material in a pair, an unknown wall material: each named.
  std::string deck = two_species_deck();
  deck.replace(deck.find("[\"bead\", \"glass\"]"), 17, "[\"bead\", \"sand\"]");
  EXPECT_NE(config_error(deck).find("\"sand\""), std::string::npos) << config_error(deck);
  EXPECT_NE(config_error(two_species_deck("", "\n[[material_pair]]\nmaterials = [\"bead\", \"clay\"]\nfriction = 0.2\n"))
                .find("\"clay\""),
            std::string::npos);
  deck = two_species_deck();
  deck.replace(deck.find("material = \"rubber\""), 19, "material = \"cork\"");
  EXPECT_NE(config_error(deck).find("\"cork\""), std::string::npos) << config_error(deck);
  // Fractions: one per species, summing to 1, by number or by mass (not both).
  deck = two_species_deck();
  deck.replace(deck.find("[0.4, 0.6]"), 10, "[0.4, 0.5]");
  EXPECT_NE(config_error(deck).find("sum to"), std::string::npos) << config_error(deck);
  deck = two_species_deck();
  deck.replace(deck.find("[0.4, 0.6]"), 10, "[1.0]");
  EXPECT_NE(config_error(deck).find("species_mass_fractions"), std::string::npos) << config_error(deck);
  EXPECT_NE(config_error(two_species_deck("species_number_fractions = [0.5, 0.5]\n")).find("one of"),
            std::string::npos);
  // particle_material and species are two ways of saying the same thing.
  deck = two_species_deck();
  deck.replace(deck.find("wall_material"), 0, "particle_material = \"bead\"\n");
  EXPECT_NE(config_error(deck).find("not both"), std::string::npos) << config_error(deck);
  // By number: the fractions are taken as they are.
  deck = two_species_deck();
  deck.replace(deck.find("species_mass_fractions"), 22, "species_number_fractions");
  EXPECT_NEAR(parse(deck).species[0].number_fraction, 0.4, 1e-15);
}

TEST(Species, AssignmentGivesExactCountsAtRandomIds) {
  const std::vector<std::uint16_t> s = hd::assign_species({0.25, 0.5, 0.25}, 7, 1001);
  std::int64_t n[3] = {0, 0, 0};
  for (std::uint16_t k : s) ++n[k];
  EXPECT_EQ(n[0] + n[1] + n[2], 1001);
  for (int k = 0; k < 3; ++k) EXPECT_LE(std::fabs(static_cast<double>(n[k]) - 1001.0 * (k == 1 ? 0.5 : 0.25)), 1.0);
  // Not in blocks: species 1 among the first 100 ids near its fraction.
  std::int64_t first = 0;
  for (std::size_t i = 0; i < 100; ++i) first += s[i] == 1;
  EXPECT_GT(first, 30);
  EXPECT_LT(first, 70);
  EXPECT_EQ(s, hd::assign_species({0.25, 0.5, 0.25}, 7, 1001));
}
