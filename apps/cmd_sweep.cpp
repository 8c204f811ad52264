// `hourglass sweep CONFIG --out DIR (--radii R,... | --radii-rp N,...) [--jobs N] [--threads T]
//  [--ranks N] [--launcher TEMPLATE] [--slurm FILE [--submit]] [--set key=value ...] [--analyze]`:
//  one preset for a list of outlet sizes.
//
//   DIR/sweep.json    the plan: config, overrides, radii, run directories (analyze reads it)
//   DIR/fill/         the filling, once: the config with run.discharge_time = 0 (settle, then stop)
//   DIR/R<n>/         one run per outlet radius (n in particle radii), each starting from
//                     DIR/fill/checkpoint.h5 (initial.state) with outlet.radius (cylinder) or
//                     outlet.half_width (slab) set
//   DIR/logs/<run>.log  each run's progress output (and, with --slurm, slurm-<job>_<task>.log)
// Every run is `hourglass run` as a subprocess (behind mpirun with --ranks, sweep_jobs), or a task of
// a Slurm job array (--slurm, sweep_slurm). Resumable: a finished run (marker file
// .sweep_done) is skipped, an interrupted one continues from its checkpoint, so rerunning the
// same command after an interruption (Ctrl-C, a crash, a reboot) completes the sweep.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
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
#include "sweep_jobs.hpp"
#include "sweep_launcher.hpp"
#include "sweep_slurm.hpp"
#include "sweep_task.hpp"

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
  bool jobs_given = false;
  int threads = 0;
  int ranks = 1;
  std::string launcher;
  bool launcher_given = false;
  std::string slurm, time, partition;
  bool submit = false;
  bool analyze = false;
};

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

// The words that start one run: the launcher's, then the executable.
std::vector<std::string> command_of(const SweepOptions& opt, const std::string& exe, std::vector<std::string> args) {
  const int cores = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  const int threads = opt.threads > 0 ? opt.threads : cores;
  const std::string tmpl = opt.launcher_given ? opt.launcher : default_local_launcher(opt.ranks, threads, cores);
  std::vector<std::string> argv = expand_launcher(tmpl, opt.ranks, threads);
  argv.push_back(exe);
  argv.insert(argv.end(), args.begin(), args.end());
  return argv;
}

void run_local(const SweepOptions& opt, const std::string& config, const fs::path& dir, const SweepTask& fill,
               const std::vector<SweepTask>& outlets) {
  const std::string exe = self_executable();
  install_sweep_signals();
  const auto job_of = [&](const SweepTask& t) {
    const auto argv = command_of(opt, exe, run_arguments(config, t, task_start(t), opt.threads));
    std::string shown;
    for (const auto& a : argv) {
      if (!shown.empty()) shown += ' ';
      shown += a == exe ? std::string("hourglass") : a;
    }
    return Job{t.name, t.dir, argv, shown};
  };
  if (!task_finished(fill.dir)) {
    const auto failed = run_jobs({job_of(fill)}, 1, dir / "logs");
    if (sweep_interrupted()) throw Error("sweep: interrupted while filling; rerun the same command to continue");
    if (!failed.empty()) throw Error(fmt::format("sweep: the fill run failed; see {}", (dir / "logs/fill.log").string()));
  } else {
    fmt::print(stderr, "hourglass sweep: fill: already done\n");
  }
  const fs::path state = fill.dir / "checkpoint.h5";
  if (!fs::exists(state)) throw IoError(fmt::format("sweep: the fill left no checkpoint at {}", state.string()));
  std::vector<Job> jobs;
  for (const auto& t : outlets) {
    if (task_finished(t.dir)) fmt::print(stderr, "hourglass sweep: {}: already done\n", t.name);
    else jobs.push_back(job_of(t));
  }
  const auto failed = run_jobs(jobs, std::max(1, opt.jobs), dir / "logs");
  if (sweep_interrupted())
    throw Error(fmt::format("sweep: interrupted; the runs wrote checkpoints; rerun the same command to continue"));
  if (!failed.empty())
    throw Error(fmt::format("sweep: {} run(s) failed: {}; rerun the same command to retry them", failed.size(),
                            fmt::join(failed, ", ")));
  fmt::print(stderr, "hourglass sweep: all {} runs done in {}\n", outlets.size(), dir.string());
  if (opt.analyze) {
    std::vector<std::string> run_dirs;
    for (const auto& t : outlets) run_dirs.push_back(t.dir.string());
    const auto doc = analysis::analyze_sweep(
        run_dirs, analysis::AnalysisSettings{}, [](const std::string& m) { fmt::print(stderr, "hourglass analyze: {}\n", m); },
        [](const std::string& m) { fmt::print(stderr, "hourglass analyze: warning: {}\n", m); });
    analysis::write_json_file((dir / "analysis.json").string(), doc);
    fmt::print("{}\n", (dir / "analysis.json").string());
  }
}

