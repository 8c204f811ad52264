// Lengths of a run deck in grain diameters ("12 d", docs/config_run.md): the same SiloConfig as the
// deck in metres.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>

#include "deck_text.hpp"
#include "hourglass/core/error.hpp"
#include "hourglass/dem/silo_config.hpp"
#include "hourglass/io/config.hpp"

namespace hd = hourglass::dem;

namespace {

std::string tiny_deck() { return example_deck_text("tiny.toml"); }

// `text` with the first line that starts with `key =` replaced by `key = value`.
std::string with(std::string text, const std::string& section, const std::string& key, const std::string& value) {
  const std::size_t s = text.find("[" + section + "]");
  const std::size_t a = text.find("\n" + key + " ", s) + 1;
  const std::size_t b = text.find('\n', a);
  return text.replace(a, b - a, key + " = " + value);
}

}  // namespace

// tiny.toml has r_p = 1/64 m, d = 1/32 m: every length below is the same double in both forms.
TEST(DeckLengths, LengthsInGrainDiametersGiveTheSameConfigAsMetres) {
  const std::string wall_m = "\n[[wall]]\ntype = \"cylinder\"\nradius = 0.125\nz_min = 1.25\nz_max = 1.375\n";
  const std::string wall_d = "\n[[wall]]\ntype = \"cylinder\"\nradius = \"4 d\"\nz_min = \"40d\"\nz_max = \"44 d\"\n";
  const std::string metres = tiny_deck() + wall_m;
  std::string diameters = tiny_deck();
  diameters = with(diameters, "silo", "radius", "\"12 d\"");
  diameters = with(diameters, "silo", "height", "\"44.8 d\"");
  diameters = with(diameters, "outlet", "radius", "\"3 d\"");
  diameters = with(diameters, "reinsert", "margin", "\"2 d\"");
  diameters = with(diameters, "reinsert", "band_gap", "\"2 d\"");
  diameters = with(diameters, "reinsert", "band_height", "\"4 d\"");
  diameters = with(diameters, "neighbor", "skin", "\"0.16 d\"");
  diameters += wall_d;
  ASSERT_NE(diameters, metres);
  const hd::SiloConfig a = hd::parse_silo_config(hourglass::ConfigFile::parse(metres, "m.toml"));
  const hd::SiloConfig b = hd::parse_silo_config(hourglass::ConfigFile::parse(diameters, "d.toml"));
  EXPECT_EQ(a.effective, b.effective);  // every key's value in effect, lengths in metres
  EXPECT_EQ(b.silo_radius, 0.375);
  EXPECT_EQ(b.outlet, 0.09375);
  EXPECT_EQ(b.height, 1.4);
  EXPECT_EQ(b.skin, 0.005);
  EXPECT_EQ(a.reinsert_margin, b.reinsert_margin);
  EXPECT_EQ(a.band_height, b.band_height);
  ASSERT_EQ(b.walls.size(), 1u);
  EXPECT_EQ(b.walls[0].wall.radius, 0.125);
  EXPECT_EQ(b.walls[0].wall.lo[2], 1.25);
  EXPECT_EQ(b.walls[0].wall.hi[2], 1.375);
  EXPECT_EQ(a.walls[0].name, b.walls[0].name);
  // A bad unit names the key.
  try {
    hd::parse_silo_config(hourglass::ConfigFile::parse(with(metres, "outlet", "radius", "\"3 r_p\""), "x.toml"));
    FAIL() << "\"3 r_p\" was read as a length";
  } catch (const hourglass::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("'outlet.radius'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("d = 2 r_p = 0.03125 m"), std::string::npos) << e.what();
  }
}
