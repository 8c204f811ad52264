// `hourglass analyze DIR... [--out FILE] [options]`: the paper's numbers (SPEC §4) from the run
// directories of a sweep, into one JSON document per sweep (schema: docs/analysis.md).
//
// DIR is either a sweep directory (from `hourglass sweep`: its sweep.json lists the runs, or every
// subdirectory holding run_info.json except fill/ counts) or a run directory; several sweep
// directories are analysed one after the other, several run directories form one sweep.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "commands.hpp"
#include "hourglass/analysis/json.hpp"
#include "hourglass/analysis/run_analysis.hpp"
#include "hourglass/core/error.hpp"

namespace hourglass::cli {
namespace {

namespace fs = std::filesystem;

struct AnalyzeOptions {
  std::vector<std::string> dirs;
  std::string out;
  analysis::AnalysisSettings settings;
  bool quiet = false;
  bool t_begin_given = false, acceleration_dt_given = false;
};

bool is_run(const fs::path& p) { return fs::exists(p / "run_info.json"); }

// The runs of a sweep directory, from sweep.json when there is one.
std::vector<std::string> runs_of_sweep(const fs::path& dir) {
  std::vector<std::string> runs;
  if (fs::exists(dir / "sweep.json")) {
    const auto doc = analysis::read_json_file((dir / "sweep.json").string());
    for (const auto& r : doc.at("runs").items()) {
      const fs::path p = dir / r.at("directory").string();
      if (!is_run(p))
        throw IoError(fmt::format("{}: run '{}' listed in sweep.json has no run_info.json (unfinished? rerun "
                                  "'hourglass sweep' to complete it)", dir.string(), p.string()));
      runs.push_back(p.string());
    }
    return runs;
  }
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.is_directory() && entry.path().filename() != "fill" && is_run(entry.path()))
      runs.push_back(entry.path().string());
  std::sort(runs.begin(), runs.end());
  return runs;
}

// "1.2345 +- 0.0012", or "null (why)" for a number that could not be computed.
std::string value_and_error(const analysis::Json& obj, const char* value, const char* error, int digits) {
  const double v = obj.number_or(value, std::nan("")), e = obj.number_or(error, std::nan(""));
  if (std::isfinite(v))
    return std::isfinite(e) ? fmt::format("{:.{}f} +- {:.{}f}", v, digits, e, digits) : fmt::format("{:.{}f} +- null", v, digits);
  return "null (" + obj.string_or("failure", "see the warnings in the JSON") + ")";
}

void analyze_to(const std::vector<std::string>& runs, const std::string& out, const AnalyzeOptions& opt) {
  analysis::ProgressFn progress;
  if (!opt.quiet) progress = [](const std::string& m) { fmt::print(stderr, "hourglass analyze: {}\n", m); };
  // Warnings are printed even with --quiet.
  const analysis::ProgressFn warn = [](const std::string& m) { fmt::print(stderr, "hourglass analyze: warning: {}\n", m); };
  const auto doc = analysis::analyze_sweep(runs, opt.settings, progress, warn);
  const fs::path parent = fs::absolute(out).parent_path();
  // Each run's path relative to the folder of analysis.json (a copy of both stays valid and names no
  // folder of this machine). A Json copy shares its object: set() rewrites the run in doc.
  for (analysis::Json run : doc.at("runs").items()) {
    const fs::path rel = fs::path(run.at("path").string()).lexically_normal().lexically_relative(parent.lexically_normal());
    if (!rel.empty()) run.set("path", rel.generic_string());
  }
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) throw IoError(fmt::format("analyze: cannot create '{}' for {}: {}", parent.string(), out, ec.message()));
  analysis::write_json_file(out, doc);
  const auto& s = doc.at("sweep");
  const auto& b = s.at("beverloo");
  fmt::print("{}: {} runs; gamma = {}; z_c(0)/R = {}; Beverloo C = {}, k = {}\n", out, doc.at("runs").items().size(),
             value_and_error(s.at("gamma"), "mean", "error", 4), value_and_error(s.at("z_c0_over_R"), "mean", "error", 3),
             value_and_error(b, "C", "C_error", 3), value_and_error(b, "k", "k_error", 2));
  const auto warnings = doc.at("warnings").items().size();
  if (warnings > 0) fmt::print(stderr, "hourglass analyze: {} warning(s), also in {} (\"warnings\")\n", warnings, out);
}

