#include "hourglass/io/config.hpp"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "hourglass/core/error.hpp"

namespace hourglass {

namespace {

std::string format_bound(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return fmt::format("{:g}", v);
}

// Canonical text of a value for the effective config: numbers with all their digits, so that
// "1e6" and "1000000" are the same value.
std::string canonical(double v) { return fmt::format("{}", v); }
std::string canonical(const std::string& v) {
  std::string out = "\"";
  for (char ch : v) {
    if (ch == '"' || ch == '\\') out += '\\';
    if (static_cast<unsigned char>(ch) < 0x20) out += fmt::format("\\u{:04x}", static_cast<unsigned>(ch));
    else out += ch;
  }
  return out + "\"";
}

const char* type_name(const toml::node* node) {
  switch (node->type()) {
    case toml::node_type::table: return "table";
    case toml::node_type::array: return "array";
    case toml::node_type::string: return "string";
    case toml::node_type::integer: return "integer";
    case toml::node_type::floating_point: return "number";
    case toml::node_type::boolean: return "boolean";
    default: return "date/time";
  }
}

}  // namespace

bool Range::contains(double v) const {
  if (std::isnan(v)) return false;
  if (min_exclusive ? !(v > min) : !(v >= min)) return false;
  if (max_exclusive ? !(v < max) : !(v <= max)) return false;
  return true;
}

std::string Range::describe() const {
  return fmt::format("{}{}, {}{}", min_exclusive ? "(" : "[", format_bound(min), format_bound(max),
                     max_exclusive || std::isinf(max) ? ")" : "]");
}

// ---- ConfigSection -------------------------------------------------------------------------

std::string ConfigSection::full_key(std::string_view key) const {
  return path_.empty() ? std::string(key) : path_ + "." + std::string(key);
}

std::string ConfigSection::where(std::string_view key) const {
  const toml::node* node = table_ ? table_->get(key) : nullptr;
  return fmt::format("{}: key '{}'{}", file_->name_, full_key(key),
                     node ? file_->describe_line(node->source().begin.line) : std::string{});
}

const toml::node* ConfigSection::lookup(std::string_view key) const {
  file_->mark_used(full_key(key));
  if (!table_) return nullptr;
  return table_->get(key);
}

bool ConfigSection::has(std::string_view key) const { return table_ && table_->get(key) != nullptr; }

double ConfigSection::number(std::string_view key, double fallback, Range range, std::string_view unit) const {
  const toml::node* node = lookup(key);
  if (!node) {
    file_->record(full_key(key), canonical(fallback));
    return fallback;
  }
  double value = 0.0;
  if (auto f = node->as_floating_point()) {
    value = f->get();
  } else if (auto i = node->as_integer()) {
    value = static_cast<double>(i->get());
  } else {
    throw ConfigError(fmt::format("{} must be a number [{}], got a {}", where(key), unit, type_name(node)));
  }
  // inf and nan are TOML numbers, but never a valid setting.
  if (!std::isfinite(value))
    throw ConfigError(fmt::format("{} = {} is not a finite number: allowed {} {}", where(key), value, range.describe(), unit));
  if (!range.contains(value)) {
    throw ConfigError(fmt::format("{} = {:g} is out of range: allowed {} {}", where(key), value,
                                  range.describe(), unit));
  }
  file_->record(full_key(key), canonical(value));
  return value;
}

double ConfigSection::required_number(std::string_view key, Range range, std::string_view unit) const {
  if (!has(key)) {
    file_->mark_used(full_key(key));
    throw ConfigError(fmt::format("{}: required key '{}' is missing (a number in {} {})", file_->name_,
                                  full_key(key), range.describe(), unit));
  }
  return number(key, 0.0, range, unit);
}

double ConfigSection::length(std::string_view key, double fallback, Range range) const {
  const toml::node* node = lookup(key);
  const auto* text = node ? node->as_string() : nullptr;
  if (!text) return number(key, fallback, range, "m");
  const std::string& t = text->get();
  const double d = file_->grain_diameter_;
  const std::string form =
      d > 0.0 ? fmt::format("metres as a number (e.g. 0.012) or grain diameters as \"<number> d\" (e.g. \"12 d\"; d = "
                            "2 r_p = {:g} m)", d)
              : std::string("metres as a number (lengths in grain diameters are not known here)");
  // "<number> d": the number, optional blanks, then d and nothing else.
  const char* begin = t.c_str();
  char* end = nullptr;
  const double n = std::strtod(begin, &end);
  std::string_view rest = end == begin ? std::string_view() : std::string_view(end);
  while (!rest.empty() && (rest.front() == ' ' || rest.front() == '\t')) rest.remove_prefix(1);
  if (d <= 0.0 || end == begin || rest != "d" || !std::isfinite(n) || std::isspace(static_cast<unsigned char>(t[0])))
    throw ConfigError(fmt::format("{} = \"{}\" is not a length: give {}", where(key), t, form));
  const double value = n * d;
  if (!range.contains(value))
    throw ConfigError(fmt::format("{} = \"{}\" (= {:g} m) is out of range: allowed {} m", where(key), t, value,
                                  range.describe()));
  file_->record(full_key(key), canonical(value));
  return value;
}

double ConfigSection::required_length(std::string_view key, Range range) const {
  if (!has(key)) {
    file_->mark_used(full_key(key));
    throw ConfigError(fmt::format("{}: required key '{}' is missing (a length in {} m{})", file_->name_, full_key(key),
                                  range.describe(), file_->grain_diameter_ > 0.0 ? ", or \"<number> d\"" : ""));
  }
  return length(key, 0.0, range);
}

std::int64_t ConfigSection::integer(std::string_view key, std::int64_t fallback, std::int64_t min,
                                    std::int64_t max) const {
  const toml::node* node = lookup(key);
  if (!node) {
    file_->record(full_key(key), std::to_string(fallback));
    return fallback;
  }
  auto i = node->as_integer();
  if (!i) throw ConfigError(fmt::format("{} must be an integer, got a {}", where(key), type_name(node)));
  const std::int64_t value = i->get();
  if (value < min || value > max) {
    throw ConfigError(fmt::format("{} = {} is out of range: allowed [{}, {}]", where(key), value, min, max));
  }
  file_->record(full_key(key), std::to_string(value));
  return value;
}

std::int64_t ConfigSection::required_integer(std::string_view key, std::int64_t min, std::int64_t max) const {
  if (!has(key)) {
    file_->mark_used(full_key(key));
    throw ConfigError(fmt::format("{}: required key '{}' is missing (an integer in [{}, {}])", file_->name_,
                                  full_key(key), min, max));
  }
  return integer(key, 0, min, max);
}

bool ConfigSection::boolean(std::string_view key, bool fallback) const {
  const toml::node* node = lookup(key);
  const bool value = [&] {
    if (!node) return fallback;
    auto b = node->as_boolean();
    if (!b) throw ConfigError(fmt::format("{} must be true or false, got a {}", where(key), type_name(node)));
    return b->get();
  }();
  file_->record(full_key(key), value ? "true" : "false");
  return value;
}

namespace {
std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& s : items) out += (out.empty() ? "'" : ", '") + s + "'";
  return out;
}
}  // namespace

