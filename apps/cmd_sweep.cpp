// `hourglass sweep CONFIG --out DIR (--radii R,... | --radii-rp N,...) [--jobs N] [--threads T]
//  [--set key=value ...] [--analyze]`: one preset for a list of outlet sizes.
//
//   DIR/sweep.json    the plan: config, overrides, radii, run directories (analyze reads it)
//   DIR/fill/         the filling, once: the config with run.discharge_time = 0 (settle, then stop)
//   DIR/R<n>/         one run per outlet radius (n in particle radii), each starting from
//                     DIR/fill/checkpoint.h5 (initial.state) with outlet.radius (cylinder) or
//                     outlet.half_width (slab) set
//   DIR/logs/<run>.log  each run's progress output
// Every run is `hourglass run` as a subprocess. Resumable: a finished run (marker file
// .sweep_done) is skipped, an interrupted one continues from its checkpoint, so rerunning the
// same command after an interruption (Ctrl-C, a crash, a reboot) completes the sweep.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <regex>
#include <sstream>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <toml++/toml.h>

#include "commands.hpp"
#include "hourglass/analysis/json.hpp"
#include "hourglass/analysis/run_analysis.hpp"
#include "hourglass/core/error.hpp"
#include "hourglass/dem/silo_config.hpp"
#include "hourglass/io/config.hpp"

