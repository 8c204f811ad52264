// `hourglass run CONFIG [--out DIR] [--resume CHECKPOINT] [--set key=value ...] [--threads N]`:
// the DEM silo simulation (dem/). Everything is validated before the output directory is touched,
// so a bad input never damages the outputs of an earlier run.
#include <atomic>
#include <cctype>
#include <chrono>
#include <csignal>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <omp.h>
#include <toml++/toml.h>

#include "commands.hpp"
#include "hourglass/analysis/insitu.hpp"
#include "hourglass/core/error.hpp"
#include "hourglass/dem/run_directory.hpp"
#include "hourglass/dem/silo_config.hpp"
#include "hourglass/dem/simulation.hpp"
#include "hourglass/io/config.hpp"

namespace hourglass::cli {

namespace {

std::atomic<int> g_stop{0};

extern "C" void on_stop_signal(int sig) { g_stop.store(sig); }

struct RunOptions {
  std::string config;
  std::string out;
  std::string resume;
  std::vector<std::string> overrides;
  int threads = 0;
  bool overwrite = false;
};

// Applies `key=value` to the deck's text: the key's line in its [section] is replaced, or the key
// is added to the section (the section is added if absent). Working on the text keeps the deck's
// comments and its numbers exactly as written. The value is taken as a TOML value when it parses
// as one (number, boolean, "string", array), otherwise as a bare string.
std::string apply_override(const std::string& deck, const std::string& assignment) {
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

  std::vector<std::string> lines;
  {
    std::istringstream in(deck);
    std::string line;
    while (std::getline(in, line)) lines.push_back(line);
  }
  auto trim = [](const std::string& t) {
    const auto a = t.find_first_not_of(" \t");
    if (a == std::string::npos) return std::string();
    const auto b = t.find_last_not_of(" \t\r");
    return t.substr(a, b - a + 1);
  };
  auto header_of = [&](const std::string& line) -> std::string {
    const std::string t = trim(line);
    if (t.size() < 3 || t[0] != '[' || t[1] == '[') return "\x01";  // not a [table] header
    const auto close = t.find(']');
    if (close == std::string::npos) return "\x01";
    return trim(t.substr(1, close - 1));
  };
  std::string current;  // root
  std::size_t insert_at = 0;
  bool section_found = section.empty();
  // Root keys go before the first header.
  for (std::size_t n = 0; n <= lines.size(); ++n) {
    const bool at_end = n == lines.size();
    const std::string h = at_end ? std::string("\x02") : header_of(lines[n]);
    if (h != "\x01") {
      if (current == section && section_found) {
        // End of the target section without finding the key: add it here.
        std::size_t at = insert_at;
        lines.insert(lines.begin() + static_cast<std::ptrdiff_t>(at), leaf + " = " + value);
        goto done;
      }
      if (at_end) break;
      current = h;
      if (current == section) { section_found = true; insert_at = n + 1; }
      continue;
    }
    if (current != section) continue;
    {
      const std::string t = trim(lines[n]);
      if (!t.empty() && t[0] != '#') insert_at = n + 1;
      const auto e = t.find('=');
      if (e != std::string::npos && trim(t.substr(0, e)) == leaf) {
        lines[n] = leaf + " = " + value + "  # --set";
        goto done;
      }
    }
  }
  lines.push_back("");
  lines.push_back("[" + section + "]");
  lines.push_back(leaf + " = " + value);
done:
  std::string out;
  for (const auto& l : lines) out += l + "\n";
  return out;
}

std::string deck_with_overrides(const std::string& path, const std::vector<std::string>& overrides) {
  const ConfigFile original = ConfigFile::load(path);  // syntax errors are reported against the file
  if (overrides.empty()) return original.text();
  std::string deck = original.text();
  for (const auto& o : overrides) deck = apply_override(deck, o);
  std::string header = "# hourglass run: " + path + " with overrides";
  for (const auto& o : overrides) header += " --set " + o;
  return header + "\n" + deck;
}

std::string human_seconds(double s) {
  if (!(s >= 0.0) || s > 1e8) return "?";
  const long t = static_cast<long>(s);
  if (t >= 3600) return fmt::format("{}h{:02d}m", t / 3600, (t / 60) % 60);
  if (t >= 60) return fmt::format("{}m{:02d}s", t / 60, t % 60);
  return fmt::format("{}s", t);
}

// What the in-situ sampling ([cg], [acceleration]; analysis/insitu.hpp) needs of the run.
analysis::InSituRun insitu_run_of(const dem::SiloConfig& c, const dem::SiloSimulation& sim, const std::string& dir,
                                  const std::string& deck, int threads) {
  analysis::InSituRun r;
  r.directory = dir;
  r.deck = deck;
  r.slab = c.geometry == dem::Geometry::slab;
  r.particle_radius = c.radius;
  r.gravity = c.gravity;
  r.outlet = c.outlet;
  r.dt = c.dt;
  r.snapshot_interval = c.snapshot_interval;
  r.snapshot_files = c.snapshot_files;
  r.snapshot_contacts = c.snapshot_contacts;
  r.planned = static_cast<std::size_t>(sim.snapshots_planned());
  r.threads = threads;
  return r;
}

// A checkpoint at or after the first snapshot time holds sampled snapshots.
bool sampling_started(const dem::SiloConfig& c, const dem::SiloSimulation& sim) {
  return sim.phase() != dem::Phase::settle && sim.engine().time() >= sim.t_open() + c.snapshot_start - 0.5 * c.dt;
}

int run_simulation(const RunOptions& opt) {
  // 1. Everything that can fail on bad input, before the output directory is touched.
  const std::string deck = deck_with_overrides(opt.config, opt.overrides);
  const ConfigFile file = ConfigFile::parse(deck, opt.config);
  const analysis::InSituConfig insitu_config = analysis::read_insitu_config(file);  // before the unknown-key check
  dem::SiloConfig config = dem::parse_silo_config(file);
  if (!config.initial_state.empty() && !opt.resume.empty())
    throw ConfigError(fmt::format("{}: initial.state and --resume both given; a resumed run continues its own state",
                                  opt.config));
  const int threads = opt.threads > 0 ? opt.threads : omp_get_max_threads();
  const std::string out_dir = opt.out.empty() ? std::string("run_out") : opt.out;
  dem::RunDirectory dir(out_dir);
  if (opt.resume.empty() && dir.holds_run() && !opt.overwrite)
    throw IoError(fmt::format("output directory '{}' already holds a run; continue it with --resume {}/checkpoint.h5 "
                              "or replace it with --overwrite", out_dir, out_dir));
  if (!opt.resume.empty() && !std::filesystem::exists(opt.resume))
    throw IoError(fmt::format("--resume: checkpoint '{}' does not exist", opt.resume));
  {
    // An unwritable parent fails here, before any file is created.
    std::filesystem::path p = std::filesystem::absolute(out_dir);
    while (!p.empty() && !std::filesystem::exists(p)) p = p.parent_path();
    std::error_code ec;
    const auto perms = std::filesystem::status(p, ec).permissions();
    if (ec || !std::filesystem::is_directory(p) || (perms & std::filesystem::perms::owner_write) == std::filesystem::perms::none)
      throw IoError(fmt::format("output directory '{}' cannot be created or written (nearest existing: '{}')", out_dir,
                                p.string()));
  }
  dem::SiloSimulation sim(config, threads);
  if (!opt.resume.empty()) sim.restore_checkpoint(opt.resume);
  else sim.initialize();
  analysis::InSitu insitu(insitu_config, insitu_run_of(config, sim, out_dir, deck, threads));
  if (!opt.resume.empty()) insitu.restore(opt.resume, sampling_started(config, sim));

  // 2. Outputs.
  const bool resume = !opt.resume.empty();
  if (!resume) {
    dir.prepare(deck);
    insitu.clear_outputs();
  } else {
    std::error_code ec;
    std::filesystem::create_directories(out_dir + "/snapshots", ec);
    if (ec) throw IoError(fmt::format("cannot create output directory '{}': {}", out_dir, ec.message()));
    if (!std::filesystem::exists(out_dir + "/config.toml")) dem::write_file_atomically(out_dir + "/config.toml", deck);
  }
  dir.write_run_info(sim, threads);
  dir.open_discharge_log(resume, sim.engine().step_count());

  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);

