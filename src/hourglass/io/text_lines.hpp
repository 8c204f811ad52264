#pragma once
// Internal to io/: line-by-line reading of text data files with the file name and line number
// kept for every message, and strict number parsing (a token is a number or an error).
#include <charconv>
#include <cmath>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "hourglass/core/error.hpp"

namespace hourglass::io_detail {

// Lines of a text file, plain or gzip-compressed (detected by its magic bytes, so a .gz name
// is not needed and a plain file named .gz still reads). Other compressions (bzip2, xz, zstd,
// zip) are refused with a message that names them. Implemented in text_lines.cpp (zlib).
class LineReader {
 public:
  explicit LineReader(std::string path);
  ~LineReader();
  LineReader(LineReader&&) noexcept;
  LineReader(const LineReader&) = delete;
  LineReader& operator=(const LineReader&) = delete;

  // Next line without its end-of-line characters; false at the end of the file.
  bool next(std::string& line);

  const std::string& path() const { return path_; }
  std::size_t line_number() const { return line_; }
  bool compressed() const { return compressed_; }

  // "<path>:<line>: <what>"
  [[noreturn]] void fail(const std::string& what) const { throw IoError(fmt::format("{}:{}: {}", path_, line_, what)); }
  [[noreturn]] void fail_at(std::size_t line, const std::string& what) const {
    throw IoError(fmt::format("{}:{}: {}", path_, line, what));
  }

 private:
  bool refill();  // false at the end of the data
  std::string path_;
  void* gz_ = nullptr;  // gzFile (reads plain files too, transparently)
  bool compressed_ = false;
  std::vector<char> buffer_;
  std::size_t begin_ = 0, end_ = 0;
  std::size_t line_ = 0;
};

inline std::string_view trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t");
  return s.substr(first, last - first + 1);
}

// Whitespace-separated tokens.
inline void split_whitespace(std::string_view line, std::vector<std::string_view>& out) {
  out.clear();
  std::size_t k = 0;
  while (k < line.size()) {
    while (k < line.size() && (line[k] == ' ' || line[k] == '\t')) ++k;
    const std::size_t start = k;
    while (k < line.size() && line[k] != ' ' && line[k] != '\t') ++k;
    if (k > start) out.push_back(line.substr(start, k - start));
  }
}

// Comma-separated fields, each trimmed of surrounding blanks.
inline void split_commas(std::string_view line, std::vector<std::string_view>& out) {
  out.clear();
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    out.push_back(trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
}

// A finite number, or false.
inline bool parse_double(std::string_view token, double& value) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  return ec == std::errc() && ptr == token.data() + token.size() && !token.empty() && std::isfinite(value);
}

// An integer, also written as an integral floating-point number ("33", "33.0", "3.3e1"), as
// LAMMPS prints ids that went through a double. Exact up to 2^53.
inline bool parse_integer(std::string_view token, std::int64_t& value) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (ec == std::errc() && ptr == token.data() + token.size() && !token.empty()) return true;
  double d = 0.0;
  if (!parse_double(token, d) || d != std::floor(d) || std::fabs(d) > 9007199254740992.0) return false;
  value = static_cast<std::int64_t>(d);
  return true;
}

}  // namespace hourglass::io_detail
