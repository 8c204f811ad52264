#include "hourglass/cg/job.hpp"

#include <filesystem>

#include <fmt/format.h>

#include "hourglass/cg/accumulator.hpp"
#include "hourglass/cg/config.hpp"
#include "hourglass/cg/output.hpp"
#include "hourglass/core/error.hpp"
#include "hourglass/io/liggghts_dump.hpp"
#include "hourglass/io/snapshot_file.hpp"
#include "hourglass/io/tracking_csv.hpp"

namespace hourglass::cg {

namespace {

class HourglassSource : public SnapshotSource {
 public:
  explicit HourglassSource(const std::string& dir) : files_(list_snapshot_files(dir)) {
    if (files_.empty()) throw IoError(fmt::format("{}: no snapshot files (snapshots/snap_<step>.h5)", dir));
  }
  bool next(Snapshot& out) override {
    if (k_ >= files_.size()) return false;
    read_snapshot_file(files_[k_++], out);
    return true;
  }

 private:
  std::vector<std::string> files_;
  std::size_t k_ = 0;
};

class LiggghtsSource : public SnapshotSource {
 public:
  explicit LiggghtsSource(const LiggghtsDumpOptions& o) : reader_(o) {}
  bool next(Snapshot& out) override { return reader_.next(out); }
  std::vector<std::string> warnings() const override { return reader_.warnings(); }

 private:
  LiggghtsDumpReader reader_;
};

class TrackingSource : public SnapshotSource {
 public:
  explicit TrackingSource(const TrackingCsvOptions& o) : options_(o), reader_(o) {}
  bool next(Snapshot& out) override {
    if (!reader_.next(out)) return false;
    emitted_ += out.size();
    return true;
  }
  std::vector<std::string> warnings() const override { return reader_.warnings(); }
  std::string no_velocity_reason() const override {
    // Kept isolated detections are in the snapshots with a made-up velocity 0; dropped ones are not.
    const std::size_t made_up = options_.isolated == IsolatedDetections::keep_at_rest ? reader_.isolated_count() : 0;
    if (emitted_ > made_up || reader_.isolated_count() == 0) return {};
    return fmt::format("{}: no velocity could be formed: each of its {} detection(s) is alone in its track (its id is "
                       "in neither the frame before nor the frame after; are the ids tracked across frames?)",
                       options_.path, reader_.isolated_count());
  }

