#include "hourglass/analysis/run_analysis.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include <fmt/format.h>

#include "hourglass/analysis/acceleration.hpp"
#include "hourglass/analysis/beverloo.hpp"
#include "hourglass/analysis/flow_rate.hpp"
#include "hourglass/analysis/insitu.hpp"
#include "hourglass/analysis/least_squares.hpp"
#include "hourglass/analysis/maxima.hpp"
#include "hourglass/analysis/ramp_fit.hpp"
#include "hourglass/analysis/statistics.hpp"
#include "hourglass/cg/accumulator.hpp"
#include "hourglass/core/error.hpp"
#include "hourglass/io/config.hpp"
#include "hourglass/io/snapshot_file.hpp"

namespace hourglass::analysis {
namespace {

namespace fs = std::filesystem;
const double kNaN = std::numeric_limits<double>::quiet_NaN();

struct RunInfo {
  std::string dir, name;
  bool slab = false;
  bool hopper = false;  // the cylinder on a cone that ends at the outlet, z = 0
  double cone_top = 0;  // hopper: z_c, where the cone meets the cylinder [m]
  double rp = 0, density = 0, mass = 0, g = 0, silo = 0, gap = 0, outlet = 0, dt = 0;
  double t_open = kNaN, t_end = kNaN, snapshot_start = 0, snapshot_interval = 0;
  std::string config_text;
  bool has_config = false;
  std::map<std::string, std::string> config_values;  // config.toml, key -> canonical value
  Json info;                                          // run_info.json as read
  double log_end = kNaN;                              // last time in discharge.csv
  std::vector<std::string> warnings;                  // for stderr and analysis.json
};

RunInfo read_run_info(const std::string& dir) {
  const std::string path = dir + "/run_info.json";
  if (!fs::exists(path)) throw IoError(dir + ": no run_info.json (not a run directory of 'hourglass run')");
  const Json j = read_json_file(path);
  RunInfo r;
  r.dir = dir;
  r.name = fs::path(dir).filename().string();
  if (r.name.empty()) r.name = fs::path(dir).parent_path().filename().string();
  try {
    const std::string geometry = j.at("geometry").string();
    if (geometry != "cylinder" && geometry != "slab" && geometry != "hopper")
      throw Error("geometry '" + geometry + "' is none of cylinder, slab and hopper");
    r.slab = geometry == "slab";
    r.hopper = geometry == "hopper";
    r.rp = j.at("particle_radius").number();
    r.density = j.at("particle_density").number();
    r.mass = j.number_or("particle_mass", kNaN);
    r.g = j.at("gravity").number();
    r.dt = j.at("dt").number();
    if (r.slab) {
      r.silo = j.at("silo_half_width").number();
      r.gap = j.at("slab_gap").number();
      r.outlet = j.at("outlet_half_width").number();
    } else {
      r.silo = j.at("silo_radius").number();
      r.outlet = j.at("outlet_radius").number();
      // The hopper's outlet is the cone's lower end, the plane z = 0, as the cylinder's orifice.
      if (r.hopper)
        r.cone_top = (r.silo - r.outlet) / std::tan(j.at("hopper_half_angle").number() * M_PI / 180.0);
    }
    r.t_open = j.number_or("t_open", kNaN);
    r.t_end = j.number_or("t_end", kNaN);
    r.snapshot_start = j.number_or("snapshot_start", 0.0);
    r.snapshot_interval = j.number_or("snapshot_interval", 0.0);
  } catch (const IoError&) {
    throw;
  } catch (const Error& e) {
    throw IoError(path + ": " + e.what());
  }
  if (!std::isfinite(r.t_open)) throw IoError(path + ": t_open is null: the outlet never opened (run unfinished?)");
  if (!(r.outlet > 0.0)) throw IoError(path + ": the outlet is closed (zero size); nothing to analyse");
  r.info = j;
  std::ifstream cfg(dir + "/config.toml");
  if (cfg) {
    std::stringstream s;
    s << cfg.rdbuf();
    r.config_text = s.str();
    r.config_values = ConfigFile::parse(r.config_text, dir + "/config.toml").values();
    r.has_config = true;
  } else {
    r.warnings.push_back("no config.toml: its run could be compared with the others through run_info.json only");
  }
  // Keys changed on resume (--allow-changed) are in run_info.json, not in config.toml.
  if (j.contains("config_changes") && j.at("config_changes").is_array())
    for (const auto& change : j.at("config_changes").items())
      r.config_values[change.at("key").string()] = change.at("after").string();
  // `hourglass run` records how it ended; a killed run still says "running".
  if (j.contains("status") && j.at("status").is_string() && j.at("status").string() != "finished")
    r.warnings.push_back(fmt::format("run_info.json says status '{}'{}: the run did not finish", j.at("status").string(),
                                     j.contains("error") && j.at("error").is_string() ? " (" + j.at("error").string() + ")" : ""));
  // Unfinished: the log of a finished run ends with a row at t_end (the run's discharge_time).
  const DischargeLog log = read_discharge_log(dir + "/discharge.csv");
  if (log.size() == 0) throw IoError(dir + "/discharge.csv: no rows (the run never logged)");
  r.log_end = log.time.back();
  if (std::isfinite(r.t_end) && r.log_end < r.t_end - 0.5 * r.dt)
    r.warnings.push_back(fmt::format("unfinished: discharge.csv ends at t = {:.6g} s, before the run's end t_end = "
                                     "{:.6g} s (run.discharge_time not reached; resume it to finish); analysed up to "
                                     "t = {:.6g} s", r.log_end, r.t_end, r.log_end));
  // A run of `hourglass sweep` gets its end marker when `hourglass run` exits 0.
  const fs::path parent = fs::absolute(dir).lexically_normal().parent_path();
  if (fs::exists(parent / "sweep.json") && !fs::exists(fs::path(dir) / ".sweep_done"))
    r.warnings.push_back("no end marker (.sweep_done): 'hourglass sweep' did not see this run finish");
  return r;
}

// Runs of one sweep may differ in the outlet size and the state they start from, nothing else.
// Throws Error naming every differing key and both values.
void check_one_sweep(const std::vector<RunInfo>& infos) {
  static const std::set<std::string> swept = {"outlet.radius", "outlet.half_width", "initial.state"};
  // run_info.json's record of the settings (a resume with other --set changes it, not config.toml).
  static const char* const info_keys[] = {"geometry", "hopper_half_angle", "particle_radius", "particle_density",
                                          "particle_mass", "gravity", "silo_radius", "silo_half_width", "slab_gap",
                                          "silo_height", "dt", "n_particles", "reinsertion", "snapshot_interval",
                                          "snapshot_start"};
  const RunInfo& a = infos.front();
  for (std::size_t k = 1; k < infos.size(); ++k) {
    const RunInfo& b = infos[k];
    std::vector<std::string> diffs;
    auto differ = [&](const std::string& key, const std::string* va, const std::string* vb) {
      if ((!va && !vb) || (va && vb && *va == *vb)) return;
      diffs.push_back(fmt::format("{} ({} in {}, {} in {})", key, va ? *va : "absent", a.dir, vb ? *vb : "absent", b.dir));
    };
    if (a.has_config && b.has_config) {
      std::set<std::string> keys;
      for (const auto& [key, v] : a.config_values) keys.insert(key);
      for (const auto& [key, v] : b.config_values) keys.insert(key);
      for (const auto& key : keys) {
        if (swept.count(key)) continue;
        const auto ia = a.config_values.find(key), ib = b.config_values.find(key);
        differ(key, ia == a.config_values.end() ? nullptr : &ia->second, ib == b.config_values.end() ? nullptr : &ib->second);
      }
    }
    if (diffs.empty())
      for (const char* key : info_keys) {
        const std::string va = a.info.contains(key) ? a.info.at(key).dump(-1) : std::string();
        const std::string vb = b.info.contains(key) ? b.info.at(key).dump(-1) : std::string();
        differ(std::string("run_info.json ") + key, a.info.contains(key) ? &va : nullptr, b.info.contains(key) ? &vb : nullptr);
      }
    if (!diffs.empty())
      throw Error(fmt::format("analyze: {} and {} are not runs of one sweep: they differ in {}; a sweep varies only the "
                              "outlet (outlet.radius / outlet.half_width) and initial.state",
                              a.dir, b.dir, fmt::join(diffs, ", ")));
  }
}

// Step number of a snapshot file name (snap_<12 digits>.h5).
std::int64_t step_of(const std::string& path) {
  static const std::regex pattern(R"(snap_(\d+)\.h5$)");
  std::smatch m;
  const std::string name = fs::path(path).filename().string();
  if (!std::regex_search(name, m, pattern)) throw IoError(path + ": not a snapshot file name (snap_<step>.h5)");
  return std::stoll(m[1].str());
}

// A field on the analysis grid, r-major [ir * nz + iz], for one block or the mean.
struct Grids {
  std::vector<double> r, z;
  bool slab = false;
  int nx = 0, nz = 0;  // CG grid points along axis 0 (r or x) and z
  int x_mid = 0;       // slab: index of x = 0
  std::vector<double> x;  // the coordinates along axis 0 (r, or the slab's whole x axis)
  // Where the grid's points lie in the coarse-grained field set: point (ix, iz) is field point
  // zi[iz] * src_nx + xi[ix] (the identity, or a part of the larger grid of in-situ fields).
  std::vector<std::size_t> xi, zi;
  std::size_t src_nx = 0;
};

std::vector<double> to_radial(const cg::FieldSet& fs_, const std::string& field, const std::string& comp,
                              const Grids& g) {
  const cg::Field& f = fs_.field(field);
  const std::size_t c = comp.empty() ? 0 : f.component(comp);
  const std::size_t nr = g.r.size(), nz = g.z.size();
  std::vector<double> out(nr * nz);
  for (std::size_t iz = 0; iz < nz; ++iz)
    for (std::size_t ir = 0; ir < nr; ++ir) {
      auto at = [&](std::size_t ix) { return f.at(g.zi[iz] * g.src_nx + g.xi[ix], c); };
      double v;
      if (!g.slab) {
        v = at(ir);
      } else {
        // Fold the plane about the slit centre: r = |x|; a vector's x component changes sign.
        const std::size_t right = static_cast<std::size_t>(g.x_mid) + ir, left = static_cast<std::size_t>(g.x_mid) - ir;
        const double sign = comp == "x" ? -1.0 : 1.0;
        v = 0.5 * (at(right) + sign * at(left));
      }
      out[ir * nz + iz] = v;
    }
  return out;
}

struct BlockFields {
  std::size_t snapshots = 0;
  std::vector<double> density, solid_fraction, momentum_z, contact_pressure, kinetic_pressure;
};

BlockFields block_fields(const cg::FieldSet& result, const Grids& grid, const AnalysisSettings& st, bool contacts) {
  BlockFields bf;
  bf.snapshots = result.snapshots;
  bf.density = to_radial(result, "density", "", grid);
  bf.solid_fraction = to_radial(result, "solid_fraction", "", grid);
  bf.momentum_z = to_radial(result, "momentum_density", "z", grid);
  bf.kinetic_pressure =
      to_radial(result, st.kinetic_stress == "mean_flow" ? "kinetic_pressure_mean_flow" : "kinetic_pressure", "", grid);
  bf.contact_pressure = contacts ? to_radial(result, "contact_pressure", "", grid)
                                 : std::vector<double>(grid.r.size() * grid.z.size(), kNaN);
  return bf;
}

// What the per-run analysis takes from the snapshots or the in-situ outputs.
struct Sampled {
  std::vector<BlockFields> blocks;
  AxialAccelerationAccumulator acceleration;
  std::size_t snapshots = 0;
  bool contacts = true;
};

// The index in `ax` of each of `coords`, each matched to 1e-6 of the spacing h; empty when one
// is not on the axis.
std::vector<std::size_t> match_axis(const cg::Axis& ax, const std::vector<double>& coords, double h) {
  std::vector<std::size_t> idx;
  const double sp = ax.spacing();
  for (double x : coords) {
    const double k = sp > 0 ? std::round((x - ax.lo) / sp) : 0.0;
    if (k < 0 || k >= ax.n || std::abs(ax.at(static_cast<int>(k)) - x) > 1e-6 * h) return {};
    idx.push_back(static_cast<std::size_t>(k));
  }
  return idx;
}

bool close(double a, double b) { return std::abs(a - b) <= 1e-9 * std::max(std::abs(a), std::abs(b)); }

// Why the in-situ outputs cannot stand in for the snapshots under these settings ("" if they
// can); fills the grid's map into the in-situ fields.
std::string insitu_mismatch(const InSituOutputs& in, const AnalysisSettings& st, const cg::Settings& want,
                            const AxialBinning& bins, double dt_s, Grids& grid) {
  if (!in.complete)
    return fmt::format("the sampling is incomplete ({} of {} snapshots: the run is unfinished)", in.snapshots, in.planned);
  if (!in.has_cg) return "the run sampled no CG fields ([cg])";
  if (!in.has_acceleration) return "the run sampled no acceleration ([acceleration])";
  if (in.blocks != st.blocks) return fmt::format("its fields are in {} blocks (cg.statistics.blocks), --blocks is {}", in.blocks, st.blocks);
  if (in.acceleration_blocks.size() != st.blocks)
    return fmt::format("its acceleration is in {} blocks (acceleration.blocks), --blocks is {}", in.acceleration_blocks.size(), st.blocks);
  if (std::isfinite(st.t_begin)) return "--t-begin is given (in-situ sampling starts at output.snapshot_start)";
  if (st.max_snapshots > 0 && st.max_snapshots < in.snapshots) return "--max-snapshots is given";
  if (in.cg_blocks.empty()) return "no block fields";
  const cg::Settings& s = in.cg_blocks.front().settings;
  const cg::GridSpec& g = s.grid;
  if (s.kernel != want.kernel || !close(s.width, want.width) || !close(s.cutoff, want.cutoff))
    return fmt::format("its kernel is {} w = {:g} m, c = {:g}; the analysis wants {} w = {:g} m, c = {:g} (--width, --cutoff)",
                       cg::to_string(s.kernel), s.width, s.cutoff, cg::to_string(want.kernel), want.width, want.cutoff);
  if (s.contact_integral != want.contact_integral || s.segment_order != want.segment_order)
    return fmt::format("its contact integral is {} order {}; the analysis wants {} order {}", cg::to_string(s.contact_integral),
                       s.segment_order, cg::to_string(want.contact_integral), want.segment_order);
  if (!s.fields.momentum || !s.fields.kinetic_stress) return "it lacks the momentum or kinetic stress (cg.fields)";
  const bool kind_ok = grid.slab ? g.kind == cg::GridKind::planar && g.plane == cg::Plane::xz
                                 : g.kind == cg::GridKind::axisymmetric && g.axis_x == 0.0 && g.axis_y == 0.0;
  if (!kind_ok) return grid.slab ? "its grid is not planar in x-z" : "its grid is not axisymmetric about the silo axis";
  const double h = grid.z.size() > 1 ? grid.z[1] - grid.z[0] : 1.0;
  grid.xi = match_axis(g.axes[0], grid.x, h);
  grid.zi = match_axis(g.axes[1], grid.z, h);
  if (grid.xi.empty() || grid.zi.empty())
    return fmt::format("its grid ({} {:g}..{:g} m, z {:g}..{:g} m, spacings {:g} / {:g} m) does not hold the analysis grid "
                       "({} {:g}..{:g} m, z 0..{:g} m every {:g} m; the column is {:g} m high)",
                       grid.slab ? "x" : "r", g.axes[0].lo, g.axes[0].hi, g.axes[1].lo, g.axes[1].hi, g.axes[0].spacing(),
                       g.axes[1].spacing(), grid.slab ? "x" : "r", grid.x.front(), grid.x.back(), grid.z.back(), h,
                       grid.z.back());
  grid.src_nx = static_cast<std::size_t>(g.axes[0].n);
  const AxialBinning& b = in.binning;
  if (b.dim != bins.dim || !close(b.bin_width, bins.bin_width) || b.z_bottom != 0.0 || b.axis_x != 0.0 || b.axis_y != 0.0 ||
      b.n_bins < bins.n_bins)
    return fmt::format("its acceleration bins ({} of {:g} m) are not the analysis bins ({} of {:g} m)", b.n_bins, b.bin_width,
                       bins.n_bins, bins.bin_width);
  if (!close(in.acceleration_dt, dt_s))
    return fmt::format("its acceleration pairs are {:g} s apart, the analysis wants {:g} s (--acceleration-dt)",
                       in.acceleration_dt, dt_s);
  return "";
}

struct Combined {
  std::vector<double> mean, error;
};

// Snapshot-weighted mean over blocks and the standard error from their scatter.
Combined combine(const std::vector<BlockFields>& blocks, std::vector<double> BlockFields::*member) {
  const std::size_t n = (blocks.front().*member).size();
  Combined c{std::vector<double>(n, 0.0), std::vector<double>(n, kNaN)};
  double total = 0;
  for (const auto& b : blocks) total += static_cast<double>(b.snapshots);
  for (const auto& b : blocks)
    for (std::size_t k = 0; k < n; ++k) c.mean[k] += (b.*member)[k] * static_cast<double>(b.snapshots) / total;
  if (blocks.size() >= 2) {
    const double nb = static_cast<double>(blocks.size());
    for (std::size_t k = 0; k < n; ++k) {
      double m = 0, s = 0;
      for (const auto& b : blocks) m += (b.*member)[k] / nb;
      for (const auto& b : blocks) s += ((b.*member)[k] - m) * ((b.*member)[k] - m);
      c.error[k] = std::sqrt(s / (nb - 1.0) / nb);
    }
  }
  return c;
}

std::vector<double> column0(const std::vector<double>& field, std::size_t nz) {
  return std::vector<double>(field.begin(), field.begin() + static_cast<std::ptrdiff_t>(nz));
}

Json map_2d(const std::vector<double>& field, std::size_t nr, std::size_t nz) {
  Json rows = Json::array();
  for (std::size_t ir = 0; ir < nr; ++ir)
    rows.push_back(Json(std::vector<double>(field.begin() + static_cast<std::ptrdiff_t>(ir * nz),
                                            field.begin() + static_cast<std::ptrdiff_t>((ir + 1) * nz))));
  return rows;
}

Json fit_json(const DomeFit& d) {
  Json j = Json::object();
  j.set("a", d.a);
  j.set("a_error", d.a_error);
  j.set("b", d.b);
  j.set("b_error", d.b_error);
  j.set("covariance_ab", d.covariance_ab);
  j.set("reduced_chi2", d.reduced_chi2);
  j.set("points", static_cast<double>(d.points));
  return j;
}

// Streams the snapshots through one CG accumulator per block, and their pairs through the
// acceleration bins.
Sampled sample_snapshots(const std::vector<std::string>& files, cg::Settings cgs, const Grids& grid,
                         const AnalysisSettings& st, std::size_t nb, double dt_s, const AxialBinning& bins,
                         const std::string& name, const ProgressFn& progress) {
  Sampled out{{}, AxialAccelerationAccumulator(bins), files.size(), true};
  SnapshotPairing pairing(dt_s);
  std::size_t next_file = 0;
  for (std::size_t b = 0; b < nb; ++b) {
    const std::size_t end = (b + 1) * files.size() / nb;
    std::unique_ptr<cg::Accumulator> acc;
    for (; next_file < end; ++next_file) {
      Snapshot snap = read_snapshot_file(files[next_file]);
      if (!acc) {
        if (next_file == 0) out.contacts = snap.has_contacts;
        cgs.fields.contact_stress = out.contacts;
        acc = std::make_unique<cg::Accumulator>(cgs);
      }
      if (out.contacts && !snap.has_contacts)
        throw IoError(files[next_file] + ": snapshot without contacts in a run whose first snapshot has them");
      acc->add(snap);
      // Acceleration: pair with the earlier snapshot closest to dt_s before this one.
      if (const auto* partner = pairing.partner(snap.time))
        out.acceleration.add_pair(partner->id, partner->position, partner->velocity, snap.id, snap.position,
                                  snap.velocity, snap.time - partner->time);
      pairing.keep({snap.time, std::move(snap.id), std::move(snap.position), std::move(snap.velocity)});
      if (progress && (next_file + 1) % 10 == 0)
        progress(name + ": " + std::to_string(next_file + 1) + "/" + std::to_string(files.size()) + " snapshots");
    }
    out.blocks.push_back(block_fields(acc->result(), grid, st, out.contacts));
  }
  return out;
}

struct SweepContext {
  double outlet_max = 0;
  double gradient_lo = 0, gradient_hi = 0;  // window of the contact-pressure gradient [m]
};

// A number analyze could not compute: null in the JSON with a `failure` string beside it, and the
// same reason in the run's warnings.
void explain(Json& obj, const std::string& what, const std::string& why, std::vector<std::string>& warnings) {
  obj.set("failure", why);
  warnings.push_back(what + ": " + why);
}

Json analyze_run(const RunInfo& info, const AnalysisSettings& st, const SweepContext& ctx, bool with_maps,
                 const ProgressFn& progress) {
  const double rp = info.rp, R = info.outlet, g = info.g;
  const std::string where = info.dir;
  std::vector<std::string> warnings = info.warnings;
  // --- the discharge log and the steady window
  const DischargeLog log = read_discharge_log(info.dir + "/discharge.csv");
  const double t_begin = std::isfinite(st.t_begin) ? st.t_begin : info.t_open + info.snapshot_start;
  const double t_end = std::isfinite(info.t_end) ? std::min(info.t_end, log.time.back()) : log.time.back();
  const FlowRate flow = steady_flow_rate(log.time, log.discharged_mass, t_begin, t_end, st.blocks);
  double column = 0;
  std::size_t column_n = 0;
  for (std::size_t k = 0; k < log.size(); ++k)
    if (log.time[k] >= t_begin && log.time[k] <= t_end) column += log.column_height[k], ++column_n;
  column = column_n ? column / static_cast<double>(column_n) : log.column_height.back();

  // --- snapshots in the window
  std::vector<std::string> files;
  for (const auto& f : list_snapshot_files(info.dir)) {
    const double t = static_cast<double>(step_of(f)) * info.dt;
    if (t >= t_begin - 0.5 * info.dt && t <= t_end + 0.5 * info.dt) files.push_back(f);
  }
  if (st.max_snapshots > 0 && files.size() > st.max_snapshots) files.resize(st.max_snapshots);
  const std::size_t nb = st.blocks;

  // --- grid
  const double h = st.grid_spacing_rp * rp;
  const double z_top = std::max(column, 4.0 * h);
  Grids grid;
  grid.slab = info.slab;
  cg::Settings cgs;
  cgs.kernel = cg::KernelKind::gaussian;
  cgs.width = st.cg_width_rp * rp;
  cgs.cutoff = st.cg_cutoff;
  cgs.threads = st.threads;
  cgs.block_size = 1;
  if (st.contact_integral == "nodes") {
    cgs.contact_integral = cg::ContactIntegral::nodes;
    cgs.segment_order = 3;
  }
  if (st.segment_order > 0) cgs.segment_order = st.segment_order;
  const cg::Axis z_axis = cg::Axis::with_spacing(0.0, z_top, h);
  if (!info.slab) {
    const cg::Axis r_axis = cg::Axis::with_spacing(0.0, info.silo, h);
    cgs.grid = cg::GridSpec::axisymmetric(r_axis, z_axis);
    grid.nx = r_axis.n;
    for (int k = 0; k < r_axis.n; ++k) grid.r.push_back(r_axis.at(k));
    grid.x = grid.r;
  } else {
    // Only the outlet region and the bulk above it matter; the slab can be far wider.
    const double reach = std::min(info.silo, std::max(4.0 * ctx.outlet_max, 32.0 * rp));
    const double half = std::floor(reach / h) * h;
    const cg::Axis x_axis = cg::Axis::with_spacing(-half, half, h);
    cgs.grid = cg::GridSpec::planar(cg::Plane::xz, x_axis, z_axis);
    grid.nx = x_axis.n;
    grid.x_mid = x_axis.n / 2;
    for (int k = grid.x_mid; k < x_axis.n; ++k) grid.r.push_back(x_axis.at(k) - x_axis.at(grid.x_mid));
    for (int k = 0; k < x_axis.n; ++k) grid.x.push_back(x_axis.at(k));
  }
  grid.nz = z_axis.n;
  for (int k = 0; k < z_axis.n; ++k) grid.z.push_back(z_axis.at(k));
  const std::size_t nr = grid.r.size(), nz = grid.z.size();

  // --- acceleration bins
  const double t_d = std::sqrt(2.0 * 2.0 * rp / g);
  const double dt_s = std::isfinite(st.acceleration_dt) ? st.acceleration_dt : t_d / 8.0;
  AxialBinning bins;
  bins.bin_width = st.acceleration_bin_rp * rp;
  bins.n_bins = static_cast<std::size_t>(std::ceil(st.acceleration_height_over_R * R / bins.bin_width));
  bins.dim = info.slab ? 2 : 3;
  // --- the source: in-situ outputs (insitu/, when they fit these settings) or the snapshots
  Sampled sampled{{}, AxialAccelerationAccumulator(bins), 0, true};
  std::string insitu_why = "the run has no in-situ outputs (insitu/insitu.json)";
  bool insitu = false;
  if (st.source != "snapshots" && has_insitu_outputs(info.dir)) {
    const InSituOutputs in = read_insitu_outputs(info.dir);
    Grids mapped = grid;
    insitu_why = insitu_mismatch(in, st, cgs, bins, dt_s, mapped);
    insitu = insitu_why.empty();
    if (insitu) {
      sampled.contacts = in.cg_blocks.front().has("contact_pressure");
      for (const auto& f : in.cg_blocks) sampled.blocks.push_back(block_fields(f, mapped, st, sampled.contacts));
      sampled.acceleration.restore(in.acceleration);
      sampled.snapshots = in.snapshots;
    }
  }
  if (st.source == "insitu" && !insitu) throw Error(where + ": --source insitu: " + insitu_why);
  if (progress)
    progress(info.name + (insitu ? ": from the in-situ outputs" + std::string(files.empty() ? "" : " (snapshots present too; --source snapshots to use them)")
                                 : ": from the snapshots" + (has_insitu_outputs(info.dir) ? " (in-situ outputs not used: " + insitu_why + ")" : "")));
  if (!insitu) {
    if (files.size() < std::max<std::size_t>(2, nb))
      throw Error(where + ": " + std::to_string(files.size()) + " snapshots in the steady window [" +
                  std::to_string(t_begin) + ", " + std::to_string(t_end) + "] s; need at least " +
                  std::to_string(std::max<std::size_t>(2, nb)) + " (one per block)" +
                  (has_insitu_outputs(info.dir) ? "; in-situ outputs not used: " + insitu_why : ""));
    grid.src_nx = static_cast<std::size_t>(grid.nx);
    for (int k = 0; k < grid.nx; ++k) grid.xi.push_back(static_cast<std::size_t>(k));
    for (int k = 0; k < grid.nz; ++k) grid.zi.push_back(static_cast<std::size_t>(k));
    sampled = sample_snapshots(files, cgs, grid, st, nb, dt_s, bins, info.name, progress);
  }
  const std::vector<BlockFields>& blocks = sampled.blocks;
  const bool contacts = sampled.contacts;
  const AxialAccelerationAccumulator& acceleration = sampled.acceleration;

  const Combined density = combine(blocks, &BlockFields::density);
  const Combined solid = combine(blocks, &BlockFields::solid_fraction);
  const Combined momentum = combine(blocks, &BlockFields::momentum_z);
  const Combined contact = combine(blocks, &BlockFields::contact_pressure);
  const Combined kinetic = combine(blocks, &BlockFields::kinetic_pressure);
  std::vector<double> velocity_z(nr * nz, kNaN);
  for (std::size_t k = 0; k < velocity_z.size(); ++k)
    if (density.mean[k] > 0) velocity_z[k] = momentum.mean[k] / density.mean[k];

  Json run = Json::object();
  run.set("directory", info.name);
  run.set("path", fs::absolute(info.dir).string());
  run.set("outlet_radius", R);
  run.set("outlet_radius_rp", R / rp);
  run.set("config", info.config_text);
  run.set("n_snapshots", static_cast<double>(sampled.snapshots));
  run.set("source", insitu ? "insitu" : "snapshots");
  run.set("steady_window", Json(std::vector<double>{t_begin, t_end}));
  run.set("column_height", column);

  Json fl = Json::object();
  fl.set("value", flow.rate);
  fl.set("error", flow.error);
  fl.set("regression_error", flow.regression_error);
  fl.set("t_begin", flow.t_begin);
  fl.set("t_end", flow.t_end);
  fl.set("block_rates", Json(flow.block_rates));
  if (!std::isfinite(flow.rate) || !std::isfinite(flow.error))
    explain(fl, "flow_rate", fmt::format("too few discharge.csv rows in the steady window [{:.6g}, {:.6g}] s for a rate "
                                         "and its block error", t_begin, t_end), warnings);
  run.set("flow_rate", fl);

  // --- bulk density: away from the walls, the outlet region and the free surface
  {
    const double r_hi = info.silo - 4.0 * rp;
    double z_lo = 3.0 * R, z_hi = column - 6.0 * rp;
    if (z_hi - z_lo < 4.0 * rp) z_lo = 0.5 * column;
    // A hopper's bulk is the cylinder above the cone (within the cone the walls close in).
    if (info.hopper) z_lo = std::max(z_lo, info.cone_top + 2.0 * rp);
    std::vector<double> per_block;
    for (const auto& b : blocks) {
      double sum = 0, weight = 0;
      for (std::size_t ir = 0; ir < nr; ++ir)
        for (std::size_t iz = 0; iz < nz; ++iz) {
          if (grid.r[ir] > r_hi || grid.z[iz] < z_lo || grid.z[iz] > z_hi) continue;
          // Ring area in 3D; the folded slab weighs every |x| the same.
          const double w = info.slab ? 1.0 : std::max(grid.r[ir], 0.25 * h);
          sum += w * b.density[ir * nz + iz];
          weight += w;
        }
      per_block.push_back(weight > 0 ? sum / weight : kNaN);
    }
    const auto m = mean_with_error(per_block);
    // A slab's 2D density is per area of the plane; per volume it is that over the gap.
    const double to_volume = info.slab ? 1.0 / info.gap : 1.0;
    Json bulk = Json::object();
    bulk.set("value", m.mean * to_volume);
    bulk.set("error", m.error * to_volume);
    bulk.set("solid_fraction", m.mean * to_volume / info.density);
    bulk.set("z_window", Json(std::vector<double>{z_lo, z_hi}));
    if (!std::isfinite(m.mean) || !std::isfinite(m.error))
      explain(bulk, "bulk_density", "no grid point in the bulk window (column too short or too narrow)", warnings);
    run.set("bulk_density", bulk);
  }

  // --- axial profiles at r = 0
  Json axial = Json::object();
  axial.set("z", Json(grid.z));
  axial.set("contact_pressure", Json(column0(contact.mean, nz)));
  axial.set("contact_pressure_error", Json(column0(contact.error, nz)));
  axial.set("kinetic_pressure", Json(column0(kinetic.mean, nz)));
  axial.set("kinetic_pressure_error", Json(column0(kinetic.error, nz)));
  axial.set("velocity_z", Json(column0(velocity_z, nz)));
  axial.set("solid_fraction", Json(column0(solid.mean, nz)));
  axial.set("solid_fraction_error", Json(column0(solid.error, nz)));
  {
    // Velocity errors from the blocks' own velocities.
    std::vector<double> v_err(nz, kNaN);
    if (nb >= 2)
      for (std::size_t iz = 0; iz < nz; ++iz) {
        std::vector<double> vs;
        for (const auto& b : blocks)
          if (b.density[iz] > 0) vs.push_back(b.momentum_z[iz] / b.density[iz]);
        v_err[iz] = mean_with_error(vs).error;
      }
    axial.set("velocity_z_error", Json(v_err));
  }
  run.set("axial", axial);

  // --- contact-pressure gradient near the axis. The profile is averaged over the central band
  // r <= contact_gradient_band (ring-area weights; the folded slab weighs every |x| alike), which
  // holds several grains per height where the r = 0 line holds about two, and fitted with the
  // ramp-plateau model (ramp_fit.hpp) over [contact_gradient_z_lo, column - 8 r_p]: the break is
  // chosen on the mean profile, the gradient fitted per block at that break (its error from their
  // scatter). The straight line over the sweep's common window is kept as `fixed_window`.
  {
    const double band = st.contact_gradient_band_rp * rp;
    std::vector<double> weight(nr, 0.0);
    for (std::size_t ir = 0; ir < nr; ++ir)
      if (grid.r[ir] <= band + 1e-9 * h) weight[ir] = info.slab ? 1.0 : std::max(grid.r[ir], 0.25 * h);
    double weight_total = 0;
    for (double w : weight) weight_total += w;
    auto band_profile = [&](const std::vector<double>& field) {
      std::vector<double> out(nz, 0.0);
      for (std::size_t ir = 0; ir < nr; ++ir)
        if (weight[ir] > 0)
          for (std::size_t iz = 0; iz < nz; ++iz) out[iz] += weight[ir] / weight_total * field[ir * nz + iz];
      return out;
    };
    Json grad = Json::object();
    grad.set("model", "ramp-plateau p = a + G min(z, z_b), band-averaged");
    grad.set("band_r_max", band);
    const double z_lo = st.contact_gradient_z_lo_rp * rp, z_hi = column - 8.0 * rp;
    grad.set("z_window", Json(std::vector<double>{z_lo, z_hi}));
    std::vector<double> slopes;
    double break_z = kNaN;
    std::vector<double> mean_band(nz, 0.0);
    std::vector<std::vector<double>> block_band;
    if (contacts) {
      double total = 0;
      for (const auto& b : blocks) total += static_cast<double>(b.snapshots);
      for (const auto& b : blocks) {
        block_band.push_back(band_profile(b.contact_pressure));
        for (std::size_t iz = 0; iz < nz; ++iz) mean_band[iz] += block_band.back()[iz] * static_cast<double>(b.snapshots) / total;
      }
      std::vector<double> zs, ps, cands;
      for (std::size_t iz = 0; iz < nz; ++iz)
        if (grid.z[iz] >= z_lo && grid.z[iz] <= z_hi) {
          zs.push_back(grid.z[iz]);
          ps.push_back(mean_band[iz]);
          if (grid.z[iz] >= z_lo + 4.0 * rp && grid.z[iz] <= z_hi - 4.0 * rp) cands.push_back(grid.z[iz]);
        }
      try {
        // A column too short for a break candidate gets a straight line over the window
        // (the break beyond the data); the model string says which.
        if (cands.empty()) {
          break_z = std::numeric_limits<double>::infinity();
          grad.set("model", "straight line (column too short for the ramp-plateau fit), band-averaged");
        } else {
          break_z = ramp_plateau_fit(zs, ps, cands).break_x;
        }
        for (const auto& bb : block_band) {
          std::vector<double> pb;
          for (std::size_t iz = 0; iz < nz; ++iz)
            if (grid.z[iz] >= z_lo && grid.z[iz] <= z_hi) pb.push_back(bb[iz]);
          slopes.push_back(ramp_fit_at(zs, pb, break_z).gradient);
        }
      } catch (const Error& e) {
        slopes.clear();  // column too short for the model: reported as null
        explain(grad, "contact_pressure_gradient", std::string("the ramp-plateau fit failed: ") + e.what(), warnings);
      }
    } else {
      grad.set("failure", "the snapshots hold no contacts (output.snapshot_contacts = false)");
    }
    const auto m = mean_with_error(slopes);
    grad.set("value", slopes.empty() ? kNaN : m.mean);
    grad.set("error", slopes.empty() ? kNaN : m.error);
    grad.set("break_z", std::isfinite(break_z) ? break_z : kNaN);
    grad.set("block_values", Json(slopes));
    {
      // The plain straight line over the common window, on the r = 0 profile.
      const double f_lo = ctx.gradient_lo, f_hi = std::min(ctx.gradient_hi, column - 4.0 * rp);
      std::vector<double> fs;
      if (contacts && f_hi > f_lo + 2 * h)
        for (const auto& b : blocks) {
          std::vector<double> zs, ps;
          for (std::size_t iz = 0; iz < nz; ++iz)
            if (grid.z[iz] >= f_lo && grid.z[iz] <= f_hi) zs.push_back(grid.z[iz]), ps.push_back(b.contact_pressure[iz]);
          if (zs.size() >= 3) fs.push_back(straight_line_fit(zs, ps).parameters[1]);
        }
      const auto fm = mean_with_error(fs);
      Json fixed = Json::object();
      fixed.set("z_window", Json(std::vector<double>{f_lo, f_hi}));
      fixed.set("value", fs.empty() ? kNaN : fm.mean);
      fixed.set("error", fs.empty() ? kNaN : fm.error);
      grad.set("fixed_window", fixed);
    }
    run.set("contact_pressure_gradient", grad);
    if (contacts) {
      Json bp = Json::object();
      bp.set("r_max", band);
      bp.set("z", Json(grid.z));
      bp.set("mean", Json(mean_band));
      std::vector<double> err(nz, kNaN);
      if (block_band.size() >= 2)
        for (std::size_t iz = 0; iz < nz; ++iz) {
          std::vector<double> v;
          for (const auto& bb : block_band) v.push_back(bb[iz]);
          err[iz] = mean_with_error(v).error;
        }
      bp.set("error", Json(err));
      run.set("contact_pressure_band", bp);
    }
  }

  // --- kinetic-pressure maxima z_c(r) and this run's dome
  {
    RadialField mean_field{grid.r, grid.z, kinetic.mean, {}};
    std::vector<RadialField> block_fields;
    for (const auto& b : blocks) block_fields.push_back({grid.r, grid.z, b.kinetic_pressure, {}});
    // Grains landing on the free surface raise the kinetic pressure there too: keep clear of it.
    const double z_lo = st.maxima_z_lo_over_R * R, z_hi = std::min(st.maxima_z_hi_over_R * R, column - 8.0 * rp);
    const MaximumLocus locus = maximum_locus_with_blocks(mean_field, block_fields, z_lo, z_hi, st.locus_r_max_over_R * R);
    Json zc = Json::object();
    zc.set("r", Json(locus.r));
    zc.set("z", Json(locus.z));
    zc.set("error", Json(locus.z_error));
    zc.set("value", Json(locus.value));
    zc.set("z_window", Json(std::vector<double>{z_lo, z_hi}));
    run.set("z_c", zc);
    Json km = Json::object();
    const bool on_axis = !locus.r.empty() && locus.r.front() == 0.0;
    km.set("z", on_axis ? locus.z.front() : kNaN);
    km.set("error", on_axis ? locus.z_error.front() : kNaN);
    km.set("z_over_R", on_axis ? locus.z.front() / R : kNaN);
    km.set("z_over_R_error", on_axis ? locus.z_error.front() / R : kNaN);
    km.set("value", on_axis ? locus.value.front() : kNaN);
    if (!on_axis)
      explain(km, "kinetic_pressure_maximum",
              fmt::format("the kinetic pressure on the axis has no interior maximum for {:.4g} m <= z <= {:.4g} m", z_lo, z_hi),
              warnings);
    run.set("kinetic_pressure_maximum", km);
    std::vector<double> x, y, s;
    for (std::size_t k = 0; k < locus.r.size(); ++k) {
      x.push_back(locus.r[k] / R);
      y.push_back(locus.z[k] / R);
      s.push_back(locus.z_error[k] / R);
    }
    std::size_t inside = 0;
    for (double v : x) inside += v <= st.dome_x_max ? 1 : 0;
    if (inside >= 3) run.set("dome", fit_json(fit_dome(x, y, s, st.dome_x_max)));
  }

  // --- acceleration and gamma
  const AccelerationProfile prof = acceleration.profile();
  std::vector<double> h_over_R, f, sf;
  Json acc = Json::object();
  {
    std::vector<double> a_over_g, err, count;
    for (std::size_t b = 0; b < prof.z.size(); ++b) {
      a_over_g.push_back(prof.mean[b] / g);
      err.push_back(prof.error[b] / g);
      count.push_back(static_cast<double>(prof.count[b]));
      h_over_R.push_back(prof.z[b] / R);
    }
    acc.set("z", Json(prof.z));
    acc.set("a_over_g", Json(a_over_g));
    acc.set("error", Json(err));
    acc.set("count", Json(count));
    acc.set("speed", Json(prof.speed));
    acc.set("speed_error", Json(prof.speed_error));
    acc.set("pairs", static_cast<double>(acceleration.pairs()));
    acc.set("rejected", static_cast<double>(acceleration.rejected()));
    acc.set("dt", dt_s);
    f = a_over_g;
    sf = err;
  }
  run.set("n_acceleration_pairs", static_cast<double>(acceleration.pairs()));
  run.set("acceleration", acc);
  Json gam = Json::object();
  double gamma = kNaN, gamma_err = kNaN;
  try {
    GammaOptions go;
    go.n_sigma = st.gamma_n_sigma;
    go.consecutive = st.gamma_consecutive;
    const GammaResult gr = integrate_gamma(h_over_R, f, sf, go);
    gamma = gr.gamma;
    gamma_err = gr.error;
    gam.set("h_cut", gr.h_cut);
    gam.set("bins_used", static_cast<double>(gr.bins_used));
    gam.set("tail_beyond_cut", gr.tail_beyond_cut);
  } catch (const Error& e) {
    std::string why = e.what();
    if (acceleration.pairs() == 0) {
      // The usual cause: snapshots written further apart than the acceleration step.
      std::vector<double> gaps;
      for (std::size_t k = 1; k < files.size(); ++k)
        gaps.push_back(static_cast<double>(step_of(files[k]) - step_of(files[k - 1])) * info.dt);
      std::sort(gaps.begin(), gaps.end());
      const double gap = gaps.empty() ? info.snapshot_interval : gaps[gaps.size() / 2];
      why = fmt::format("no snapshot pair is {:.4g} s apart (the acceleration step, within 10%): the snapshots are "
                        "{:.4g} s apart; write snapshots at most {:.4g} s apart (output.snapshot_interval) or give "
                        "--acceleration-dt {:.4g}",
                        dt_s, gap, dt_s, gap);
    }
    explain(gam, "gamma", why, warnings);
  }
  gam.set("value", gamma);
  gam.set("error", gamma_err);
  // The same integral over every bin (no cut), and the kinetic-energy side of v dv = g R F dh from
  // the bins' speeds: the two estimators of gamma side by side (docs/gamma.md).
  {
    Json full = Json::object();
    try {
      GammaOptions all_bins;
      all_bins.consecutive = h_over_R.size() + 1;
      const GammaResult gr = integrate_gamma(h_over_R, f, sf, all_bins);
      full.set("value", gr.gamma);
      full.set("error", gr.error);
      full.set("h_top", gr.h_cut);
    } catch (const Error& e) {
      full.set("value", kNaN);
      full.set("error", kNaN);
      full.set("h_top", kNaN);
      explain(full, "gamma.full_range", e.what(), warnings);
    }
    gam.set("full_range", full);
    Json ke = Json::object();
    try {
      const SpeedIdentity id = gamma_from_axis_speeds(prof, g, R, 0.0);
      ke.set("value", id.gamma);
      ke.set("error", id.error);
      ke.set("u_outlet", id.u_outlet);
      ke.set("u_outlet_error", id.u_outlet_error);
      ke.set("u_top", id.u_top);
      ke.set("u_top_error", id.u_top_error);
      ke.set("h_top", id.h_top);
    } catch (const Error& e) {
      for (const char* k : {"value", "error", "u_outlet", "u_outlet_error", "u_top", "u_top_error", "h_top"}) ke.set(k, kNaN);
      explain(ke, "gamma.speed_identity", e.what(), warnings);
    }
    gam.set("speed_identity", ke);
  }
  run.set("gamma", gam);

  // --- outlet velocity at (r, z) = (0, 0) against sqrt(2 gamma g R)
  {
    Json ov = Json::object();
    const double measured = -velocity_z[0];
    std::vector<double> vs;
    for (const auto& b : blocks)
      if (b.density[0] > 0) vs.push_back(-b.momentum_z[0] / b.density[0]);
    const double err = mean_with_error(vs).error;
    ov.set("measured", measured);
    ov.set("error", err);
    if (std::isfinite(gamma) && gamma > 0) {
      const auto p = predicted_outlet_velocity(gamma, std::isfinite(gamma_err) ? gamma_err : 0.0, g, R);
      ov.set("predicted", p.v);
      ov.set("predicted_error", p.error);
      ov.set("ratio", measured / p.v);
      ov.set("ratio_error", measured / p.v * std::hypot(err / measured, p.error / p.v));
    } else {
      ov.set("predicted", kNaN);
      ov.set("predicted_error", kNaN);
      ov.set("ratio", kNaN);
      ov.set("ratio_error", kNaN);
      explain(ov, "outlet_velocity.predicted", std::isfinite(gamma) ? fmt::format("gamma = {:g} is not positive", gamma)
                                                                    : "no gamma (see gamma.failure)", warnings);
    }
    if (!std::isfinite(measured)) explain(ov, "outlet_velocity.measured", "no mass reaches the outlet centre (r, z) = (0, 0)", warnings);
    run.set("outlet_velocity", ov);
  }

  if (with_maps) {
    Json maps = Json::object();
    maps.set("r", Json(grid.r));
    maps.set("z", Json(grid.z));
    maps.set("velocity_z", map_2d(velocity_z, nr, nz));
    maps.set("solid_fraction", map_2d(solid.mean, nr, nz));
    maps.set("contact_pressure", map_2d(contact.mean, nr, nz));
    maps.set("kinetic_pressure", map_2d(kinetic.mean, nr, nz));
    run.set("maps", maps);
  }
  Json w = Json::array();
  for (const auto& x : warnings) w.push_back(x);
  run.set("warnings", w);
  return run;
}

double member(const Json& j, const char* a, const char* b) {
  if (!j.contains(a)) return kNaN;
  return j.at(a).number_or(b, kNaN);
}

}  // namespace

Json weighted_mean(const std::vector<double>& values, const std::vector<double>& errors) {
  double sw = 0, swv = 0;
  std::vector<std::pair<double, double>> ok;
  for (std::size_t k = 0; k < values.size() && k < errors.size(); ++k)
    if (std::isfinite(values[k]) && std::isfinite(errors[k]) && errors[k] > 0) ok.emplace_back(values[k], errors[k]);
  Json out = Json::object();
  for (const auto& [v, e] : ok) {
    sw += 1.0 / (e * e);
    swv += v / (e * e);
  }
  const double mean = ok.empty() ? kNaN : swv / sw;
  double chi2 = 0;
  for (const auto& [v, e] : ok) chi2 += (v - mean) * (v - mean) / (e * e);
  out.set("mean", mean);
  out.set("error", ok.empty() ? kNaN : std::sqrt(1.0 / sw));
  out.set("reduced_chi2", ok.size() > 1 ? chi2 / static_cast<double>(ok.size() - 1) : kNaN);
  out.set("n", static_cast<double>(ok.size()));
  if (ok.empty()) out.set("failure", "no run has this number with a positive, finite error (see the runs' failures)");
  return out;
}

Json summarize_sweep(const Json& doc) {
  const auto& runs = doc.at("runs").items();
  const double rp = doc.at("particle_radius").number(), g = doc.at("gravity").number();
  const int dim = static_cast<int>(doc.at("dim").number());
  const Json& settings = doc.at("settings");
  Json s = Json::object();

  // Dome over every run's maxima, in units of each run's R.
  {
    std::vector<double> x, y, e;
    bool all_errors = true;
    for (const auto& run : runs) {
      const double R = run.at("outlet_radius").number();
      const auto r = run.at("z_c").at("r").numbers(), z = run.at("z_c").at("z").numbers(),
                 err = run.at("z_c").at("error").numbers();
      for (std::size_t k = 0; k < r.size(); ++k) {
        x.push_back(r[k] / R);
        y.push_back(z[k] / R);
        e.push_back(err[k] / R);
        if (!(err[k] > 0) || !std::isfinite(err[k])) all_errors = false;
      }
    }
    try {
      s.set("dome", fit_json(fit_dome(x, y, all_errors ? e : std::vector<double>{}, settings.number_or("dome_x_max", 1.0))));
    } catch (const Error& ex) {
      Json fail = Json::object();
      fail.set("failure", std::string(ex.what()));
      s.set("dome", fail);
    }
  }
  std::vector<double> zc0, zc0e, grad, grade, gam, game, radius, vc, vce, rate, ratee;
  for (const auto& run : runs) {
    zc0.push_back(member(run, "kinetic_pressure_maximum", "z_over_R"));
    zc0e.push_back(member(run, "kinetic_pressure_maximum", "z_over_R_error"));
    grad.push_back(member(run, "contact_pressure_gradient", "value"));
    grade.push_back(member(run, "contact_pressure_gradient", "error"));
    gam.push_back(member(run, "gamma", "value"));
    game.push_back(member(run, "gamma", "error"));
    radius.push_back(run.at("outlet_radius").number());
    vc.push_back(member(run, "outlet_velocity", "measured"));
    vce.push_back(member(run, "outlet_velocity", "error"));
    rate.push_back(member(run, "flow_rate", "value"));
    ratee.push_back(member(run, "flow_rate", "error"));
  }
  {
    Json z = weighted_mean(zc0, zc0e);
    z.set("values", Json(zc0));
    z.set("errors", Json(zc0e));
    s.set("z_c0_over_R", z);
  }
  {
    Json gr = weighted_mean(grad, grade);
    double lo = kNaN, hi = kNaN, sum = 0;
    std::size_t n = 0;
    for (double v : grad)
      if (std::isfinite(v)) {
        lo = std::isfinite(lo) ? std::min(lo, v) : v;
        hi = std::isfinite(hi) ? std::max(hi, v) : v;
        sum += v;
        ++n;
      }
    gr.set("relative_spread", n ? (hi - lo) / std::abs(sum / static_cast<double>(n)) : kNaN);
    gr.set("values", Json(grad));
    // The slab's pressures are per unit length (N/m), their gradients N/m^2: compare with the
    // weight per unit area of the plane, the bulk density per volume times the gap.
    const double per_plane = doc.at("dim").number() == 2 ? doc.at("slab_gap").number() : 1.0;
    gr.set("rho_b_g", doc.at("bulk_density").at("value").number() * per_plane * g);
    s.set("contact_pressure_gradient", gr);
  }
  s.set("gamma", weighted_mean(gam, game));
  {
    Json gv = Json::object();
    try {
      std::vector<double> rr, vv, ee;
      for (std::size_t k = 0; k < vc.size(); ++k)
        if (std::isfinite(vc[k]) && std::isfinite(vce[k]) && vce[k] > 0) rr.push_back(radius[k]), vv.push_back(vc[k]), ee.push_back(vce[k]);
      const auto r = gamma_from_outlet_velocities(rr, vv, ee, g);
      gv.set("gamma", r.gamma);
      gv.set("error", r.error);
      gv.set("reduced_chi2", r.reduced_chi2);
    } catch (const Error& ex) {
      gv.set("failure", std::string(ex.what()));
      gv.set("gamma", kNaN);
      gv.set("error", kNaN);
    }
    s.set("gamma_from_outlet_velocity", gv);
  }
  {
    Json bj = Json::object();
    BeverlooSetup setup;
    setup.bulk_density = doc.at("bulk_density").at("value").number();
    setup.gravity = g;
    setup.grain_diameter = 2.0 * rp;
    setup.dim = dim;
    setup.slab_depth = dim == 2 ? doc.at("slab_gap").number() : 1.0;
    std::vector<double> widths;
    for (double R : radius) widths.push_back(2.0 * R);
    bool errors_ok = true;
    for (double e : ratee) errors_ok = errors_ok && std::isfinite(e) && e > 0;
    try {
      const auto fit = fit_beverloo(setup, widths, rate, errors_ok ? ratee : std::vector<double>{});
      bj.set("C", fit.c);
      bj.set("C_error", fit.c_error);
      bj.set("k", fit.k);
      bj.set("k_error", fit.k_error);
      bj.set("covariance_Ck", fit.covariance_ck);
      bj.set("reduced_chi2", fit.reduced_chi2);
    } catch (const Error& ex) {
      bj.set("failure", std::string(ex.what()));
      bj.set("C", kNaN);
      bj.set("C_error", kNaN);
      bj.set("k", kNaN);
      bj.set("k_error", kNaN);
      bj.set("reduced_chi2", kNaN);
    }
    bj.set("exponent", dim == 2 ? 1.5 : 2.5);
    bj.set("orifice_width", "D = 2R");
    bj.set("slab_depth", dim == 2 ? Json(setup.slab_depth) : Json());
    s.set("beverloo", bj);
  }
  return s;
}

void check_settings(const AnalysisSettings& st) {
  // NaN in t_begin and acceleration_dt means "the default"; the command line refuses a NaN given.
  auto in = [](const char* option, double v, double lo, double hi, const char* unit) {
    if (!(std::isfinite(v) && v >= lo && v <= hi))
      throw Error(fmt::format("analyze: {} = {:g} is out of range: allowed [{:g}, {:g}] {}", option, v, lo, hi, unit));
  };
  if (!std::isnan(st.t_begin)) in("--t-begin", st.t_begin, 0.0, 1e300, "s");
  if (!std::isnan(st.acceleration_dt) && !(std::isfinite(st.acceleration_dt) && st.acceleration_dt > 0.0))
    throw Error(fmt::format("analyze: --acceleration-dt = {:g} must be a positive, finite time in s", st.acceleration_dt));
  in("--width", st.cg_width_rp, 0.1, 20.0, "particle radii");
  in("--cutoff", st.cg_cutoff, 1.0, 10.0, "widths");
  in("--spacing", st.grid_spacing_rp, 0.05, 10.0, "particle radii");
  in("--maxima-window", st.maxima_z_hi_over_R, 0.5, 20.0, "R");
  in("--gradient-band", st.contact_gradient_band_rp, 0.0, 64.0, "particle radii");
  in("--gradient-z-lo", st.contact_gradient_z_lo_rp, 0.0, 64.0, "particle radii");
  in("--maps-radius", st.maps_radius_rp, 0.0, 1e6, "particle radii");
  if (st.segment_order < 0 || st.segment_order > 32)
    throw Error(fmt::format("analyze: --segment-order = {} is out of range: allowed [0, 32]", st.segment_order));
  if (st.threads < 0) throw Error(fmt::format("analyze: --threads = {} must be >= 0", st.threads));
  // The kernel must reach a grid point from anywhere in a cell of the (r, z) grid.
  const double half_diagonal = 0.5 * std::sqrt(2.0) * st.grid_spacing_rp;
  if (st.cg_cutoff * st.cg_width_rp < half_diagonal)
    throw Error(fmt::format("analyze: --width {:g} with --cutoff {:g} reaches {:g} r_p, less than half a cell's "
                            "diagonal at --spacing {:g} ({:g} r_p): grains in part of every cell would reach no grid point",
                            st.cg_width_rp, st.cg_cutoff, st.cg_cutoff * st.cg_width_rp, st.grid_spacing_rp,
                            half_diagonal));
}

Json analyze_sweep(const std::vector<std::string>& dirs, const AnalysisSettings& st, const ProgressFn& progress,
                   const ProgressFn& warn) {
  if (dirs.empty()) throw Error("analyze: no run directories given");
  check_settings(st);
  if (st.blocks < 2) throw Error("analyze: blocks must be at least 2 (the error bars come from their scatter)");
  if (st.contact_integral != "exact" && st.contact_integral != "nodes")
    throw Error("analyze: contact integral must be 'exact' or 'nodes', not '" + st.contact_integral + "'");
  if (st.source != "auto" && st.source != "snapshots" && st.source != "insitu")
    throw Error("analyze: source must be 'auto', 'snapshots' or 'insitu', not '" + st.source + "'");
  if (st.kinetic_stress != "local" && st.kinetic_stress != "mean_flow")
    throw Error("analyze: kinetic stress variant must be 'local' or 'mean_flow', not '" + st.kinetic_stress + "'");
  std::vector<RunInfo> infos;
  for (const auto& d : dirs) infos.push_back(read_run_info(d));
  std::sort(infos.begin(), infos.end(), [](const RunInfo& a, const RunInfo& b) { return a.outlet < b.outlet; });
  const RunInfo& first = infos.front();
  check_one_sweep(infos);
  // Unfinished runs are analysed, but not without a word.
  for (const auto& i : infos)
    for (const auto& w : i.warnings)
      if (warn) warn(i.name + ": " + w);
  SweepContext ctx;
  for (const auto& i : infos) ctx.outlet_max = std::max(ctx.outlet_max, i.outlet);
  ctx.gradient_lo = 0.5 * ctx.outlet_max;
  ctx.gradient_hi = 2.5 * ctx.outlet_max;
  const double rp = first.rp;
  std::size_t maps_index = 0;
  for (std::size_t k = 0; k < infos.size(); ++k)
    if (std::abs(infos[k].outlet / rp - st.maps_radius_rp) < std::abs(infos[maps_index].outlet / rp - st.maps_radius_rp))
      maps_index = k;

  Json doc = Json::object();
  doc.set("format", "hourglass-analysis");
  doc.set("version", 1);
  doc.set("geometry", first.slab ? "slab" : first.hopper ? "hopper" : "cylinder");
  doc.set("dim", first.slab ? 2 : 3);
  doc.set("particle_radius", rp);
  doc.set("particle_density", first.density);
  doc.set("gravity", first.g);
  if (first.slab) {
    doc.set("silo_half_width", first.silo);
    doc.set("slab_gap", first.gap);
  } else {
    doc.set("silo_radius", first.silo);
  }
  Json units = Json::object();
  units.set("pressure", first.slab ? "N/m" : "Pa");
  units.set("cg_density", first.slab ? "kg/m^2" : "kg/m^3");
  units.set("solid_fraction", first.slab ? "area fraction" : "volume fraction");
  doc.set("units", units);
  Json set = Json::object();
  set.set("cg_kernel", "gaussian");
  set.set("cg_width", st.cg_width_rp * rp);
  set.set("cg_cutoff", st.cg_cutoff);
  set.set("cg_contact_integral", st.contact_integral);
  set.set("cg_segment_order", static_cast<double>(st.segment_order > 0 ? st.segment_order : (st.contact_integral == "nodes" ? 3 : 6)));
  set.set("kinetic_stress", st.kinetic_stress);
  set.set("source", st.source);
  set.set("cg_axisymmetric_kinetic", cg::to_string(cg::Settings{}.axisymmetric_kinetic));  // the azimuthal average used
  set.set("pressure_convention", "-tr(sigma), positive under compression");
  set.set("grid_spacing", st.grid_spacing_rp * rp);
  set.set("blocks", static_cast<double>(st.blocks));
  set.set("acceleration_dt", std::isfinite(st.acceleration_dt) ? st.acceleration_dt : std::sqrt(4.0 * rp / first.g) / 8.0);
  set.set("acceleration_bin_width", st.acceleration_bin_rp * rp);
  set.set("maxima_z_window_over_R", Json(std::vector<double>{st.maxima_z_lo_over_R, st.maxima_z_hi_over_R}));
  set.set("dome_x_max", st.dome_x_max);
  set.set("gamma_n_sigma", st.gamma_n_sigma);
  set.set("gamma_consecutive", static_cast<double>(st.gamma_consecutive));
  set.set("flow_rate_blocks", static_cast<double>(st.blocks));
  set.set("contact_gradient_window", Json(std::vector<double>{ctx.gradient_lo, ctx.gradient_hi}));
  set.set("contact_gradient_band", st.contact_gradient_band_rp * rp);
  set.set("contact_gradient_z_lo", st.contact_gradient_z_lo_rp * rp);
  doc.set("settings", set);

  Json runs = Json::array();
  Json warnings = Json::array();
  std::vector<double> bulk, bulk_err;
  for (std::size_t k = 0; k < infos.size(); ++k) {
    if (progress) progress(infos[k].name + ": analysing (R = " + std::to_string(infos[k].outlet / rp) + " r_p)");
    Json run = analyze_run(infos[k], st, ctx, st.maps_for_all || k == maps_index, progress);
    const auto& run_warnings = run.at("warnings").items();
    for (std::size_t w = 0; w < run_warnings.size(); ++w) {
      const std::string line = infos[k].name + ": " + run_warnings[w].string();
      warnings.push_back(line);
      // The run-directory warnings were given before the analysis began.
      if (warn && w >= infos[k].warnings.size()) warn(line);
    }
    bulk.push_back(run.at("bulk_density").at("value").number());
    bulk_err.push_back(run.at("bulk_density").at("error").number());
    runs.push_back(std::move(run));
  }
  doc.set("runs", runs);
  {
    const Json wm = weighted_mean(bulk, bulk_err);
    double mean = wm.at("mean").number(), err = wm.at("error").number();
    if (!std::isfinite(mean)) {  // no block errors: the plain mean
      const auto m = mean_with_error(bulk);
      mean = m.mean;
      err = m.error;
    }
    Json b = Json::object();
    b.set("value", mean);
    b.set("error", err);
    b.set("solid_fraction", mean / first.density);
    b.set("per_run", Json(bulk));
    doc.set("bulk_density", b);
  }
  Json summary = summarize_sweep(doc);
  for (const auto& [key, value] : summary.members())
    if (value.is_object() && value.contains("failure")) {
      const std::string line = "sweep." + key + ": " + value.at("failure").string();
      warnings.push_back(line);
      if (warn) warn(line);
    }
  doc.set("sweep", summary);
  doc.set("warnings", warnings);
  return doc;
}

}  // namespace hourglass::analysis
