// `hourglass cg CONFIG [--out FILE] [--threads N]`: coarse-grain a series of snapshots (our run
// directories, LIGGGHTS/LAMMPS dumps or 2D tracking CSV) into time-averaged fields. The config
// format is documented in docs/cg.md and examples/cg_*.toml.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "commands.hpp"
#include "hourglass/cg/job.hpp"
#include "hourglass/core/error.hpp"
#include "hourglass/io/config.hpp"

namespace hourglass::cli {

void add_cg_command(CLI::App& app) {
  auto* sub = app.add_subcommand("cg", "Coarse-grain snapshots into density, velocity and stress fields");
  auto config = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto threads = std::make_shared<int>(-1);
  auto quiet = std::make_shared<bool>(false);
  sub->add_option("config", *config, "TOML file ([input], [kernel], [grid], [fields], [statistics], [output])")->required();
  sub->add_option("--out", *out, "output HDF5 file (overrides output.path)");
  sub->add_option("--threads", *threads, "OpenMP threads (overrides threads; 0 = OpenMP default)");
  sub->add_flag("--quiet", *quiet, "no progress line");
  sub->callback([config, out, threads, quiet] {
    const ConfigFile file = ConfigFile::load(*config);
    cg::Job job = cg::job_from_config(file, *out);
    if (*threads >= 0) job.settings.threads = *threads;
    const auto start = std::chrono::steady_clock::now();
    auto last = start, last_line = start;
    const bool tty = ::isatty(STDERR_FILENO) != 0;
    // The input's warnings go to stderr (the first few; all of them into the output's metadata).
    constexpr std::size_t kShown = 20;
    std::size_t warned = 0;
    auto warn = [&](const std::string& w) {
      if (warned == 0 && !*quiet && tty) fmt::print(stderr, "\n");
      if (warned < kShown) fmt::print(stderr, "cg: warning: {}\n", w);
      ++warned;
    };
    const cg::FieldSet fs = cg::run_job(job, [&](std::size_t done, std::size_t total, double t) {
      const auto now = std::chrono::steady_clock::now();
      if (*quiet || (now - last < std::chrono::seconds(1) && done != total)) return;
      last = now;
      const double el = std::chrono::duration<double>(now - start).count();
      // One line rewritten in place on a terminal; whole lines (every 10 s at most) into a log file.
      if (!tty && now - last_line < std::chrono::seconds(10) && done != total) return;
      last_line = now;
      const char* lead = tty ? "\r" : "";
      const char* tail = tty ? "   " : "\n";
      if (total > 0)
        fmt::print(stderr, "{}cg: snapshot {}/{} (t = {:.4f} s), {:.1f} s elapsed, ETA {:.0f} s{}", lead, done, total, t, el,
                   el / static_cast<double>(done) * static_cast<double>(total - done), tail);
      else
        fmt::print(stderr, "{}cg: snapshot {} (t = {:.4f} s), {:.1f} s elapsed{}", lead, done, t, el, tail);
    }, warn);
    if (!*quiet && warned == 0 && tty) fmt::print(stderr, "\n");
    if (warned > kShown)
      fmt::print(stderr, "cg: warning: ... and {} more (all {} in the output's input_warnings attribute)\n",
                 warned - kShown, warned);
    fmt::print("cg: {} snapshots (t = {:g} .. {:g} s, {} blocks of {}) on {} grid points -> {}\n", fs.snapshots,
               fs.time_first, fs.time_last, fs.blocks, fs.settings.block_size, fs.grid().size(), job.output);
    if (!job.profile_csv.empty()) fmt::print("cg: profile -> {}\n", job.profile_csv);
    // What the reader read but could not use (also in the file's meta:input_warnings).
    if (const auto w = fs.metadata.find("input_warnings"); w != fs.metadata.end())
      fmt::print(stderr, "cg: warning: {}", w->second);
  });
}

}  // namespace hourglass::cli
