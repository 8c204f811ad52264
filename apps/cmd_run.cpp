// `hourglass run CONFIG [--out DIR] [--resume CHECKPOINT [--allow-changed KEY,...]] [--set key=value ...]
// [--threads N] [--overwrite]`: the DEM silo simulation (dem/). Everything is validated before the
// output directory is touched, so a bad input never damages the outputs of an earlier run; a
// checkpoint continues only its own run (run_identity.hpp); one process at a time per directory.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <omp.h>

#include "commands.hpp"
#include "deck_overrides.hpp"
#include "mpi_launch.hpp"
#include "hourglass/analysis/insitu.hpp"
#include "hourglass/core/error.hpp"
#include "hourglass/dem/run_directory.hpp"
#include "hourglass/dem/run_identity.hpp"
#include "hourglass/dem/silo_config.hpp"
#include "hourglass/dem/simulation.hpp"
#include "hourglass/dem/watchdog.hpp"
#include "hourglass/gpu/device_stepper.hpp"
#include "hourglass/io/config.hpp"
#if HOURGLASS_HAVE_MPI
#include <mpi.h>

#include "hourglass/domain/domain_stepper.hpp"
#endif

namespace hourglass::cli {

namespace {

namespace fs = std::filesystem;

std::atomic<int> g_stop{0};

extern "C" void on_stop_signal(int sig) { g_stop.store(sig); }

// Exit status of a run the watchdog stopped (2: bad input or I/O error, 130: signal).
constexpr int kWatchdogStatus = 4;

struct RunOptions {
  std::string config;
  std::string out;
  bool out_given = false;
  std::string resume;
  std::vector<std::string> overrides;
  std::vector<std::string> allow_changed;
  int threads = 0;
  std::string device;  // "cpu", "gpu" or empty: run.device
  bool overwrite = false;
};

std::string human_seconds(double s) {
  if (!(s >= 0.0) || s > 1e8) return "?";
  const long t = static_cast<long>(s);
  if (t >= 3600) return fmt::format("{}h{:02d}m", t / 3600, (t / 60) % 60);
  if (t >= 60) return fmt::format("{}m{:02d}s", t / 60, t % 60);
  return fmt::format("{}s", t);
}

// The command line as given (Linux: /proc/self/cmdline), arguments with spaces or quotes quoted.
std::string command_line() {
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::string out, arg;
  auto flush = [&] {
    std::string q = arg;
    if (arg.empty() || arg.find_first_of(" \t\"'\\$") != std::string::npos) {
      q = "'";
      for (char ch : arg) q += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
      q += "'";
    }
    out += (out.empty() ? "" : " ") + q;
    arg.clear();
  };
  for (char ch : all) {
    if (ch == '\0') flush();
    else arg += ch;
  }
  if (!arg.empty()) flush();
  return out;
}

std::string host_name() {
  char buf[256] = {};
  if (gethostname(buf, sizeof(buf) - 1) != 0) return "unknown";
  return buf;
}

std::string local_time_now() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  localtime_r(&now, &tm);
  char buf[64];
  std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%S%z", &tm);
  return buf;
}

// stderr and DIR/run.log: lines said before the log is open are kept and written when it opens.
class Messages {
 public:
  explicit Messages(dem::RunDirectory& dir) : dir_(dir) {}
  void say(const std::string& line) {
    fmt::print(stderr, "{}\n", line);
    if (open_) dir_.log_line(line);
    else pending_.push_back(line);
  }
  // Only into run.log (the error lines main() prints to stderr).
  void log_only(const std::string& line) {
    if (open_) dir_.log_line(line);
  }
  void open(bool append) {
    dir_.open_log(append);
    open_ = true;
    for (const auto& l : pending_) dir_.log_line(l);
    pending_.clear();
  }