void write_slurm(const SweepOptions& opt, const std::string& config, const fs::path& dir, const SweepTask& fill,
                 const std::vector<SweepTask>& outlets) {
  SlurmSettings s;
  s.file = opt.slurm;
  s.ranks = opt.ranks;
  s.threads = opt.threads > 0 ? opt.threads : 1;
  s.time = opt.time;
  s.partition = opt.partition;
  if (opt.launcher_given) s.launcher = opt.launcher;
  s.max_running = opt.jobs_given ? opt.jobs : 0;
  const std::string text = slurm_script(s, self_executable(), config, dir, fill, outlets);
  const fs::path file = fs::absolute(opt.slurm);
  const fs::path tmp = file.string() + ".tmp";
  {
    std::ofstream out(tmp);
    out << text;
    if (!out) throw IoError(fmt::format("sweep: cannot write {}", tmp.string()));
  }
  fs::permissions(tmp, fs::perms::owner_exec | fs::perms::group_exec | fs::perms::others_exec, fs::perm_options::add);
  fs::rename(tmp, file);
  fmt::print("{}\n", file.string());
  fmt::print(stderr, "hourglass sweep: wrote the Slurm job array {} (task 0: the fill, 1-{}: the outlets)\n",
             file.string(), outlets.size());
  if (opt.submit) submit_slurm(s, task_finished(fill.dir));
}

void run_sweep(SweepOptions opt) {
  if (opt.out.empty()) throw Error("sweep: --out DIR is required");
  if (opt.slurm.empty() && (opt.submit || !opt.time.empty() || !opt.partition.empty()))
    throw Error("sweep: --submit, --time and --partition go with --slurm FILE");
  if (!opt.slurm.empty() && opt.analyze)
    throw Error("sweep: --analyze runs after the local runs; with --slurm run 'hourglass analyze DIR' when the array is done");
  if (!opt.slurm.empty() && opt.slurm.find_first_of(" \t\n'\"") != std::string::npos)
    throw Error(fmt::format("sweep: --slurm '{}': the script's path must not hold spaces or quotes", opt.slurm));
  static const std::regex time_re(R"(^[0-9]+([-:][0-9]+){0,3}$)"), partition_re(R"(^[A-Za-z0-9_.,-]+$)");
  if (!opt.time.empty() && !std::regex_match(opt.time, time_re))
    throw Error(fmt::format("sweep: --time '{}': expected a Slurm time such as 24:00:00 or 1-12:00:00", opt.time));
  if (!opt.partition.empty() && !std::regex_match(opt.partition, partition_re))
    throw Error(fmt::format("sweep: --partition '{}': expected a partition name", opt.partition));
  if (opt.ranks > 1 && opt.launcher_given && opt.launcher.find_first_not_of(' ') == std::string::npos)
    throw Error(fmt::format("sweep: --ranks {} needs a launcher (--launcher \"\" starts one process per run)", opt.ranks));
  if (opt.launcher_given) (void)expand_launcher(opt.launcher, opt.ranks, 1);  // a bad placeholder fails here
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

  // The fill once, then one run per outlet size, each from the fill's checkpoint.
  const std::string config = fs::absolute(opt.config).string();
  std::vector<std::string> fill_sets = opt.overrides;
  fill_sets.push_back("run.discharge_time=0");
  const SweepTask fill{"fill", dir / "fill", fill_sets, fill_sets};
  const std::string state = (fill.dir / "checkpoint.h5").string();
  std::vector<SweepTask> outlets;
  for (double r : radii) {
    std::vector<std::string> common = opt.overrides;
    common.push_back(fmt::format("{}={:.17g}", outlet_key, r));
    // The settled packing opens its outlet at the first check instead of settling again.
    common.push_back("fill.settle_min_time=0");
    std::vector<std::string> fresh = common;
    fresh.push_back("initial.state=" + state);
    outlets.push_back({run_name(r, rp), dir / run_name(r, rp), fresh, common});
  }
  if (!opt.slurm.empty()) {
    write_slurm(opt, config, dir, fill, outlets);
    return;
  }
  run_local(opt, config, dir, fill, outlets);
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
  sub->add_option("--threads", opt->threads, "threads per run, per rank (default: all cores with one job of one rank, else "
                                         "cores/(jobs x ranks); with --slurm 1)")
      ->check(CLI::Range(1, 1024));
  sub->add_option("--ranks", opt->ranks, "MPI ranks per run")->check(CLI::Range(1, 1 << 20))->capture_default_str();
  auto* launcher = sub->add_option("--launcher", opt->launcher,
                                   "words before the executable that start one run, {ranks} and {threads} replaced "
                                   "(default: none for 1 rank, else 'mpirun -np {ranks}' [--bind-to none] "
                                   "[--oversubscribe]; with --slurm 'srun'); \"\" starts the run directly");
  sub->add_option("--slurm", opt->slurm, "write a Slurm job-array script here instead of running (task 0: the fill, "
                                         "1..K: the outlets); --jobs N caps the tasks running at once");
  sub->add_flag("--submit", opt->submit, "with --slurm: submit it with sbatch (the fill, then the outlets after it)");
  sub->add_option("--time", opt->time, "with --slurm: each task's time limit (sbatch --time, e.g. 24:00:00)");
  sub->add_option("--partition", opt->partition, "with --slurm: the Slurm partition");
  sub->add_option("--set", opt->overrides, "override a config key in every run, e.g. --set run.discharge_time=1.2");
  sub->add_flag("--analyze", opt->analyze, "write DIR/analysis.json when all runs are done (default settings)");
  auto* jobs = sub->get_option("--jobs");
  sub->callback([opt, jobs, launcher] {
    SweepOptions o = *opt;
    o.jobs_given = jobs->count() > 0;
    o.launcher_given = launcher->count() > 0;
    if (o.threads == 0 && o.slurm.empty() && o.jobs * o.ranks > 1)
      o.threads = std::max(1, static_cast<int>(std::thread::hardware_concurrency()) / (o.jobs * o.ranks));
    run_sweep(o);
  });
}

}  // namespace hourglass::cli
