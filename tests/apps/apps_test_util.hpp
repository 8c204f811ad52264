#pragma once
// Small file helpers shared by the `hourglass` command tests.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace appstest {

inline std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline void write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

}  // namespace appstest