 private:
  dem::RunDirectory& dir_;
  bool open_ = false;
  std::vector<std::string> pending_;
};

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

// Checks that the checkpoint belongs to the run in `dir` and that the config is its config (or
// differs only in keys named by --allow-changed); sets the simulation's identity for the run's
// continuation. Returns true when the directory needs a run id (a run from before run ids).
bool accept_checkpoint(dem::SiloSimulation& sim, const dem::RunDirectory& dir, const dem::SiloConfig& config,
                       const RunOptions& opt, Messages& msg) {
  dem::RunIdentity& id = sim.identity();
  const std::string dir_id = dir.run_id();
  bool adopt = false;
  if (!id.legacy) {
    if (dir_id.empty())
      throw IoError(fmt::format("--resume: checkpoint '{}' belongs to run {} (directory '{}'), but '{}' holds no run "
                                "(no run_id): a checkpoint continues its own run directory only; to start a new run "
                                "from its state use --set initial.state='\"{}\"'",
                                opt.resume, id.run_id, id.directory, dir.path(), opt.resume));
    if (dir_id != id.run_id)
      throw IoError(fmt::format("--resume: checkpoint '{}' belongs to run {} (directory '{}'), but '{}' holds run {}: "
                                "resuming it there would overwrite that run's outputs; give the checkpoint's own "
                                "directory with --out, or start a new run from its state with "
                                "--set initial.state='\"{}\"' and another --out",
                                opt.resume, id.run_id, id.directory, dir.path(), dir_id, opt.resume));
  } else {
    if (!dir_id.empty())
      throw IoError(fmt::format("--resume: checkpoint '{}' predates run ids, so it cannot belong to run {} in '{}'",
                                opt.resume, dir_id, dir.path()));
    if (!dir.holds_run())
      throw IoError(fmt::format("--resume: '{}' holds no run to continue; a checkpoint continues its own run directory "
                                "only (to start a new run from its state use --set initial.state)", dir.path()));
    if (id.config.empty())
      throw ConfigError(fmt::format("--resume: checkpoint '{}' has no run id and its config (the deck it holds) does "
                                    "not validate, so it cannot be checked against this run's", opt.resume));
    msg.say(fmt::format("hourglass run: warning: checkpoint '{}' predates run ids; only its config was checked, not "
                        "that it belongs to '{}'", opt.resume, dir.path()));
    id.run_id = dem::new_run_id();
    adopt = true;
  }
  const auto changes =
      dem::check_resume_config(id.config, config.effective, opt.allow_changed, sim.engine().step_count(), opt.resume);
  for (const auto& key : opt.allow_changed) {
    bool changed = false;
    for (const auto& c : changes) changed = changed || c.key == key;
    if (!changed) msg.say(fmt::format("hourglass run: note: --allow-changed {}: the key has not changed", key));
  }
  for (const auto& c : changes) {
    msg.say(fmt::format("hourglass run: continuing with {} = {} (was {}) from step {}", c.key, c.after, c.before, c.step));
    id.changes.push_back(c);
  }
  id.config = config.effective;
  id.legacy = false;
  return adopt;
}

// Under mpirun: the steps decomposed over the ranks (domain/), the driver alike on every rank. The
// host engine's own steps (a snapshot's recorded step) sum exactly too (2 threads or more), so
// that they are the bits of every other step.
void decompose(dem::SiloSimulation& sim, int threads) {
#if HOURGLASS_HAVE_MPI
  sim.set_step_runner(std::make_unique<domain::DomainStepper>(MPI_COMM_WORLD, sim.engine().settings, threads));
  sim.engine().set_threads(std::max(2, threads));
#else
  (void)sim;
  (void)threads;
#endif
}

// Ranks but 0 under mpirun: the same deck and state as rank 0 and the same driver, nothing
// written or printed; they go ahead when rank 0 says its checks passed.
int run_worker(const RunOptions& opt) {
  const Deck deck = deck_with_overrides(opt.config, opt.overrides);
  const ConfigFile file = ConfigFile::parse(deck.text, opt.config, deck.line_labels);
  (void)analysis::read_insitu_config(file);  // its keys, before the unknown-key check
  const dem::SiloConfig config = dem::parse_silo_config(file);
  const int threads = opt.threads > 0 ? opt.threads : omp_get_max_threads();
  dem::SiloSimulation sim(config, threads);
  decompose(sim, threads);
  if (!opt.resume.empty()) sim.restore_checkpoint(opt.resume);
  else sim.initialize();
  if (!mpi::release(false)) return 2;  // rank 0 refused the input and said why
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
  try {
    return sim.run({}, &g_stop) ? 0 : 130;
  } catch (const dem::WatchdogError&) {
    return kWatchdogStatus;  // rank 0 reports it
  }
}

int run_simulation(const RunOptions& opt) {
  const auto wall_start = std::chrono::steady_clock::now();
  // 1. Everything that can fail on bad input, before the output directory is touched.
  if (opt.out_given && opt.out.empty()) throw ConfigError("--out: the output directory name is empty");
  if (!opt.resume.empty() && opt.overwrite)
    throw ConfigError("--resume and --overwrite exclude each other: --resume continues the run in --out, "
                      "--overwrite replaces it with a new one");
  if (!opt.allow_changed.empty() && opt.resume.empty())
    throw ConfigError("--allow-changed names keys that may differ from a checkpoint's config: it needs --resume");
  const Deck deck = deck_with_overrides(opt.config, opt.overrides);
  const ConfigFile file = ConfigFile::parse(deck.text, opt.config, deck.line_labels);
  const analysis::InSituConfig insitu_config = analysis::read_insitu_config(file);  // before the unknown-key check
  dem::SiloConfig config = dem::parse_silo_config(file);
  const int threads = opt.threads > 0 ? opt.threads : omp_get_max_threads();
  const bool on_gpu = opt.device.empty() ? config.on_gpu : opt.device == "gpu";
  // The device is asked for before anything is written: a build or machine without one refuses here.
  if (on_gpu)
    for (const dem::WallSpec& w : config.walls)
      if (w.wall.kind == dem::WallKind::mesh)
        throw ConfigError(fmt::format("{}: the GPU engine has no mesh walls yet ([[wall]] '{}' is a mesh): run this "
                                      "deck with run.device = \"cpu\"",
                                      opt.config, w.name));
  if (on_gpu && mpi::active())
    throw ConfigError("--device gpu under mpirun: the decomposed run is CPU only; run the GPU engine without mpirun");
  if (on_gpu && (config.species.size() > 1 || config.wall_materials.size() > 1))
    throw ConfigError(fmt::format("{}: the GPU engine has one grain species and one wall material for now (this deck has "
                                  "{} and {}): run it with run.device = \"cpu\"",
                                  opt.config, config.species.size(), config.wall_materials.size()));
  if (on_gpu) gpu::require_cuda_device();
  const std::string out_dir = opt.out_given ? opt.out : std::string("run_out");
  const bool resume = !opt.resume.empty();
  dem::RunDirectory dir(out_dir);
  Messages msg(dir);
  if (!opt.out_given) msg.say(fmt::format("hourglass run: no --out given: writing to '{}'", out_dir));
  dir.lock(/*only_if_present=*/true);  // a directory in use is refused before anything reads it
  if (!resume && dir.holds_run() && !opt.overwrite)
    throw IoError(fmt::format("output directory '{}' already holds a run; continue it with --resume {}/checkpoint.h5 "
                              "or replace it with --overwrite", out_dir, out_dir));
  if (resume && !fs::exists(opt.resume))
    throw IoError(fmt::format("--resume: checkpoint '{}' does not exist", opt.resume));
  {
    // An unwritable parent fails here, before any file is created.
    fs::path p = fs::absolute(out_dir);
    while (!p.empty() && !fs::exists(p)) p = p.parent_path();
    std::error_code ec;
    const auto perms = fs::status(p, ec).permissions();
    if (ec || !fs::is_directory(p) || (perms & fs::perms::owner_write) == fs::perms::none)
      throw IoError(fmt::format("output directory '{}' cannot be created or written (nearest existing: '{}')", out_dir,
                                p.string()));
  }
  dem::SiloSimulation sim(config, threads);
  const std::string device_name = on_gpu ? gpu::cuda_device_name() : std::string();
  if (on_gpu) sim.set_step_runner(std::make_unique<gpu::DeviceStepper>(sim.engine().settings, gpu::Backend::cuda));
  if (mpi::active()) decompose(sim, threads);
  bool adopt_run_id = false;
  if (resume) {
    // A run started from initial.state records the key in DIR/config.toml, the deck --resume asks for; it
    // only says where step 0 came from (initialize() reads it, a resume does not; not in the effective config).
    if (!config.initial_state.empty())
      msg.say(fmt::format("hourglass run: note: initial.state = '{}' is not read on --resume: the run continues from "
                          "its checkpoint",
                          config.initial_state));
    sim.restore_checkpoint(opt.resume);
    adopt_run_id = accept_checkpoint(sim, dir, config, opt, msg);
  } else {
    sim.initialize();
    sim.identity().run_id = dem::new_run_id();
    sim.identity().config = config.effective;
  }
  sim.identity().directory = fs::absolute(out_dir).lexically_normal().string();
  const std::string recorded = recorded_deck(deck, opt.config, opt.overrides, out_dir);  // DIR/config.toml
  analysis::InSitu insitu(insitu_config, insitu_run_of(config, sim, out_dir, recorded, threads));
  if (resume) insitu.restore(opt.resume, sampling_started(config, sim));
  const double wall_before = sim.identity().wall_time;

  // 2. Outputs, under the directory's lock.
  dir.lock();
  dir.remove_stale_temporaries();
  if (!resume) {
    dir.prepare(recorded, sim.identity().run_id);
    insitu.clear_outputs();
  } else {
    std::error_code ec;
    fs::create_directories(out_dir + "/snapshots", ec);
    if (ec) throw IoError(fmt::format("cannot create output directory '{}': {}", out_dir, ec.message()));
    if (adopt_run_id) dir.write_run_id(sim.identity().run_id);
    // With accepted changes the deck is no longer the one the run started with.
    if (!fs::exists(out_dir + "/config.toml") || !opt.allow_changed.empty())
      dem::write_file_atomically(out_dir + "/config.toml", recorded);
  }
  msg.open(resume);
  dem::RunProvenance prov;
  prov.command_line = command_line();
  prov.host = host_name();
  prov.started_at = local_time_now();
  prov.threads = threads;
  prov.wall_time_before = wall_before;
  if (resume) prov.resumed_from_step = sim.engine().step_count();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count(); };
  auto write_info = [&] {
    prov.wall_time = elapsed();
    dir.write_run_info(sim, prov);
  };
  msg.log_only(fmt::format("hourglass run: {} at {} on {}: {}", resume ? "resumed" : "started", prov.started_at,
                           prov.host, prov.command_line));
  msg.say("hourglass run: " + dem::contact_summary(config));
  if (on_gpu) msg.say(fmt::format("hourglass run: the steps run on the GPU ({}); outputs and re-insertion on the host", device_name));
  if (mpi::active())
    msg.say(fmt::format("hourglass run: the steps decomposed over {} MPI rank{} (slabs along z) x {} thread{} each; "
                        "outputs by rank 0", mpi::ranks(), mpi::ranks() == 1 ? "" : "s", threads, threads == 1 ? "" : "s"));
  // The last checkpoint on disk: kept when the run fails.
  std::string last_checkpoint =
      resume ? fmt::format("{} (t = {:.6g} s, step {})", dir.checkpoint_path(), sim.engine().time(), sim.engine().step_count())
             : std::string();
  auto write_checkpoint = [&] {
    sim.identity().wall_time = wall_before + elapsed();
    try {
      // The sampling's state is committed with the checkpoint; its outputs are rewritten after it.
      dir.write_checkpoint(sim, [&](ArchiveWriter& w) { insitu.save(w); });
    } catch (const IoError& e) {
      throw IoError(fmt::format("cannot write the checkpoint {} (disk full?): {}; {}", dir.checkpoint_path(), e.what(),
                                last_checkpoint.empty() ? std::string("no earlier checkpoint exists")
                                                        : "the previous checkpoint " + last_checkpoint + " is kept"));
    }
    last_checkpoint = fmt::format("{} (t = {:.6g} s, step {})", dir.checkpoint_path(), sim.engine().time(),
                                  sim.engine().step_count());
    insitu.write_outputs();
  };