namespace hourglass::cli {
namespace {

namespace fs = std::filesystem;
using analysis::Json;

struct SweepOptions {
  std::string config;
  std::string out;
  std::vector<double> radii, radii_rp;
  std::vector<std::string> overrides;
  int jobs = 1;
  int threads = 0;
  bool analyze = false;
};

struct Job {
  std::string name;
  fs::path dir;
  std::vector<std::string> args;  // arguments after the program name
};

volatile sig_atomic_t g_interrupted = 0;
extern "C" void on_sweep_signal(int sig) { g_interrupted = sig; }

std::string self_executable() {
  std::error_code ec;
  const auto p = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw Error("sweep: cannot find the hourglass executable (/proc/self/exe): " + ec.message());
  return p.string();
}

std::string run_name(double radius, double rp) {
  const double n = radius / rp;
  if (std::abs(n - std::round(n)) < 1e-6) return fmt::format("R{:02d}", static_cast<int>(std::lround(n)));
  return fmt::format("R{:05.2f}", n);
}

bool finished(const fs::path& dir) { return fs::exists(dir / ".sweep_done"); }

// Validates the deck one job's `hourglass run` will see (the overrides applied as `--set` applies
// them: a value that does not parse as TOML is a string), so that a bad outlet size fails before
// any run starts. Throws the run's own ConfigError, prefixed with `label`.
void check_run_deck(const std::string& text, const std::vector<std::string>& sets, const std::string& label) {
  toml::table deck;
  try {
    deck = toml::parse(text);
  } catch (const toml::parse_error&) {
    return;  // syntax errors were reported against the file by ConfigFile::load
  }
  for (const auto& set : sets) {
    const auto eq = set.find('=');
    if (eq == std::string::npos || eq == 0) throw ConfigError(fmt::format("--set '{}': expected key=value", set));
    const std::string key = set.substr(0, eq), value = set.substr(eq + 1);
    toml::table* table = &deck;
    std::string_view rest = key;
    for (auto dot = rest.find('.'); dot != std::string_view::npos; dot = rest.find('.')) {
      const std::string part(rest.substr(0, dot));
      rest.remove_prefix(dot + 1);
      auto* node = table->get(part);
      if (!node) node = &table->insert_or_assign(part, toml::table{}).first->second;
      table = node->as_table();
      if (!table) throw ConfigError(fmt::format("--set '{}': '{}' is not a table", set, part));
    }
    try {
      const toml::table one = toml::parse("v = " + value);
      table->insert_or_assign(std::string(rest), *one.get("v"));
    } catch (const toml::parse_error&) {
      table->insert_or_assign(std::string(rest), value);
    }
  }
  std::ostringstream out;
  out << deck;
  try {
    (void)dem::parse_silo_config(ConfigFile::parse(out.str(), label));
  } catch (const ConfigError& e) {
    // Line numbers would point into the rewritten deck, not the user's file: drop them.
    static const std::regex line(R"( \(line \d+\))");
    throw ConfigError(fmt::format("sweep: {}; nothing was run", std::regex_replace(e.what(), line, "")));
  }
}

// The `hourglass run` arguments that start or continue the run in `dir`.
std::vector<std::string> run_arguments(const SweepOptions& opt, const fs::path& dir,
                                       const std::vector<std::string>& fresh_overrides,
                                       const std::vector<std::string>& resume_overrides) {
  std::vector<std::string> a = {"run", fs::absolute(opt.config).string(), "--out", dir.string()};
  const bool has_checkpoint = fs::exists(dir / "checkpoint.h5");
  const bool has_run = fs::exists(dir / "run_info.json") || fs::exists(dir / "discharge.csv");
  const auto& overrides = has_checkpoint ? resume_overrides : fresh_overrides;
  for (const auto& o : overrides) a.insert(a.end(), {"--set", o});
  if (has_checkpoint) a.insert(a.end(), {"--resume", (dir / "checkpoint.h5").string()});
  else if (has_run) a.push_back("--overwrite");  // died before its first checkpoint: start again
  if (opt.threads > 0) a.insert(a.end(), {"--threads", std::to_string(opt.threads)});
  return a;
}

pid_t spawn(const std::string& exe, const std::vector<std::string>& args, const fs::path& log_path) {
  const pid_t pid = fork();
  if (pid < 0) throw Error(fmt::format("sweep: cannot start a run: {}", std::strerror(errno)));
  if (pid == 0) {
    const int fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (fd >= 0) {
      dup2(fd, STDOUT_FILENO);
      dup2(fd, STDERR_FILENO);
      close(fd);
    }
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(exe.c_str()));
    for (const auto& s : args) argv.push_back(const_cast<char*>(s.c_str()));
    argv.push_back(nullptr);
    execv(exe.c_str(), argv.data());
    _exit(127);
  }
  return pid;
}

std::string quoted(const std::vector<std::string>& args) {
  std::string s = "hourglass";
  for (const auto& a : args) s += " " + a;
  return s;
}

// Runs the jobs, at most `parallel` at once. Returns the names of the failed ones.
std::vector<std::string> run_jobs(const std::vector<Job>& jobs, int parallel, const std::string& exe,
                                  const fs::path& logs) {
  std::map<pid_t, const Job*> running;
  std::vector<std::string> failed;
  std::size_t next = 0, finished_runs = 0;
  bool forwarded = false;
  const auto started = std::chrono::steady_clock::now();
  while (next < jobs.size() || !running.empty()) {
    while (!g_interrupted && next < jobs.size() && static_cast<int>(running.size()) < parallel) {
      const Job& job = jobs[next++];
      const fs::path log = logs / (job.name + ".log");
      fmt::print(stderr, "hourglass sweep: run {} of {}: {}: {} (log: {})\n", next, jobs.size(), job.name,
                 quoted(job.args), log.string());
      running[spawn(exe, job.args, log)] = &job;
    }
    if (running.empty()) break;
    if (g_interrupted && !forwarded) {
      // A signal sent to the sweep alone (not to its process group) must still stop the runs, each
      // of which writes a checkpoint on SIGTERM.
      for (const auto& [pid, job] : running) kill(pid, SIGTERM);
      forwarded = true;
    }
    int status = 0;
    const pid_t done = waitpid(-1, &status, 0);
    if (done < 0) {
      if (errno == EINTR) continue;
      throw Error(fmt::format("sweep: waiting for runs failed: {}", std::strerror(errno)));
    }
    const auto it = running.find(done);
    if (it == running.end()) continue;
    const Job& job = *it->second;
    running.erase(it);
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
      std::ofstream(job.dir / ".sweep_done") << "finished\n";
      ++finished_runs;
      // ETA from the mean wall time per finished run so far (the runs of a sweep cost alike).
      const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
      const double eta = elapsed / static_cast<double>(finished_runs) * static_cast<double>(jobs.size() - finished_runs);
      fmt::print(stderr, "hourglass sweep: {}: finished ({} of {} done, {:.0f} s elapsed{})\n", job.name, finished_runs,
                 jobs.size(), elapsed, finished_runs < jobs.size() ? fmt::format(", ETA {:.0f} s", eta) : std::string());
    } else {
      const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      fmt::print(stderr, "hourglass sweep: {}: exited with status {} (see {})\n", job.name, code,
                 (logs / (job.name + ".log")).string());
      failed.push_back(job.name);
    }
  }
  return failed;
}

