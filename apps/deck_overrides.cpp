#include "deck_overrides.hpp"

#include <cctype>
#include <sstream>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "hourglass/core/error.hpp"
#include "hourglass/io/config.hpp"

namespace hourglass::cli {

namespace {

struct Line {
  std::string text, label;
};

std::string trim(const std::string& t) {
  const auto a = t.find_first_not_of(" \t");
  if (a == std::string::npos) return std::string();
  const auto b = t.find_last_not_of(" \t\r");
  return t.substr(a, b - a + 1);
}

// The name of a [table] header line, or nullopt for any other line.
bool header_of(const std::string& line, std::string& name) {
  const std::string t = trim(line);
  if (t.size() < 3 || t[0] != '[' || t[1] == '[') return false;
  const auto close = t.find(']');
  if (close == std::string::npos) return false;
  name = trim(t.substr(1, close - 1));
  return true;
}

// Applies `key=value`: the key's line in its [section] is replaced, or the key is added to the
// section (the section is added if absent). The value is taken as a TOML value when it parses
// as one (number, boolean, "string", array), otherwise as a bare string.
void apply_override(std::vector<Line>& lines, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ConfigError(fmt::format("--set '{}': expected key=value, e.g. --set outlet.radius=0.125", assignment));
  const std::string key = assignment.substr(0, eq);
  std::string value = assignment.substr(eq + 1);
  try {
    (void)toml::parse("v = " + value);
  } catch (const toml::parse_error&) {
    std::string quoted = "\"";
    for (char ch : value) {
      if (ch == '"' || ch == '\\') quoted += '\\';
      quoted += ch;
    }
    value = quoted + "\"";
  }
  for (char ch : key)
    if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-' || ch == '.'))
      throw ConfigError(fmt::format("--set '{}': key '{}' may hold only letters, digits, '_', '-' and '.'", assignment, key));
  const auto dot = key.rfind('.');
  const std::string section = dot == std::string::npos ? std::string() : key.substr(0, dot);
  const std::string leaf = dot == std::string::npos ? key : key.substr(dot + 1);
  if (leaf.empty() || (dot != std::string::npos && section.empty()))
    throw ConfigError(fmt::format("--set '{}': empty component in key '{}'", assignment, key));

  const std::string label = "--set " + assignment;
  std::string current;  // root keys come before the first header
  std::size_t insert_at = 0;
  bool in_section = section.empty();
  for (std::size_t n = 0; n <= lines.size(); ++n) {
    std::string name;
    const bool at_end = n == lines.size();
    if (at_end || header_of(lines[n].text, name)) {
      if (in_section) {
        // End of the target section without finding the key: add it here.
        lines.insert(lines.begin() + static_cast<std::ptrdiff_t>(insert_at), Line{leaf + " = " + value, label});
        return;
      }
      if (at_end) break;
      current = name;
      if (current == section) { in_section = true; insert_at = n + 1; }
      continue;
    }
    if (!in_section) continue;
    const std::string t = trim(lines[n].text);
    if (!t.empty() && t[0] != '#') insert_at = n + 1;
    const auto e = t.find('=');
    if (e != std::string::npos && trim(t.substr(0, e)) == leaf) {
      lines[n] = Line{leaf + " = " + value + "  # --set", label};
      return;
    }
  }
  lines.push_back(Line{"", label});
  lines.push_back(Line{"[" + section + "]", label});
  lines.push_back(Line{leaf + " = " + value, label});
}

// The line-based placement cannot see TOML that hides a header inside a value (a "[section]" line
// in a multi-line string, say); the parsed deck must then hold the override's value under its key,
// or the --set is refused rather than left to set something else.
void check_landed(const std::string& text, const std::string& assignment) {
  const auto eq = assignment.find('=');
  const std::string key = assignment.substr(0, eq), value = assignment.substr(eq + 1);
  std::ostringstream want, got;
  try {
    want << toml::parse("v = " + value)["v"];
  } catch (const toml::parse_error&) {
    want << toml::table{{"v", value}}["v"];
  }
  try {
    got << toml::parse(text).at_path(key);
  } catch (const toml::parse_error&) {
    return;  // reported by the deck's own parse
  }
  if (want.str() != got.str())
    throw ConfigError(fmt::format("--set '{}': the deck's layout hides where '{}' goes (it reads back as '{}'); set it "
                                  "in the file instead",
                                  assignment, key, got.str()));
}

Deck join(const std::vector<Line>& lines) {
  Deck deck;
  for (const auto& l : lines) {
    deck.text += l.text + "\n";
    deck.line_labels.push_back(l.label);
  }
  return deck;
}

}  // namespace

Deck deck_with_overrides(const std::string& path, const std::vector<std::string>& overrides) {
  const ConfigFile original = ConfigFile::load(path);  // syntax errors are reported against the file
  if (overrides.empty()) return Deck{original.text(), {}};
  std::vector<Line> lines;
  {
    std::istringstream in(original.text());
    std::string text;
    while (std::getline(in, text)) lines.push_back(Line{text, fmt::format("line {}", lines.size() + 1)});
  }
  std::string header = "# hourglass run: " + path + " with overrides";
  for (const auto& o : overrides) header += " --set " + o;
  lines.insert(lines.begin(), Line{header, ""});
  for (const auto& o : overrides) {
    apply_override(lines, o);
    const Deck deck = join(lines);
    try {
      (void)ConfigFile::parse(deck.text, path, deck.line_labels);
    } catch (const ConfigError& e) {
      throw ConfigError(fmt::format("--set '{}' makes the deck invalid: {}", o, e.what()));
    }
    check_landed(deck.text, o);
  }
  return join(lines);
}

}  // namespace hourglass::cli