  try {
    write_info();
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
    hooks.on_checkpoint = [&] { write_checkpoint(); };
    hooks.on_outlet_open = [&] {
      write_info();
      msg.say(fmt::format("hourglass run: settled at t = {:.4f} s, outlet open; discharging until t = {:.4f} s",
                          sim.t_open(), sim.t_end()));
    };
    hooks.on_poll = [&](double wall) {
      if (wall - last_print < 5.0) return;
      const std::int64_t steps = sim.engine().step_count() - last_poll_step;
      const double rate = static_cast<double>(steps) * static_cast<double>(n) / std::max(1e-9, wall - last_poll_wall);
      last_poll_step = sim.engine().step_count();
      last_poll_wall = wall;
      last_print = wall;
      const double t = sim.engine().time();
      const double per_second = static_cast<double>(n) / config.dt / std::max(rate, 1.0);  // wall s per simulated s
      std::string phase = "settling", eta;
      if (sim.phase() == dem::Phase::discharge) {
        phase = "discharge";
        eta = human_seconds((sim.t_end() - t) * per_second);
      } else {
        // The outlet opens between fill.settle_min_time and fill.settle_max_time.
        const double lo = std::max(0.0, config.settle_min_time - t) + config.discharge_time;
        const double hi = std::max(0.0, config.settle_max_time - t) + config.discharge_time;
        const std::string a = human_seconds(lo * per_second), b = human_seconds(hi * per_second);
        eta = (a == b ? "~" + a : "~" + a + ".." + b) + " (est.)";
      }
      msg.say(fmt::format("t = {:.4f} s  {}  ETA {}  {:.3g} particle-steps/s  flow {:.4g} kg/s  column {:.4f} m", t,
                          phase, eta, rate, flow, column));
    };
    const auto wall0 = std::chrono::steady_clock::now();
    const std::clock_t cpu0 = std::clock();
    const std::int64_t step0 = sim.engine().step_count(), rebuilds0 = sim.engine().rebuild_count();
    mpi::release(true);  // the other ranks start their driver
    const bool finished = sim.run(hooks, &g_stop);
    // The stepping loop's time, without the final checkpoint (a few hundred MB at 1e6 grains).
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    const double cpu = static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC;
    sim.check_sanity();  // a state the watchdog refuses is never checkpointed
    write_checkpoint();
    prov.status = finished ? "finished" : "stopped";
    write_info();
    const std::int64_t steps = sim.engine().step_count() - step0;
    const double particle_steps = static_cast<double>(steps) * static_cast<double>(n);
    const double rate = particle_steps / std::max(wall, 1e-9);
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    if (!finished) {
      msg.say(fmt::format("hourglass run: stopped by signal {} at t = {:.6f} s (step {}); checkpoint written; continue "
                          "with --resume {}", g_stop.load(), sim.engine().time(), sim.engine().step_count(),
                          dir.checkpoint_path()));
      return 130;
    }
    if (resume && steps == 0) {
      msg.say(fmt::format("hourglass run: the run in {} was already complete at t = {:.6f} s; nothing to do (to "
                          "discharge longer: --set run.discharge_time=T --allow-changed run.discharge_time)",
                          out_dir, sim.engine().time()));
      return 0;
    }
    // CPU time per thread is the fairer figure on a shared machine.
    msg.say(fmt::format("hourglass run: done at t = {:.6f} s, {} steps in {:.1f} s wall ({:.3g} particle-steps/s on {} "
                        "thread{}{}; {:.1f} s CPU: {:.3g} particle-steps/s if every thread had its own core; {} "
                        "neighbour-list builds); discharged {:.6g} kg ({} grains); outputs in {}",
                        sim.engine().time(), steps, wall, rate, threads, threads == 1 ? "" : "s",
                        on_gpu ? " and the GPU " + device_name : std::string(), cpu,
                        particle_steps * threads / std::max(cpu, 1e-9), sim.engine().rebuild_count() - rebuilds0,
                        sim.discharged_mass(), sim.discharged_count(), out_dir));
    return 0;
  } catch (const dem::WatchdogError& stop) {
    // The watchdog's checks, or the exact sums' range check with the cause the checks found after
    // it (SiloSimulation::run).
    const std::string what = stop.what();
    const std::string line = fmt::format(
        "hourglass: error: {}; {}", what,
        last_checkpoint.empty() ? std::string("no checkpoint was written (output.checkpoint_interval = 0 writes one only "
                                              "at the end)")
                                : "the last good checkpoint " + last_checkpoint + " is kept");
    fmt::print(stderr, "{}\n", line);
    msg.log_only(line);
    prov.status = "failed";
    prov.error = what;
    try { write_info(); } catch (const std::exception&) {}
    return kWatchdogStatus;
  } catch (const std::exception& e) {
    // main() prints it; run.log and run_info.json keep it too.
    msg.log_only(fmt::format("hourglass: error: {}", e.what()));
    prov.status = "failed";
    prov.error = e.what();
    try { write_info(); } catch (const std::exception&) {}
    throw;
  }
}

}  // namespace

