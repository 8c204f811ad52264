#pragma once
// Validated access to TOML configuration files. Every read names the key, its unit and its
// allowed range; anything the program never asked for is reported as an unknown key, so a typo
// cannot silently fall back to a default.
#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

namespace toml {
inline namespace v3 {
class table;
class node;
}  // namespace v3
}  // namespace toml

namespace hourglass {

struct Range {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_exclusive = false;
  bool max_exclusive = false;

  static Range positive() { return {0.0, std::numeric_limits<double>::infinity(), true, false}; }
  static Range non_negative() { return {0.0, std::numeric_limits<double>::infinity(), false, false}; }
  static Range closed(double lo, double hi) { return {lo, hi, false, false}; }
  static Range any() { return {}; }
  bool contains(double v) const;
  std::string describe() const;
};

class ConfigFile;

// One table of a configuration file (the root or a [section]).
class ConfigSection {
 public:
  // A number (integers are accepted too). Absent -> default; present -> checked against range.
  double number(std::string_view key, double fallback, Range range, std::string_view unit) const;
  double required_number(std::string_view key, Range range, std::string_view unit) const;
  // A length [m]: a number in metres, or, once the file knows the grain diameter
  // (ConfigFile::set_grain_diameter), a string "<number> d" in grain diameters ("12 d", "1.5d").
  // The value in effect is recorded in metres; the range applies to metres.
  double length(std::string_view key, double fallback, Range range) const;
  double required_length(std::string_view key, Range range) const;
  std::int64_t integer(std::string_view key, std::int64_t fallback, std::int64_t min, std::int64_t max) const;
  std::int64_t required_integer(std::string_view key, std::int64_t min, std::int64_t max) const;
  bool boolean(std::string_view key, bool fallback) const;
  // A string; when `allowed` is not empty the value must be one of them.
  std::string string(std::string_view key, std::string_view fallback,
                     const std::vector<std::string>& allowed = {}) const;
  std::string required_string(std::string_view key, const std::vector<std::string>& allowed = {}) const;
  // An array of numbers, each checked against range. Absent -> fallback.
  std::vector<double> number_list(std::string_view key, const std::vector<double>& fallback, Range range,
                                  std::string_view unit) const;
  std::vector<std::string> string_list(std::string_view key, const std::vector<std::string>& fallback) const;
  // A sub-table; absent -> an empty section (all reads then give defaults).
  ConfigSection section(std::string_view key) const;
  // An array of tables ([[key]]), e.g. a list of walls.
  std::vector<ConfigSection> section_list(std::string_view key) const;
  bool has(std::string_view key) const;
  // Dotted path of this section, e.g. "contact"; empty for the root.
  const std::string& path() const { return path_; }
  // "file.toml: key 'a.b'" for messages about a key of this section.
  std::string where(std::string_view key) const;

 private:
  friend class ConfigFile;
  ConfigSection(const ConfigFile* file, const toml::table* table, std::string path)
      : file_(file), table_(table), path_(std::move(path)) {}
  const toml::node* lookup(std::string_view key) const;
  std::string full_key(std::string_view key) const;

  const ConfigFile* file_ = nullptr;
  const toml::table* table_ = nullptr;  // null for an absent section
  std::string path_;
};

class ConfigFile {
 public:
  // Parses a file; throws ConfigError (syntax, with line) or IoError (missing/unreadable, a
  // directory).
  static ConfigFile load(const std::string& path);
  // `line_labels`: where each line of `text` came from, for messages: line_labels[n - 1] replaces
  // "line n" (e.g. "line 12" of the user's file, or "--set outlet.radius=0"). Empty: lines as is.
  static ConfigFile parse(std::string_view text, const std::string& name, std::vector<std::string> line_labels = {});
  ConfigFile(ConfigFile&&) noexcept;
  ConfigFile& operator=(ConfigFile&&) noexcept;
  ~ConfigFile();

  ConfigSection root() const;
  // Throws ConfigError naming the first key that no read asked for.
  void reject_unknown_keys() const;
  const std::string& name() const { return name_; }
  // The file's text, kept so outputs can embed the exact input deck.
  const std::string& text() const { return text_; }
  // Every value as dotted key -> canonical text, for comparing two decks: numbers as the shortest
  // text that reads back exactly (9.81 and 9.810 agree, so do 2 and 2.0), strings quoted, arrays in
  // brackets, elements of arrays of tables as key[n].sub.
  std::map<std::string, std::string> values() const;
  // Every key read so far with the value in effect (the default where absent), in a canonical
  // form ("1.0" and "1" read as numbers give the same): the run's effective config.
  const std::map<std::string, std::string>& effective() const { return effective_; }
  // d [m] of the lengths given in grain diameters ("12 d"); until set, such a length is an error.
  void set_grain_diameter(double d) const { grain_diameter_ = d; }
  // " (line 12)", or the label of that line (see parse); empty for line 0 (no source).
  std::string describe_line(std::uint32_t line) const;

 private:
  friend class ConfigSection;
  ConfigFile();
  void mark_used(const std::string& full_key) const;
  void record(const std::string& full_key, std::string value) const { effective_[full_key] = std::move(value); }
  std::string name_;
  std::string text_;
  std::unique_ptr<toml::table> table_;
  mutable std::set<std::string> used_;
  mutable std::map<std::string, std::string> effective_;
  std::vector<std::string> line_labels_;
  mutable double grain_diameter_ = 0.0;  // 0: not known
};

}  // namespace hourglass
