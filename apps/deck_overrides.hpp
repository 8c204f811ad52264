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

// The deck as DIR/config.toml records it: `deck` (from deck_with_overrides(path, overrides)) with
// the paths in it relative to `out_dir`: the deck's own in the header, initial.state (given relative
// to the working directory) and the [[wall]] mesh files (relative to the deck's directory, so from
// DIR/config.toml they resolve in DIR). It names no folder of the machine that made the run.
std::string recorded_deck(const Deck& deck, const std::string& path, const std::vector<std::string>& overrides,
                          const std::string& out_dir);

}  // namespace hourglass::cli