  const std::size_t n = sim.engine().particles.n_owned;
  std::int64_t last_poll_step = sim.engine().step_count();
  double last_poll_wall = 0.0, last_print = -1e9;
  double last_mass = sim.discharged_mass(), last_mass_time = sim.engine().time(), flow = 0.0, column = 0.0;
  dem::SiloSimulation::Hooks hooks;
  hooks.on_log = [&](const dem::DischargeRecord& r) {
    dir.append(r);
    column = r.column_height;
    if (r.time > last_mass_time) flow = (r.discharged_mass - last_mass) / (r.time - last_mass_time);
    last_mass = r.discharged_mass;
    last_mass_time = r.time;
  };
  hooks.on_snapshot = [&](const Snapshot& s) {
    if (config.snapshot_files) dir.write_snapshot(s, sim);
    insitu.add(s);
  };
  // The sampling's state is committed with the checkpoint; its outputs are rewritten after it.
  const auto checkpoint = [&] {
    dir.write_checkpoint(sim, [&](ArchiveWriter& w) { insitu.save(w); });
    insitu.write_outputs();
  };
  hooks.on_checkpoint = checkpoint;
  hooks.on_outlet_open = [&] {
    dir.write_run_info(sim, threads);
    fmt::print(stderr, "hourglass run: settled at t = {:.4f} s, outlet open; discharging until t = {:.4f} s\n",
               sim.t_open(), sim.t_end());
  };
  hooks.on_poll = [&](double wall) {
    if (wall - last_print < 5.0) return;
    const std::int64_t steps = sim.engine().step_count() - last_poll_step;
    const double rate = static_cast<double>(steps) * static_cast<double>(n) / std::max(1e-9, wall - last_poll_wall);
    last_poll_step = sim.engine().step_count();
    last_poll_wall = wall;
    last_print = wall;
    const double t = sim.engine().time();
    std::string phase = "settling", eta = "?";
    if (sim.phase() == dem::Phase::discharge) {
      phase = "discharge";
      const double steps_left = (sim.t_end() - t) / config.dt;
      eta = human_seconds(steps_left * static_cast<double>(n) / std::max(rate, 1.0));
    }
    fmt::print(stderr, "t = {:.4f} s  {}  ETA {}  {:.3g} particle-steps/s  flow {:.4g} kg/s  column {:.4f} m\n", t,
               phase, eta, rate, flow, column);
  };
  const auto wall0 = std::chrono::steady_clock::now();
  const std::clock_t cpu0 = std::clock();
  const std::int64_t step0 = sim.engine().step_count(), rebuilds0 = sim.engine().rebuild_count();
  const bool finished = sim.run(hooks, &g_stop);
  // The stepping loop's time, without the final checkpoint (a few hundred MB at 1e6 grains).
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  const double cpu = static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC;
  checkpoint();
  dir.write_run_info(sim, threads);
  const double particle_steps = static_cast<double>(sim.engine().step_count() - step0) * static_cast<double>(n);
  const double rate = particle_steps / std::max(wall, 1e-9);
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  if (!finished) {
    fmt::print(stderr, "hourglass run: stopped by signal {} at t = {:.6f} s (step {}); checkpoint written; continue with "
               "--resume {}\n", g_stop.load(), sim.engine().time(), sim.engine().step_count(), dir.checkpoint_path());
    return 130;
  }
  // CPU time per thread is the fairer figure on a shared machine.
  fmt::print(stderr, "hourglass run: done at t = {:.6f} s, {} steps in {:.1f} s wall ({:.3g} particle-steps/s on {} "
             "thread{}; {:.1f} s CPU: {:.3g} particle-steps/s if every thread had its own core; {} neighbour-list builds); "
             "discharged {:.6g} kg ({} grains); outputs in {}\n",
             sim.engine().time(), sim.engine().step_count() - step0, wall, rate, threads, threads == 1 ? "" : "s", cpu,
             particle_steps * threads / std::max(cpu, 1e-9), sim.engine().rebuild_count() - rebuilds0,
             sim.discharged_mass(), sim.discharged_count(), out_dir);
  return 0;
}

}  // namespace

void add_run_command(CLI::App& app) {
  auto opt = std::make_shared<RunOptions>();
  auto* sub = app.add_subcommand("run", "Simulate a silo (DEM): fill, settle, discharge; write snapshots and logs");
  sub->add_option("config", opt->config, "TOML input deck (see examples/*.toml, docs/config_run.md)")->required();
  sub->add_option("--out", opt->out, "output directory (default: run_out)");
  sub->add_option("--resume", opt->resume, "continue from this checkpoint (e.g. DIR/checkpoint.h5)");
  sub->add_option("--set", opt->overrides, "override a config key, e.g. --set outlet.radius=0.125 (repeatable)");
  sub->add_option("--threads", opt->threads, "OpenMP threads (default: all cores)")->check(CLI::Range(1, 1024));
  sub->add_flag("--overwrite", opt->overwrite, "replace the outputs of an earlier run in --out");
  sub->callback([opt] {
    const int status = run_simulation(*opt);
    if (status != 0) {
      std::fflush(stderr);
      std::exit(status);
    }
  });
}

}  // namespace hourglass::cli
