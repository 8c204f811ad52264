#pragma once
// Shared by the fuzz targets. The readers take paths, so each input is written to a file in a
// scratch directory of this process (in memory where /dev/shm exists), removed at exit.
#include <unistd.h>

#include <cstddef>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

#include "hourglass/core/snapshot.hpp"

namespace fuzz {

class ScratchDir {
 public:
  ScratchDir() {
    const char* shm = "/dev/shm";
    const char* tmp = std::getenv("TMPDIR");
    const std::filesystem::path base = std::filesystem::is_directory(shm) ? shm : tmp != nullptr ? tmp : "/tmp";
    path_ = base / ("hourglass_fuzz_" + std::to_string(static_cast<long>(getpid())));
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

inline const ScratchDir& scratch() {
  static const ScratchDir dir;
  return dir;
}

// Writes `bytes` to the scratch file `name` (replacing it) and returns its path.
inline std::string write_input(const std::string& name, std::string_view bytes) {
  const std::string path = scratch().file(name);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) std::abort();  // the harness itself failed: not a finding about the reader
  return path;
}

inline std::string_view as_text(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

// An expected rejection of the input; printed when HOURGLASS_FUZZ_VERBOSE is set (to see what
// a replayed input does), since printing every one would slow the fuzzing down.
inline void rejected(const std::exception& e) {
  static const bool verbose = std::getenv("HOURGLASS_FUZZ_VERBOSE") != nullptr;
  if (verbose) std::fprintf(stderr, "rejected: %s\n", e.what());
}

// The text readers promise finite numbers (a token that is not one is an error): a NaN or an
// infinity in what they return is a silent wrong result, reported here as a crash.
inline void require_finite(const hourglass::Snapshot& s) {
  auto check = [](const std::vector<double>& v, const char* what) {
    for (double x : v)
      if (!std::isfinite(x)) {
        std::fprintf(stderr, "fuzz: the reader returned a non-finite %s\n", what);
        std::abort();
      }
  };
  check(s.position, "position");
  check(s.velocity, "velocity");
  check(s.angular_velocity, "angular velocity");
  check(s.radius, "radius");
  check(s.mass, "mass");
  check(s.pair_contacts.force, "pair force");
  check(s.pair_contacts.branch, "branch vector");
  check(s.wall_contacts.force, "wall force");
  check(s.wall_contacts.point, "wall contact point");
  if (!std::isfinite(s.time)) {
    std::fprintf(stderr, "fuzz: the reader returned a non-finite time\n");
    std::abort();
  }
}

// Several files in one input: the parts are separated by lines that hold only "%%". At most
// `max_parts` parts; the separator lines belong to no part.
inline std::vector<std::string_view> split_parts(std::string_view text, std::size_t max_parts) {
  std::vector<std::string_view> parts;
  std::size_t start = 0;  // of the current part
  std::size_t line = 0;   // start of the line looked at
  while (parts.size() + 1 < max_parts) {
    const std::size_t end = text.find('\n', line);
    if (end == std::string_view::npos) break;
    if (text.substr(line, end - line) == "%%") {
      parts.push_back(text.substr(start, line - start));
      start = end + 1;
    }
    line = end + 1;
  }
  parts.push_back(text.substr(start));
  return parts;
}

}  // namespace fuzz