void run_sweep(SweepOptions opt) {
  if (opt.out.empty()) throw Error("sweep: --out DIR is required");
  if (opt.radii.empty() == opt.radii_rp.empty())
    throw Error("sweep: give the outlet sizes with exactly one of --radii (m) or --radii-rp (particle radii)");
  // The deck must load; its geometry says which key the outlet size is.
  const ConfigFile file = ConfigFile::load(opt.config);
  const auto root = file.root();
  const std::string geometry = root.section("silo").string("geometry", "cylinder", {"cylinder", "slab"});
  // r_p: the radius, or the number-mean radius of a size distribution (dem/size_distribution.hpp).
  const double rp = dem::parse_size_distribution(root.section("particles")).reference_radius();
  const std::string outlet_key = geometry == "slab" ? "outlet.half_width" : "outlet.radius";
  std::vector<double> radii = opt.radii;
  for (double n : opt.radii_rp) radii.push_back(n * rp);
  for (double r : radii)
    if (!(r > 0.0)) throw Error(fmt::format("sweep: outlet size {:g} m must be positive", r));
  std::sort(radii.begin(), radii.end());
  radii.erase(std::unique(radii.begin(), radii.end()), radii.end());
  for (const auto& o : opt.overrides)
    if (o.rfind(outlet_key + "=", 0) == 0 || o.rfind("initial.state=", 0) == 0)
      throw Error(fmt::format("sweep: --set {} conflicts with what the sweep sets itself", o));
  // Every run's deck is checked before the first one starts (initial.state is the fill's
  // checkpoint, which does not exist yet).
  {
    std::vector<std::string> fill = opt.overrides;
    fill.push_back("run.discharge_time=0");
    check_run_deck(file.text(), fill, opt.config + " (the fill)");
    for (double r : radii) {
      std::vector<std::string> sets = opt.overrides;
      sets.push_back(fmt::format("{}={:.17g}", outlet_key, r));
      sets.push_back("fill.settle_min_time=0");
      check_run_deck(file.text(), sets,
                     fmt::format("{} with {} = {:g} m ({:g} r_p)", opt.config, outlet_key, r, r / rp));
    }
  }

  const fs::path dir = fs::absolute(opt.out);
  fs::create_directories(dir / "logs");
  const fs::path plan_path = dir / "sweep.json";
  Json plan = Json::object();
  plan.set("format", "hourglass-sweep");
  // The deck relative to the sweep's folder (a copy of sweep.json names no folder of this machine).
  const fs::path deck = fs::absolute(opt.config).lexically_normal();
  plan.set("config", deck.lexically_relative(dir.lexically_normal()).generic_string());
  plan.set("geometry", geometry);
  plan.set("outlet_key", outlet_key);
  Json sets = Json::array();
  for (const auto& o : opt.overrides) sets.push_back(o);
  plan.set("overrides", sets);
  plan.set("radii", Json(radii));
  Json runs = Json::array();
  for (double r : radii) {
    Json run = Json::object();
    run.set("directory", run_name(r, rp));
    run.set("outlet", r);
    runs.push_back(run);
  }
  plan.set("runs", runs);
  plan.set("fill", "fill");
  if (fs::exists(plan_path)) {
    // A rerun must be the same sweep, or its finished runs would be mixed with another one's.
    const Json old = analysis::read_json_file(plan_path.string());
    const fs::path old_deck = (dir / old.at("config").string()).lexically_normal();  // absolute before: as is
    if (old_deck != deck || old.at("overrides").dump(-1) != sets.dump(-1))
      throw Error(fmt::format("sweep: {} belongs to another sweep (config {}, overrides {}); use another --out",
                              dir.string(), old.at("config").string(), old.at("overrides").dump(-1)));
  }
  analysis::write_json_file(plan_path.string(), plan);

  const std::string exe = self_executable();
  struct sigaction sa {};
  sa.sa_handler = on_sweep_signal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  // 1. Fill once.
  const fs::path fill = dir / "fill";
  if (!finished(fill)) {
    std::vector<std::string> fresh = opt.overrides;
    fresh.push_back("run.discharge_time=0");
    Job job{"fill", fill, run_arguments(opt, fill, fresh, fresh)};
    const auto failed = run_jobs({job}, 1, exe, dir / "logs");
    if (g_interrupted) throw Error("sweep: interrupted while filling; rerun the same command to continue");
    if (!failed.empty()) throw Error(fmt::format("sweep: the fill run failed; see {}", (dir / "logs/fill.log").string()));
  } else {
    fmt::print(stderr, "hourglass sweep: fill: already done\n");
  }
  const std::string state = (fill / "checkpoint.h5").string();
  if (!fs::exists(state)) throw IoError(fmt::format("sweep: the fill left no checkpoint at {}", state));

  // 2. One run per outlet size.
  std::vector<Job> jobs;
  for (double r : radii) {
    const std::string name = run_name(r, rp);
    const fs::path run_dir = dir / name;
    if (finished(run_dir)) {
      fmt::print(stderr, "hourglass sweep: {}: already done\n", name);
      continue;
    }
    std::vector<std::string> common = opt.overrides;
    common.push_back(fmt::format("{}={:.17g}", outlet_key, r));
    // The settled packing opens its outlet at the first check instead of settling again.
    common.push_back("fill.settle_min_time=0");
    std::vector<std::string> fresh = common;
    fresh.push_back("initial.state=" + state);
    jobs.push_back({name, run_dir, run_arguments(opt, run_dir, fresh, common)});
  }
  const auto failed = run_jobs(jobs, std::max(1, opt.jobs), exe, dir / "logs");
  if (g_interrupted)
    throw Error(fmt::format("sweep: interrupted; the runs wrote checkpoints; rerun the same command to continue"));
  if (!failed.empty())
    throw Error(fmt::format("sweep: {} run(s) failed: {}; rerun the same command to retry them", failed.size(),
                            fmt::join(failed, ", ")));
  fmt::print(stderr, "hourglass sweep: all {} runs done in {}\n", radii.size(), dir.string());
  if (opt.analyze) {
    std::vector<std::string> run_dirs;
    for (double r : radii) run_dirs.push_back((dir / run_name(r, rp)).string());
    const auto doc = analysis::analyze_sweep(
        run_dirs, analysis::AnalysisSettings{}, [](const std::string& m) { fmt::print(stderr, "hourglass analyze: {}\n", m); },
        [](const std::string& m) { fmt::print(stderr, "hourglass analyze: warning: {}\n", m); });
    analysis::write_json_file((dir / "analysis.json").string(), doc);
    fmt::print("{}\n", (dir / "analysis.json").string());
  }
}

}  // namespace

