#include "sweep_launcher.hpp"

#include <sstream>

#include <fmt/format.h>

#include "hourglass/core/error.hpp"

namespace hourglass::cli {

std::vector<std::string> expand_launcher(const std::string& tmpl, int ranks, int threads) {
  std::vector<std::string> words;
  std::istringstream in(tmpl);
  for (std::string w; in >> w;) {
    std::string out;
    for (std::size_t i = 0; i < w.size(); ++i) {
      if (w[i] != '{') {
        out += w[i];
        continue;
      }
      const auto close = w.find('}', i);
      const std::string key = close == std::string::npos ? w.substr(i) : w.substr(i, close - i + 1);
      if (key == "{ranks}") out += std::to_string(ranks);
      else if (key == "{threads}") out += std::to_string(threads);
      else throw Error(fmt::format("sweep: --launcher '{}': unknown placeholder '{}' (known: {{ranks}}, {{threads}})", tmpl, key));
      i += key.size() - 1;
    }
    words.push_back(out);
  }
  return words;
}

std::string default_local_launcher(int ranks, int threads, int cores) {
  if (ranks <= 1) return "";
  std::string s = "mpirun -np {ranks}";
  if (threads > 1) s += " --bind-to none";
  if (ranks * threads > cores) s += " --oversubscribe";
  return s;
}

}  // namespace hourglass::cli