std::string ConfigSection::string(std::string_view key, std::string_view fallback,
                                  const std::vector<std::string>& allowed) const {
  const toml::node* node = lookup(key);
  if (!node) {
    file_->record(full_key(key), canonical(std::string(fallback)));
    return std::string(fallback);
  }
  auto s = node->as_string();
  if (!s) throw ConfigError(fmt::format("{} must be a string, got a {}", where(key), type_name(node)));
  std::string value = s->get();
  if (!allowed.empty()) {
    bool ok = false;
    for (const auto& a : allowed) ok = ok || a == value;
    if (!ok) throw ConfigError(fmt::format("{} = '{}' is not one of {}", where(key), value, join(allowed)));
  }
  file_->record(full_key(key), canonical(value));
  return value;
}

std::string ConfigSection::required_string(std::string_view key, const std::vector<std::string>& allowed) const {
  if (!has(key)) {
    file_->mark_used(full_key(key));
    throw ConfigError(fmt::format("{}: required key '{}' is missing{}", file_->name_, full_key(key),
                                  allowed.empty() ? std::string{} : " (one of " + join(allowed) + ")"));
  }
  return string(key, "", allowed);
}

std::vector<double> ConfigSection::number_list(std::string_view key, const std::vector<double>& fallback,
                                               Range range, std::string_view unit) const {
  const toml::node* node = lookup(key);
  auto record_list = [&](const std::vector<double>& values) {
    std::string text = "[";
    for (std::size_t n = 0; n < values.size(); ++n) text += (n ? ", " : "") + canonical(values[n]);
    file_->record(full_key(key), text + "]");
  };
  if (!node) {
    record_list(fallback);
    return fallback;
  }
  auto arr = node->as_array();
  if (!arr) throw ConfigError(fmt::format("{} must be an array of numbers [{}]", where(key), unit));
  std::vector<double> out;
  for (std::size_t n = 0; n < arr->size(); ++n) {
    const toml::node& item = *arr->get(n);
    double v = 0.0;
    if (auto f = item.as_floating_point()) v = f->get();
    else if (auto i = item.as_integer()) v = static_cast<double>(i->get());
    else throw ConfigError(fmt::format("{} element {} must be a number [{}]", where(key), n, unit));
    if (!std::isfinite(v))
      throw ConfigError(fmt::format("{} element {} = {} is not a finite number [{}]", where(key), n, v, unit));
    if (!range.contains(v)) {
      throw ConfigError(fmt::format("{} element {} = {:g} is out of range: allowed {} {}", where(key), n, v,
                                    range.describe(), unit));
    }
    out.push_back(v);
  }
  record_list(out);
  return out;
}

