// The slab's plates (the experiment's glass) with their own friction, contact.face_wall_mu: a bead
// sliding on a plate slows at face_wall_mu g, one sliding on the bottom at wall_mu g (Coulomb: while
// it slides, the friction is mu times the normal force m g; it rolls once its slip has gone, at
// t = 2 v0 / (7 mu g) for a solid sphere). The key is the slab's only.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "hourglass/core/error.hpp"
#include "hourglass/dem/engine.hpp"
#include "hourglass/dem/silo_config.hpp"
#include "hourglass/dem/silo_geometry.hpp"
#include "hourglass/io/config.hpp"

namespace hd = hourglass::dem;

namespace {

constexpr double kG = 9.81, kV0 = 0.3;

// The reduced slab's beads and contacts (examples/reduced_slab.toml), `extra` in [contact].
std::string slab_deck(const std::string& extra, const std::string& geometry = "slab") {
  const std::string silo = geometry == "slab"
                               ? "[silo]\ngeometry = \"slab\"\nhalf_width = 0.05\ngap = 0.0011\nheight = 0.15\n"
                                 "[outlet]\nhalf_width = 0.004\n"
                               : "[silo]\ngeometry = \"cylinder\"\nradius = 0.05\nheight = 0.15\n"
                                 "[outlet]\nradius = 0.004\n";
  return "[run]\ndt = 1.6e-5\ndischarge_time = 0.1\n[particles]\ncount = 100\nradius = 0.0005\n"
         "density = 7800.0\n[contact]\nkn = 339.7\nnu_n = 316.22776601683796\nmu = 0.5\nwall_mu = 0.6\n" +
         extra + silo;
}

hd::SiloConfig parse(const std::string& deck) {
  return hd::parse_silo_config(hourglass::ConfigFile::parse(deck, "slab.toml"));
}

// One bead at rest on the wall that `gravity` presses it on (at its static overlap), sliding along +x
// at kV0 without spin; returns the deceleration fitted over the middle of the sliding phase, for a
// friction `mu` expected there.
double sliding_deceleration(const hd::SiloConfig& c, const double gravity[3], const double centre[3], double mu) {
  hd::EngineSettings s;
  s.dt = c.dt;
  s.model = c.contact_model;
  s.particle = c.particle;
  s.wall = c.wall;
  s.skin = 0.2 * c.radius;
  for (int k = 0; k < 3; ++k) s.gravity[k] = gravity[k];
  // A box around the slab (the default +-1 m would hold ~1e9 cells of 1.1 mm).
  const double lo[3] = {-0.06, -0.01, -0.01}, hi[3] = {0.06, 0.01, 0.1};
  for (int k = 0; k < 3; ++k) { s.domain_lo[k] = lo[k]; s.domain_hi[k] = hi[k]; }
  hd::Engine e(s);
  e.walls = hd::silo_walls(c).walls;
  const double m = c.particle_mass();
  e.particles.add(0, centre[0], centre[1], centre[2], c.radius, m);
  e.particles.vx(0) = kV0;
  const double t_slide = 2.0 * kV0 / (7.0 * mu * kG);
  const auto steps = static_cast<std::int64_t>(t_slide / c.dt);
  std::vector<double> t, v;
  for (std::int64_t k = 0; k < steps; ++k) {
    e.run(1);
    if (k > steps / 5 && k < 4 * steps / 5) {
      t.push_back(e.time());
      v.push_back(e.particles.vx(0));
    }
  }
  double tm = 0, vm = 0;
  for (std::size_t k = 0; k < t.size(); ++k) { tm += t[k]; vm += v[k]; }
  tm /= static_cast<double>(t.size()); vm /= static_cast<double>(t.size());
  double stt = 0, stv = 0;
  for (std::size_t k = 0; k < t.size(); ++k) { stt += (t[k] - tm) * (t[k] - tm); stv += (t[k] - tm) * (v[k] - vm); }
  return -stv / stt;
}

// A bead on the plate y = -gap/2 (gravity along -y) and one on the bottom (gravity along -z).
void expect_decelerations(const hd::SiloConfig& c, double face_mu, double bottom_mu) {
  const double sink = c.particle_mass() * kG / c.particle.kn;
  const double on_plate[3] = {0.0, -0.5 * c.gap + c.radius - sink, 0.05};
  const double to_plate[3] = {0.0, -kG, 0.0};
  const double on_bottom[3] = {0.02, 0.0, c.radius - sink};
  const double to_bottom[3] = {0.0, 0.0, -kG};
  const double a_plate = sliding_deceleration(c, to_plate, on_plate, face_mu);
  const double a_bottom = sliding_deceleration(c, to_bottom, on_bottom, bottom_mu);
  EXPECT_NEAR(a_plate / kG, face_mu, 2e-3 * face_mu) << "on the plate";
  EXPECT_NEAR(a_bottom / kG, bottom_mu, 2e-3 * bottom_mu) << "on the bottom";
  std::printf("deceleration / g: plate %.5f (mu %.2f), bottom %.5f (mu %.2f)\n", a_plate / kG, face_mu,
              a_bottom / kG, bottom_mu);
}

}  // namespace

TEST(FaceWallFriction, PlatesCarryTheirOwnFrictionAndTheOtherWallsTheRuns) {
  const hd::SiloConfig c = parse(slab_deck("face_wall_mu = 0.2\n"));
  EXPECT_EQ(c.face_wall_mu, 0.2);
  const hd::WallSet w = hd::silo_walls(c);
  ASSERT_EQ(w.size(), 5u);
  EXPECT_LT(w.walls[0].mu, 0.0);  // bottom: contact.wall_mu
  EXPECT_EQ(w.walls[1].mu, 0.2);
  EXPECT_EQ(w.walls[2].mu, 0.2);
  EXPECT_LT(w.walls[3].mu, 0.0);
  EXPECT_LT(w.walls[4].mu, 0.0);
  const hd::SiloConfig plain = parse(slab_deck(""));
  for (const hd::Wall& wall : hd::silo_walls(plain).walls) EXPECT_LT(wall.mu, 0.0);
}

TEST(FaceWallFriction, ABeadSlidingOnAPlateSlowsAtFaceMuGAndOnTheBottomAtWallMuG) {
  expect_decelerations(parse(slab_deck("face_wall_mu = 0.2\n")), 0.2, 0.6);
  expect_decelerations(parse(slab_deck("face_wall_mu = 0.9\n")), 0.9, 0.6);
  // Without the key the plates are the other walls' material.
  expect_decelerations(parse(slab_deck("")), 0.6, 0.6);
}

TEST(FaceWallFriction, OnlyTheSlabHasPlatesAndTheRangeIsChecked) {
  EXPECT_THROW(parse(slab_deck("face_wall_mu = 0.2\n", "cylinder")), hourglass::ConfigError);
  EXPECT_THROW(parse(slab_deck("face_wall_mu = -0.1\n")), hourglass::ConfigError);
  EXPECT_THROW(parse(slab_deck("face_wall_mu = 11\n")), hourglass::ConfigError);
}
