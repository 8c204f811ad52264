#include "deck_overrides.hpp"

#include <algorithm>
#include <cctype>
#include <filesystem>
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

namespace {

namespace fs = std::filesystem;

std::string toml_string(const std::string& v) {
  std::string out = "\"";
  for (char ch : v) {
    if (ch == '"' || ch == '\\') out += '\\';
    out += ch;
  }
  return out + "\"";
}

// The text of a --set value: a TOML string's contents, or the bare text.
std::string override_value(const std::string& value) {
  try {
    const toml::table t = toml::parse("v = " + value);
    if (auto s = t["v"].value<std::string>()) return *s;
  } catch (const toml::parse_error&) {
  }
  return value;
}

}  // namespace

std::string recorded_deck(const Deck& deck, const std::string& path, const std::vector<std::string>& overrides,
                          const std::string& out_dir) {
  const fs::path out = fs::absolute(out_dir).lexically_normal();
  auto relative = [&](const fs::path& p) {
    const fs::path r = fs::absolute(p).lexically_normal().lexically_relative(out);
    return r.empty() ? p.generic_string() : r.generic_string();
  };
  std::vector<std::string> lines;
  {
    std::istringstream in(deck.text);
    std::string text;
    while (std::getline(in, text)) lines.push_back(text);
  }
  // A string value, replaced where the parser saw it (one line: TOML strings of paths have no newline).
  struct Edit {
    std::size_t line, begin, end;
    std::string text;
  };
  std::vector<Edit> edits;
  auto replace = [&](const toml::node& node, const std::string& value) {
    const auto& src = node.source();
    if (src.begin.line != src.end.line || src.begin.line == 0 || src.begin.line > lines.size()) return;
    edits.push_back({src.begin.line - 1, src.begin.column - 1, src.end.column - 1, toml_string(value)});
  };
  const toml::table table = toml::parse(deck.text);
  if (const toml::node* state = table.at_path("initial.state").node())
    if (auto s = state->value<std::string>(); s && !s->empty()) replace(*state, relative(*s));
  const fs::path deck_dir = fs::absolute(path).parent_path();
  if (const toml::array* walls = table["wall"].as_array())
    for (const toml::node& w : *walls)
      if (const toml::table* t = w.as_table())
        if (const toml::node* file = t->get("file"))
          if (auto s = file->value<std::string>(); s && !s->empty())
            replace(*file, relative(fs::path(*s).is_absolute() ? fs::path(*s) : deck_dir / *s));
  // Right to left, so that the columns of earlier edits on a line stay valid.
  std::sort(edits.begin(), edits.end(), [](const Edit& a, const Edit& b) {
    return a.line != b.line ? a.line < b.line : a.begin > b.begin;
  });
  if (edits.empty() && overrides.empty()) return deck.text;
  for (const Edit& e : edits) {
    std::string& l = lines[e.line];
    // Columns count characters: a line with other than ASCII before the value is left as it is.
    const bool quoted = e.end <= l.size() && e.begin + 2 <= e.end && (l[e.begin] == '"' || l[e.begin] == '\'') &&
                        l[e.end - 1] == l[e.begin];
    if (quoted) l.replace(e.begin, e.end - e.begin, e.text);
  }
  if (!overrides.empty() && !lines.empty()) {
    std::string header = "# hourglass run: " + relative(path) + " with overrides";
    for (const auto& o : overrides) {
      const std::string key = "initial.state=";
      header += " --set " + (o.rfind(key, 0) == 0 && !override_value(o.substr(key.size())).empty()
                                 ? key + relative(override_value(o.substr(key.size())))
                                 : o);
    }
    lines[0] = header;
  }
  std::string text;
  for (const auto& l : lines) text += l + "\n";
  return text;
}

}  // namespace hourglass::cli
