// The text of a deck in examples/, for tests that edit it before parsing.
#pragma once

#include <fstream>
#include <sstream>
#include <string>

inline std::string example_deck_text(const std::string& name) {
  std::ifstream in(std::string(HOURGLASS_SOURCE_DIR) + "/examples/" + name);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
