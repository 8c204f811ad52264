// Issue 22: the physical-sanity watchdog on hand-made bad states, and the run identity that a
// checkpoint carries (what `hourglass run --resume` checks).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>
#include <string>

#include "hourglass/core/error.hpp"
#include "hourglass/dem/run_directory.hpp"
#include "hourglass/dem/run_identity.hpp"
#include "hourglass/dem/simulation.hpp"
#include "hourglass/dem/watchdog.hpp"
#include "hourglass/io/config.hpp"

namespace hd = hourglass::dem;
namespace fs = std::filesystem;

namespace {

// examples/tiny.toml with 300 grains and `extra` appended ([watchdog] keys).
hd::SiloConfig small(const std::string& extra = "") {
  std::ifstream in(std::string(HOURGLASS_SOURCE_DIR) + "/examples/tiny.toml");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string deck = ss.str();
  deck.replace(deck.find("count = 8800"), 12, "count = 300");
  return hd::parse_silo_config(hourglass::ConfigFile::parse(deck + extra, "tiny.toml"));
}

std::string watchdog_message(hd::SiloSimulation& sim) {
  try {
    sim.check_sanity();
  } catch (const hd::WatchdogError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Watchdog, AFreshGasPassesAndEachBadStateIsNamed) {
  const hd::SiloConfig config = small();
  const double r = config.radius;
  auto fresh = [&] {
    auto sim = std::make_unique<hd::SiloSimulation>(config, 1);
    sim->initialize();
    sim->engine().run(2);  // builds the neighbour list
    return sim;
  };
  {
    auto sim = fresh();
    EXPECT_EQ(watchdog_message(*sim), "");
  }
  struct Case {
    const char* what;
    std::function<void(hd::SiloSimulation&)> spoil;
    const char* expected;
  };
  const Case cases[] = {
      {"thrown above the top", [&](hd::SiloSimulation& s) { s.engine().particles.z(5) = config.height + 0.2; }, "left the silo"},
      {"through the side wall", [&](hd::SiloSimulation& s) { s.engine().particles.x(7) = config.silo_radius + 3 * r; }, "left the silo"},
      {"non-finite velocity", [](hd::SiloSimulation& s) { s.engine().particles.vz(3) = std::nan(""); }, "non-finite"},
      {"infinite position", [](hd::SiloSimulation& s) { s.engine().particles.x(3) = INFINITY; }, "non-finite"},
      {"below the closed bottom", [&](hd::SiloSimulation& s) { s.engine().particles.z(9) = -0.5 * r; }, "closed bottom"},
      {"kinetic energy", [](hd::SiloSimulation& s) { s.engine().particles.vx(11) = 1e4; }, "kinetic energy"},
  };
  for (const auto& c : cases) {
    auto sim = fresh();
    c.spoil(*sim);
    const std::string msg = watchdog_message(*sim);
    EXPECT_NE(msg.find(c.expected), std::string::npos) << c.what << ": " << msg;
    EXPECT_NE(msg.find("watchdog stopped the run at t = "), std::string::npos) << c.what << ": " << msg;
  }
  // An overlap: the lowest grain (a wall candidate of the bottom) pushed 0.3 d into the plate.
  {
    hd::SiloSimulation strict(small("\n[watchdog]\nmax_overlap = 0.2\n"), 1);
    strict.initialize();
    strict.engine().run(2);
    EXPECT_EQ(watchdog_message(strict), "");
    auto sim = &strict;
    auto& p = sim->engine().particles;
    std::size_t low = 0;
    for (std::size_t i = 0; i < p.n_owned; ++i)
      if (p.z(i) < p.z(low)) low = i;
    ASSERT_LT(p.z(low), r + config.skin);
    p.z(low) = 0.4 * r;
    const std::string msg = watchdog_message(*sim);
    EXPECT_NE(msg.find("overlap by 0.3 d, more than watchdog.max_overlap = 0.2 d"), std::string::npos) << msg;
  }
}

TEST(Watchdog, DisabledItStillRefusesNonFiniteStates) {
  const hd::SiloConfig config = small("\n[watchdog]\nenabled = false\n");
  hd::SiloSimulation sim(config, 1);
  sim.initialize();
  sim.engine().particles.z(5) = config.height + 1.0;
  EXPECT_EQ(watchdog_message(sim), "");
  sim.engine().run(1);
  sim.engine().particles.vy(2) = INFINITY;
  EXPECT_NE(watchdog_message(sim).find("non-finite"), std::string::npos);
}

TEST(Watchdog, KeysAreValidated) {
  EXPECT_THROW(small("\n[watchdog]\nmax_overlap = 0\n"), hourglass::ConfigError);
  EXPECT_THROW(small("\n[watchdog]\nenergy_factor = -1\n"), hourglass::ConfigError);
  EXPECT_THROW(small("\n[watchdog]\nbox_margin = inf\n"), hourglass::ConfigError);
  EXPECT_DOUBLE_EQ(small().watchdog_box_margin, 2 * small().radius);
}

TEST(RunIdentity, CheckpointCarriesItAndResumeComparesConfigs) {
  const fs::path dir = fs::temp_directory_path() / ("hourglass_identity_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string ckpt = (dir / "ck.h5").string();
  const hd::SiloConfig config = small();
  {
    hd::SiloSimulation sim(config, 1);
    sim.initialize();
    sim.engine().run(2);
    sim.identity().run_id = hd::new_run_id();
    sim.identity().config = config.effective;
    sim.identity().changes = {{12, "run.discharge_time", "0.5", "1"}};
    sim.identity().wall_time = 3.5;
    sim.write_checkpoint(ckpt);
    hd::SiloSimulation back(config, 1);
    back.restore_checkpoint(ckpt);
    EXPECT_FALSE(back.identity().legacy);
    EXPECT_EQ(back.identity().run_id, sim.identity().run_id);
    EXPECT_EQ(back.identity().config, config.effective);
    ASSERT_EQ(back.identity().changes.size(), 1u);
    EXPECT_EQ(back.identity().changes[0].after, "1");
    EXPECT_EQ(back.identity().wall_time, 3.5);
  }
  EXPECT_TRUE(hd::is_run_id(hd::new_run_id()));
  EXPECT_NE(hd::new_run_id(), hd::new_run_id());
  EXPECT_EQ(hd::config_from_text(hd::config_to_text(config.effective)), config.effective);
  EXPECT_EQ(hd::config_hash(config.effective), hd::config_hash(small().effective));
  EXPECT_EQ(config.effective.count("initial.state"), 0u);  // how a run starts is not what it is

  auto message = [&](const hd::EffectiveConfig& now, const std::vector<std::string>& allowed) {
    try {
      (void)hd::check_resume_config(config.effective, now, allowed, 7, ckpt);
    } catch (const hourglass::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  hd::EffectiveConfig outlet = config.effective, longer = config.effective;
  outlet["outlet.radius"] = "0.1";
  longer["run.discharge_time"] = "2";
  EXPECT_NE(message(outlet, {}).find("outlet.radius (checkpoint 0.09375, now 0.1)"), std::string::npos);
  EXPECT_NE(message(outlet, {}).find("cannot change within a run"), std::string::npos);
  EXPECT_NE(message(longer, {}).find("--allow-changed run.discharge_time"), std::string::npos);
  EXPECT_NE(message(longer, {"outlet.radius"}).find("--allow-changed outlet.radius: this key cannot change"),
            std::string::npos);
  EXPECT_EQ(message(longer, {"run.discharge_time"}), "");
  const auto accepted = hd::check_resume_config(config.effective, longer, {"run.discharge_time"}, 7, ckpt);
  ASSERT_EQ(accepted.size(), 1u);
  EXPECT_EQ(accepted[0].step, 7);
  EXPECT_EQ(accepted[0].before, "0.5");
  EXPECT_EQ(accepted[0].after, "2");
  EXPECT_EQ(hd::changes_from_text(hd::changes_to_text(accepted))[0].key, "run.discharge_time");
  fs::remove_all(dir);
}

TEST(RunDirectoryJson, NonFiniteNumbersAreNull) {
  EXPECT_EQ(hd::json_number(std::numeric_limits<double>::infinity()), "null");
  EXPECT_EQ(hd::json_number(std::nan("")), "null");
  EXPECT_EQ(hd::json_number(0.1), "0.1");
  EXPECT_EQ(hd::json_string("a\"b\\c\nd"), "\"a\\\"b\\\\c\\nd\"");
}
