#pragma once
// `--set key=value` for `hourglass run`: the overrides are applied to the deck's text (keeping its
// comments and numbers as written), and every line keeps a label saying where it came from, so
// that an error names the user's line or the --set argument that caused it.
#include <string>
#include <vector>

namespace hourglass::cli {

struct Deck {
  std::string text;
  std::vector<std::string> line_labels;  // per line: "line N" of the user's file or "--set k=v"
};

// The deck of `path` with `overrides` applied in order. Throws ConfigError naming the --set
// argument when one is malformed or makes the deck invalid TOML.
Deck deck_with_overrides(const std::string& path, const std::vector<std::string>& overrides);

}  // namespace hourglass::cli