void run_analyze(const AnalyzeOptions& opt) {
  // NaN is the library's "default" for these two: a NaN given on the command line is an error,
  // not silently the default. The other numbers are checked by analyze_sweep, by option name.
  if (opt.t_begin_given && !std::isfinite(opt.settings.t_begin))
    throw Error(fmt::format("analyze: --t-begin must be a finite time in s, got {}", opt.settings.t_begin));
  if (opt.acceleration_dt_given && !std::isfinite(opt.settings.acceleration_dt))
    throw Error(fmt::format("analyze: --acceleration-dt must be a positive, finite time in s, got {}",
                            opt.settings.acceleration_dt));
  std::vector<std::string> run_dirs, sweep_dirs;
  for (const auto& d : opt.dirs) {
    if (!fs::is_directory(d)) throw IoError(fmt::format("analyze: '{}' is not a directory", d));
    if (is_run(d)) run_dirs.push_back(d);
    else sweep_dirs.push_back(d);
  }
  if (!run_dirs.empty() && !sweep_dirs.empty())
    throw Error("analyze: give either run directories (one sweep) or sweep directories, not both");
  if (!sweep_dirs.empty()) {
    if (!opt.out.empty() && sweep_dirs.size() > 1)
      throw Error("analyze: --out names one file; with several sweep directories each gets DIR/analysis.json");
    for (const auto& d : sweep_dirs) {
      const auto runs = runs_of_sweep(d);
      if (runs.empty())
        throw IoError(fmt::format("analyze: '{}' holds no run directory (no run_info.json in it or its subdirectories)", d));
      analyze_to(runs, opt.out.empty() ? (fs::path(d) / "analysis.json").string() : opt.out, opt);
    }
    return;
  }
  const std::string out =
      opt.out.empty() ? (fs::absolute(run_dirs.front()).parent_path() / "analysis.json").string() : opt.out;
  analyze_to(run_dirs, out, opt);
}

}  // namespace

void add_analyze_command(CLI::App& app) {
  auto opt = std::make_shared<AnalyzeOptions>();
  auto* sub = app.add_subcommand("analyze", "CG maps, axial profiles, z_c dome, acceleration and gamma, v_c, flow rate "
                                            "and Beverloo fit of a sweep -> analysis.json (docs/analysis.md)");
  auto& s = opt->settings;
  sub->add_option("dirs", opt->dirs, "sweep directories (from 'hourglass sweep') or run directories of one sweep")
      ->required();
  sub->add_option("--out", opt->out, "output JSON (default: SWEEP/analysis.json, or next to the run directories)");
  sub->add_option("--blocks", s.blocks, "consecutive snapshot blocks behind every error bar [1]")
      ->check(CLI::Range(2, 1000))->capture_default_str();
  auto* t_begin = sub->add_option("--t-begin", s.t_begin, "start of the steady window [s, absolute] (default: t_open + snapshot_start)");
  sub->add_option("--max-snapshots", s.max_snapshots, "use at most this many snapshots per run (0: all)")
      ->check(CLI::Range(0, 100'000'000))  // a negative count would wrap to "all" silently
      ->capture_default_str();
  sub->add_option("--width", s.cg_width_rp, "CG Gaussian width w [particle radii]")
      ->check(CLI::Range(0.1, 20.0))->capture_default_str();
  sub->add_option("--cutoff", s.cg_cutoff, "CG kernel cut-off [w]")->check(CLI::Range(1.0, 10.0))->capture_default_str();
  sub->add_option("--spacing", s.grid_spacing_rp, "CG grid spacing [particle radii]")
      ->check(CLI::Range(0.05, 10.0))->capture_default_str();
  sub->add_option("--kinetic-stress", s.kinetic_stress, "V in the kinetic stress: local (Eq. 2) or mean_flow")
      ->check(CLI::IsMember({"local", "mean_flow"}))->capture_default_str();
  sub->add_option("--maxima-window", s.maxima_z_hi_over_R, "search the kinetic-pressure maximum up to this z/R [1]")
      ->check(CLI::Range(0.5, 20.0))->capture_default_str();
  sub->add_option("--gradient-band", s.contact_gradient_band_rp,
                  "axial contact-pressure gradient: average over r <= this [particle radii]")
      ->check(CLI::Range(0.0, 64.0))
      ->capture_default_str();
  sub->add_option("--gradient-z-lo", s.contact_gradient_z_lo_rp,
                  "axial contact-pressure gradient: lowest height fitted [particle radii]")
      ->check(CLI::Range(0.0, 64.0))
      ->capture_default_str();
  sub->add_option("--contact-integral", s.contact_integral,
                  "contact stress on the grid: exact, or nodes (point sources along each branch, ~1e-3, 4x faster)")
      ->check(CLI::IsMember({"exact", "nodes"}))
      ->capture_default_str();
  sub->add_option("--segment-order", s.segment_order, "points per branch of the contact integral (0: default, 6 exact / 3 nodes)")
      ->check(CLI::Range(0, 32))
      ->capture_default_str();
  auto* acceleration_dt =
      sub->add_option("--acceleration-dt", s.acceleration_dt, "snapshot separation of the acceleration [s] (default t_d/8)");
  sub->add_option("--maps-radius", s.maps_radius_rp, "write full maps for the run with R nearest this [particle radii]")
      ->capture_default_str();
  sub->add_flag("--maps-all", s.maps_for_all, "write full maps for every run");
  sub->add_option("--threads", s.threads, "OpenMP threads for the coarse-graining (0: default)")
      ->check(CLI::Range(0, 1024));
  sub->add_option("--source", s.source,
                  "fields and acceleration from: auto (a run's in-situ outputs when they fit these settings, else its "
                  "snapshots), snapshots, insitu")
      ->check(CLI::IsMember({"auto", "snapshots", "insitu"}))
      ->capture_default_str();
  sub->add_flag("--quiet", opt->quiet, "no progress messages");
  sub->callback([opt, t_begin, acceleration_dt] {
    opt->t_begin_given = t_begin->count() > 0;
    opt->acceleration_dt_given = acceleration_dt->count() > 0;
    run_analyze(*opt);
  });
}

}  // namespace hourglass::cli