void add_sweep_command(CLI::App& app) {
  auto opt = std::make_shared<SweepOptions>();
  auto* sub = app.add_subcommand("sweep", "run a preset for a list of outlet sizes (fill once, one run per size; "
                                          "resumable)");
  sub->add_option("config", opt->config, "TOML input deck of 'hourglass run' (e.g. examples/reduced.toml)")->required();
  sub->add_option("--out", opt->out, "sweep directory")->required();
  sub->add_option("--radii", opt->radii, "outlet radii (cylinder) or slit half-widths (slab) [m]")->delimiter(',');
  sub->add_option("--radii-rp", opt->radii_rp, "the same in particle radii, e.g. 6,8,10,12")->delimiter(',');
  sub->add_option("--jobs", opt->jobs, "runs at the same time")->check(CLI::Range(1, 256))->capture_default_str();
  sub->add_option("--threads", opt->threads, "threads per run (default: all cores with --jobs 1, else cores/jobs)")
      ->check(CLI::Range(1, 1024));
  sub->add_option("--set", opt->overrides, "override a config key in every run, e.g. --set run.discharge_time=1.2");
  sub->add_flag("--analyze", opt->analyze, "write DIR/analysis.json when all runs are done (default settings)");
  sub->callback([opt] {
    SweepOptions o = *opt;
    if (o.threads == 0 && o.jobs > 1)
      o.threads = std::max(1, static_cast<int>(std::thread::hardware_concurrency()) / o.jobs);
    run_sweep(o);
  });
}

}  // namespace hourglass::cli