std::vector<std::string> ConfigSection::string_list(std::string_view key,
                                                    const std::vector<std::string>& fallback) const {
  const toml::node* node = lookup(key);
  auto record_list = [&](const std::vector<std::string>& values) {
    std::string text = "[";
    for (std::size_t n = 0; n < values.size(); ++n) text += (n ? ", " : "") + canonical(values[n]);
    file_->record(full_key(key), text + "]");
  };
  if (!node) {
    record_list(fallback);
    return fallback;
  }
  auto arr = node->as_array();
  if (!arr) throw ConfigError(fmt::format("{} must be an array of strings", where(key)));
  std::vector<std::string> out;
  for (std::size_t n = 0; n < arr->size(); ++n) {
    auto s = arr->get(n)->as_string();
    if (!s) throw ConfigError(fmt::format("{} element {} must be a string", where(key), n));
    out.push_back(s->get());
  }
  record_list(out);
  return out;
}

ConfigSection ConfigSection::section(std::string_view key) const {
  const toml::node* node = lookup(key);
  if (!node) return ConfigSection(file_, nullptr, full_key(key));
  auto t = node->as_table();
  if (!t) throw ConfigError(fmt::format("{} must be a table ([{}]), got a {}", where(key), full_key(key),
                                        type_name(node)));
  return ConfigSection(file_, t, full_key(key));
}

std::vector<ConfigSection> ConfigSection::section_list(std::string_view key) const {
  const toml::node* node = lookup(key);
  std::vector<ConfigSection> out;
  if (!node) return out;
  auto arr = node->as_array();
  if (!arr) throw ConfigError(fmt::format("{} must be an array of tables ([[{}]])", where(key), full_key(key)));
  for (std::size_t n = 0; n < arr->size(); ++n) {
    auto t = arr->get(n)->as_table();
    if (!t) throw ConfigError(fmt::format("{} element {} must be a table", where(key), n));
    const std::string p = fmt::format("{}[{}]", full_key(key), n);
    file_->mark_used(p);
    out.push_back(ConfigSection(file_, t, p));
  }
  return out;
}

// ---- ConfigFile ----------------------------------------------------------------------------

ConfigFile::ConfigFile() : table_(std::make_unique<toml::table>()) {}
ConfigFile::ConfigFile(ConfigFile&&) noexcept = default;
ConfigFile& ConfigFile::operator=(ConfigFile&&) noexcept = default;
ConfigFile::~ConfigFile() = default;

