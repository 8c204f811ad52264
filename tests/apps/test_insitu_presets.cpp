// Every run deck in examples/ with in-situ sampling ([cg], [acceleration]) is read whole, as
// `hourglass run` reads it: the sampling's keys, then the run's, then no key left unknown
// (tests/dem's Presets reads the same decks without their in-situ sections).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "hourglass/analysis/insitu.hpp"
#include "hourglass/dem/silo_config.hpp"
#include "hourglass/io/config.hpp"

namespace fs = std::filesystem;

TEST(InSituPresets, EveryRunDeckWithSamplingParses) {
  int decks = 0;
  for (const auto& entry : fs::directory_iterator(std::string(HOURGLASS_SOURCE_DIR) + "/examples")) {
    if (entry.path().extension() != ".toml") continue;
    std::ifstream in(entry.path());
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string text = ss.str();
    if (text.find("\n[run]") == std::string::npos) continue;
    if (text.find("\n[cg]") == std::string::npos && text.find("\n[acceleration]") == std::string::npos) continue;
    SCOPED_TRACE(entry.path().filename().string());
    const hourglass::ConfigFile file = hourglass::ConfigFile::parse(text, entry.path().string());
    EXPECT_NO_THROW({
      (void)hourglass::analysis::read_insitu_config(file);
      (void)hourglass::dem::parse_silo_config(file);
    });
    ++decks;
  }
  EXPECT_GE(decks, 1);  // examples/slab_full.toml
}
