// Fuzz target: the TOML input decks and `hourglass run --set`.
// Input: a deck, then optionally a line "%%" and one `--set` assignment per line. The deck goes
// the way `hourglass run` takes it (the file read, the overrides applied to its text, the result
// parsed and validated as a run deck) and is also validated as an `hourglass cg` deck.
// Expected: a result or a ConfigError/IoError; anything else (a crash, a sanitizer report, an
// exception of another type) is a finding.
#include <string>
#include <vector>

#include "fuzz_util.hpp"
#include "hourglass/cg/job.hpp"
#include "hourglass/core/error.hpp"
#include "hourglass/dem/silo_config.hpp"
#include "hourglass/io/config.hpp"

#include "../apps/deck_overrides.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto parts = fuzz::split_parts(fuzz::as_text(data, size), 2);
  std::vector<std::string> overrides;
  if (parts.size() == 2) {
    std::string_view rest = parts[1];
    while (!rest.empty() && overrides.size() < 16) {
      const auto end = rest.find('\n');
      overrides.emplace_back(rest.substr(0, end));
      rest = end == std::string_view::npos ? std::string_view{} : rest.substr(end + 1);
    }
  }
  const std::string path = fuzz::write_input("deck.toml", parts[0]);
  try {
    const hourglass::cli::Deck deck = hourglass::cli::deck_with_overrides(path, overrides);
    const hourglass::ConfigFile file = hourglass::ConfigFile::parse(deck.text, path, deck.line_labels);
    (void)hourglass::dem::parse_silo_config(file);
  } catch (const hourglass::Error& e) {
    fuzz::rejected(e);
  }
  try {
    const hourglass::ConfigFile file = hourglass::ConfigFile::parse(parts[0], path);
    (void)hourglass::cg::job_from_config(file);
  } catch (const hourglass::Error& e) {
    fuzz::rejected(e);
  }
  return 0;
}