ConfigFile ConfigFile::parse(std::string_view text, const std::string& name, std::vector<std::string> line_labels) {
  ConfigFile file;
  file.name_ = name;
  file.text_ = std::string(text);
  file.line_labels_ = std::move(line_labels);
  try {
    *file.table_ = toml::parse(file.text_, name);
  } catch (const toml::parse_error& e) {
    const auto line = e.source().begin.line;
    if (line >= 1 && line <= file.line_labels_.size())
      throw ConfigError(fmt::format("{}: TOML syntax error{}: {}", name, file.describe_line(line), e.description()));
    throw ConfigError(fmt::format("{}:{}:{}: TOML syntax error: {}", name, line, e.source().begin.column,
                                  e.description()));
  }
  return file;
}

std::string ConfigFile::describe_line(std::uint32_t line) const {
  if (line == 0) return {};
  if (line <= line_labels_.size()) return line_labels_[line - 1].empty() ? std::string{} : " (" + line_labels_[line - 1] + ")";
  return fmt::format(" (line {})", line);
}

ConfigFile ConfigFile::load(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw IoError(fmt::format("config file '{}' is a directory, not a TOML file", path));
  std::ifstream in(path);
  if (!in) throw IoError(fmt::format("cannot open config file '{}'", path));
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse(ss.str(), path);
}

ConfigSection ConfigFile::root() const { return ConfigSection(this, table_.get(), ""); }

void ConfigFile::mark_used(const std::string& full_key) const { used_.insert(full_key); }

namespace {
void find_unknown(const toml::table& table, const std::string& prefix, const std::set<std::string>& used,
                  const ConfigFile& file) {
  for (auto&& [k, v] : table) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (!used.count(key)) {
      throw ConfigError(fmt::format("{}: unknown key '{}'{}", file.name(), key, file.describe_line(v.source().begin.line)));
    }
    if (auto t = v.as_table()) {
      find_unknown(*t, key, used, file);
    } else if (auto a = v.as_array(); a && used.count(key + "[0]")) {
      for (std::size_t n = 0; n < a->size(); ++n) {
        if (auto at = a->get(n)->as_table()) find_unknown(*at, fmt::format("{}[{}]", key, n), used, file);
      }
    }
  }
}
}  // namespace

void ConfigFile::reject_unknown_keys() const { find_unknown(*table_, "", used_, *this); }

namespace {
std::string canonical(const toml::node& v) {
  if (auto i = v.as_integer()) return fmt::format("{}", i->get());
  if (auto d = v.as_floating_point()) {
    const double x = d->get();
    if (std::isfinite(x) && x == std::floor(x) && std::abs(x) < 9007199254740992.0)
      return fmt::format("{}", static_cast<long long>(x));
    return fmt::format("{}", x);  // the shortest text that reads back as x
  }
  if (auto b = v.as_boolean()) return b->get() ? "true" : "false";
  if (auto s = v.as_string()) return "\"" + s->get() + "\"";
  if (auto a = v.as_array()) {
    std::string out = "[";
    for (std::size_t n = 0; n < a->size(); ++n) out += (n ? ", " : "") + canonical(*a->get(n));
    return out + "]";
  }
  std::ostringstream ss;  // dates and times: as TOML writes them
  v.visit([&](auto&& x) { ss << x; });
  return ss.str();
}

void collect(const toml::table& table, const std::string& prefix, std::map<std::string, std::string>& out) {
  for (auto&& [k, v] : table) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (auto t = v.as_table()) {
      collect(*t, key, out);
      continue;
    }
    auto a = v.as_array();
    if (a && !a->empty() && a->is_array_of_tables()) {
      for (std::size_t n = 0; n < a->size(); ++n) collect(*a->get(n)->as_table(), fmt::format("{}[{}]", key, n), out);
      continue;
    }
    out[key] = canonical(v);
  }
}
}  // namespace

std::map<std::string, std::string> ConfigFile::values() const {
  std::map<std::string, std::string> out;
  collect(*table_, "", out);
  return out;
}

}  // namespace hourglass