 private:
  TrackingCsvOptions options_;
  TrackingCsvReader reader_;
  std::size_t emitted_ = 0;
};

std::string resolve(const std::filesystem::path& base, const std::string& p) {
  if (p.empty()) return p;
  const std::filesystem::path path(p);
  return path.is_absolute() ? p : (base / path).lexically_normal().string();
}

// [[input.primitive_walls]]: fix = ID, style = "zcylinder", radius = R, axis = [c1, c2] (cylinders)
// or position = p (planes), as in the LIGGGHTS fix.
std::vector<PrimitiveWall> primitive_walls_from(const ConfigSection& in) {
  std::vector<PrimitiveWall> out;
  for (const ConfigSection& w : in.section_list("primitive_walls")) {
    PrimitiveWall p;
    p.fix_id = w.required_string("fix");
    p.style = w.required_string("style", {"xplane", "yplane", "zplane", "xcylinder", "ycylinder", "zcylinder"});
    if (p.style.find("plane") != std::string::npos) {
      p.position = w.required_number("position", Range::any(), "m");
    } else {
      p.radius = w.required_number("radius", Range::positive(), "m");
      const auto axis = w.number_list("axis", {0.0, 0.0}, Range::any(), "m");
      if (axis.size() != 2)
        throw ConfigError(fmt::format("{}: must be the axis's two coordinates [c1, c2] in m", w.where("axis")));
      p.c1 = axis[0];
      p.c2 = axis[1];
    }
    for (const PrimitiveWall& q : out)
      if (q.fix_id == p.fix_id) throw ConfigError(fmt::format("{}: wall '{}' given twice", w.where("fix"), p.fix_id));
    out.push_back(p);
  }
  return out;
}

}  // namespace

std::unique_ptr<SnapshotSource> open_input(const InputSpec& in) {
  if (in.format == "hourglass") return std::make_unique<HourglassSource>(in.path);
  if (in.format == "liggghts") {
    LiggghtsDumpOptions o;
    o.atoms_path = in.atoms;
    o.pairs_path = in.pairs;
    o.walls_path = in.walls;
    o.pair_keywords = in.pair_keywords;
    o.wall_keywords = in.wall_keywords;
    o.primitive_walls = in.primitive_walls;
    o.history_values = in.history_values;
    o.timestep = in.timestep;
    return std::make_unique<LiggghtsSource>(o);
  }
  if (in.format == "tracking_csv") {
    TrackingCsvOptions o;
    o.path = in.path;
    o.particle_radius = in.particle_radius;
    o.particle_mass = in.particle_mass;
    o.length_scale = in.length_scale;
    o.time_scale = in.time_scale;
    o.isolated = in.isolated == "keep_at_rest" ? IsolatedDetections::keep_at_rest
                 : in.isolated == "fail"       ? IsolatedDetections::fail
                                               : IsolatedDetections::drop;
    return std::make_unique<TrackingSource>(o);
  }
  throw ConfigError(fmt::format("unknown input format '{}'", in.format));
}

Job job_from_config(const ConfigFile& file, const std::string& output_override) {
  Job job;
  const ConfigSection root = file.root();
  const std::filesystem::path base = std::filesystem::path(file.name()).parent_path();
  const ConfigSection in = root.section("input");
  job.input.format = in.required_string("format", {"hourglass", "liggghts", "tracking_csv"});
  if (job.input.format == "hourglass") {
    job.input.path = resolve(base, in.required_string("path"));
  } else if (job.input.format == "liggghts") {
    job.input.atoms = resolve(base, in.required_string("atoms"));
    job.input.pairs = resolve(base, in.string("pairs", ""));
    job.input.walls = resolve(base, in.string("walls", ""));
    job.input.pair_keywords = in.string_list("pair_keywords", job.input.pair_keywords);
    job.input.wall_keywords = in.string_list("wall_keywords", job.input.wall_keywords);
    job.input.history_values = static_cast<int>(in.integer("history_values", 3, 0, 64));
    job.input.timestep = in.number("timestep", 0.0, Range::non_negative(), "s");
    if (!job.input.walls.empty() && job.input.pairs.empty())
      throw ConfigError(fmt::format("{}: a walls dump needs the pairs dump too", in.where("walls")));
    job.input.primitive_walls = primitive_walls_from(in);
    if (!job.input.primitive_walls.empty() && job.input.pairs.empty())
      throw ConfigError(fmt::format("{}: primitive walls need the pairs dump too", in.where("primitive_walls")));
  } else {
    job.input.path = resolve(base, in.required_string("path"));
    job.input.particle_radius = in.required_number("particle_radius", Range::positive(), "m");
    job.input.particle_mass = in.required_number("particle_mass", Range::positive(), "kg");
    job.input.length_scale = in.number("length_scale", 1.0, Range::positive(), "m per file unit");
    job.input.time_scale = in.number("time_scale", 1.0, Range::positive(), "s per file unit");
    job.input.isolated = in.string("isolated", "drop", {"drop", "keep_at_rest", "fail"});
  }
  job.t_min = in.number("t_min", -1e300, Range::any(), "s");
  job.t_max = in.number("t_max", 1e300, Range::any(), "s");
  if (job.t_max < job.t_min)
    throw ConfigError(fmt::format("{}: must be >= input.t_min ({:g} s)", in.where("t_max"), job.t_min));
  job.every = static_cast<std::size_t>(in.integer("every", 1, 1, 1'000'000));

  job.settings = settings_from_config(root, 1);
  const ConfigSection stats = root.section("statistics");
  job.block_size_given = stats.has("block_size");
  if (!job.block_size_given) job.blocks = static_cast<std::size_t>(stats.integer("blocks", 10, 1, 1'000'000));

  const ConfigSection out = root.section("output");
  const std::string out_path = resolve(base, out.string("path", "cg.h5"));
  job.output = output_override.empty() ? out_path : output_override;
  job.profile_csv = resolve(base, out.string("profile_csv", ""));
  if (job.input.format == "tracking_csv" && job.settings.fields.contact_stress)
    throw ConfigError(fmt::format("{}: tracking data has no contacts: set fields.contact_stress = false",
                                  root.section("fields").where("contact_stress")));
  job.config_text = file.text();
  file.reject_unknown_keys();
  return job;
}

FieldSet run_job(const Job& job, const std::function<void(std::size_t, std::size_t, double)>& progress,
                 const std::function<void(const std::string&)>& warn) {
  Settings settings = job.settings;
  Snapshot snap;
  auto in_window = [&](const Snapshot& s) { return s.time >= job.t_min && s.time <= job.t_max; };
  std::size_t total = 0;
  if (!job.block_size_given) {
    auto counter = open_input(job.input);
    std::size_t k = 0;
    while (counter->next(snap))
      if (in_window(snap) && (k++ % job.every == 0)) ++total;
    if (total == 0) throw Error(fmt::format("no snapshot in the time window [{:g}, {:g}] s", job.t_min, job.t_max));
    settings.block_size = std::max<std::size_t>(1, total / job.blocks);
  }
  Accumulator acc(settings);
  auto source = open_input(job.input);
  std::size_t k = 0, particles = 0;
  while (source->next(snap)) {
    if (!in_window(snap) || (k++ % job.every != 0)) continue;
    acc.add(snap);
    particles += snap.size();
    if (progress) progress(acc.snapshots(), total, snap.time);
  }
  const auto warnings = source->warnings();
  if (warn)
    for (const auto& w : warnings) warn(w);
  const std::string input_name = job.input.format == "liggghts" ? job.input.atoms : job.input.path;
  if (acc.snapshots() == 0) throw Error(fmt::format("no snapshot in the time window [{:g}, {:g}] s", job.t_min, job.t_max));
  // Fields without content are refused here, before any output is written.
  const bool wants_velocity = job.settings.fields.momentum || job.settings.fields.kinetic_stress;
  if (const std::string why = source->no_velocity_reason(); !why.empty() && (wants_velocity || particles == 0))
    throw Error(why + (wants_velocity ? "; nothing written" : "; no particle is left to coarse-grain; nothing written"));
  if (particles == 0)
    throw Error(fmt::format("{}: the {} snapshot(s) in the time window hold no particle: the fields would be zero "
                            "everywhere; nothing written", input_name, acc.snapshots()));
  FieldSet fs = acc.result();
  {
    const Field& density = fs.field("density");
    bool any = false;
    for (double v : density.mean) any = any || v > 0.0;
    if (!any)
      throw Error(fmt::format("{}: the density is zero at every grid point: none of the {} particle(s) of the {} "
                              "snapshot(s) comes within the kernel's reach ({:g} m) of the grid; check the grid's "
                              "bounds against the data; nothing written",
                              input_name, particles, acc.snapshots(), job.settings.cutoff * job.settings.width));
  }
  fs.metadata["input_format"] = job.input.format;
  fs.metadata["input"] = input_name;
  fs.metadata["config"] = job.config_text;
  if (!warnings.empty()) {
    std::string all;
    for (const auto& w : warnings) all += w + "\n";
    fs.metadata["input_warnings"] = all;
  }
  if (!job.output.empty()) write_fields(fs, job.output);
  if (!job.profile_csv.empty()) write_profile_csv(fs, job.profile_csv);
  return fs;
}

}  // namespace hourglass::cg