void add_run_command(CLI::App& app) {
  auto opt = std::make_shared<RunOptions>();
  auto* sub = app.add_subcommand("run", "Simulate a silo (DEM): fill, settle, discharge; write snapshots and logs");
  sub->add_option("config", opt->config, "TOML input deck (see examples/*.toml, docs/config_run.md)")->required();
  auto* out = sub->add_option("--out", opt->out, "output directory (default: run_out)");
  sub->add_option("--resume", opt->resume, "continue from this checkpoint (e.g. DIR/checkpoint.h5)");
  sub->add_option("--allow-changed", opt->allow_changed,
                  "with --resume: continue although these keys differ from the checkpoint's config, e.g. "
                  "--allow-changed run.discharge_time,output.snapshot_interval")
      ->delimiter(',');
  sub->add_option("--set", opt->overrides, "override a config key, e.g. --set outlet.radius=0.125 (repeatable)");
  sub->add_option("--threads", opt->threads, "OpenMP threads (default: all cores)")->check(CLI::Range(1, 1024));
  sub->add_option("--device", opt->device, "where the steps run: cpu or gpu (default: run.device, else cpu)")
      ->check(CLI::IsMember({"cpu", "gpu"}));
  sub->add_flag("--overwrite", opt->overwrite, "replace the outputs of an earlier run in --out");
  sub->callback([opt, out] {
    RunOptions o = *opt;
    o.out_given = out->count() > 0;
    int status = 0;
    if (mpi::silent()) {
      status = run_worker(o);
    } else {
      try {
        status = run_simulation(o);
      } catch (...) {
        mpi::release(false);  // the other ranks, waiting for the word, stop too
        throw;
      }
    }
    if (status != 0) {
      std::fflush(stderr);
      std::exit(status);
    }
  });
}

}  // namespace hourglass::cli
