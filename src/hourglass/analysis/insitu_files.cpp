// Storage of the in-situ sampling: its state in checkpoints, insitu/acceleration.h5, and reading
// the outputs back for `hourglass analyze`.
#include <algorithm>
#include <filesystem>
#include <span>

#include <fmt/format.h>

#include "hourglass/analysis/insitu.hpp"
#include "hourglass/analysis/insitu_detail.hpp"
#include "hourglass/analysis/json.hpp"
#include "hourglass/cg/output.hpp"
#include "hourglass/core/error.hpp"
#include "hourglass/io/archive.hpp"

namespace hourglass::analysis {

namespace fs = std::filesystem;

namespace insitu_detail {

std::size_t block_of(std::size_t k, std::size_t n, std::size_t nb) {
  // The last block starting at or before k (empty blocks, when n < nb, start where the next does).
  std::size_t b = n > 0 ? std::min(nb - 1, k * nb / n) : 0;
  while (b + 1 < nb && block_begin(b + 1, n, nb) <= k) ++b;
  while (b > 0 && block_begin(b, n, nb) > k) --b;
  return b;
}

std::string describe(const cg::Settings& s, std::size_t blocks) {
  const cg::GridSpec& g = s.grid;
  std::string grid = cg::to_string(g.kind) + " " + cg::to_string(g.plane);
  for (int a = 0; a < g.regular_axes(); ++a) {
    const cg::Axis& ax = g.axes[static_cast<std::size_t>(a)];
    grid += fmt::format(" [{:.17g} {:.17g} {}]", ax.lo, ax.hi, ax.n);
  }
  grid += fmt::format(" axis ({:.17g} {:.17g}) points {} dim {}", g.axis_x, g.axis_y, g.points.size(), g.points_dim);
  for (const Vec3& p : g.points) grid += fmt::format(" ({:.17g} {:.17g} {:.17g})", p.x, p.y, p.z);
  return fmt::format("{} w {:.17g} c {:.17g} {} order {} fields {}{}{} grid {} block_size {} blocks {}",
                     cg::to_string(s.kernel), s.width, s.cutoff, cg::to_string(s.contact_integral), s.segment_order,
                     int(s.fields.momentum), int(s.fields.kinetic_stress), int(s.fields.contact_stress), grid,
                     s.block_size, blocks);
}

namespace {
void put_doubles(ArchiveWriter& w, const std::string& name, const std::vector<double>& v) {
  if (!v.empty()) w.put(name, std::span<const double>(v));
}
std::vector<double> get_doubles(const ArchiveReader& r, const std::string& name) {
  return r.contains(name) ? r.doubles(name) : std::vector<double>{};
}
std::size_t count_of(const ArchiveReader& r, const std::string& name) {
  const std::int64_t v = r.scalar_int64(name);
  if (v < 0) throw Error(fmt::format("'{}' = {} is negative", name, v));
  return static_cast<std::size_t>(v);
}
}  // namespace

void put_state(ArchiveWriter& w, const std::string& p, const cg::Accumulator::State& s) {
  w.put_scalar(p + "/snapshots", static_cast<std::int64_t>(s.snapshots));
  w.put_scalar(p + "/in_block", static_cast<std::int64_t>(s.in_block));
  w.put_scalar(p + "/blocks", static_cast<std::int64_t>(s.blocks));
  w.put_scalar(p + "/time_first", s.time_first);
  w.put_scalar(p + "/time_last", s.time_last);
  put_doubles(w, p + "/total", s.total);
  put_doubles(w, p + "/block", s.block);
  put_doubles(w, p + "/block_sum", s.block_sum);
  put_doubles(w, p + "/block_sumsq", s.block_sumsq);
}

cg::Accumulator::State get_state(const ArchiveReader& r, const std::string& p) {
  cg::Accumulator::State s;
  s.snapshots = count_of(r, p + "/snapshots");
  s.in_block = count_of(r, p + "/in_block");
  s.blocks = count_of(r, p + "/blocks");
  s.time_first = r.scalar_double(p + "/time_first");
  s.time_last = r.scalar_double(p + "/time_last");
  s.total = get_doubles(r, p + "/total");
  s.block = get_doubles(r, p + "/block");
  s.block_sum = get_doubles(r, p + "/block_sum");
  s.block_sumsq = get_doubles(r, p + "/block_sumsq");
  return s;
}

void put_sums(ArchiveWriter& w, const std::string& p, const AxialAccelerationAccumulator::Sums& s) {
  put_doubles(w, p + "/sum", s.sum);
  put_doubles(w, p + "/sum_sq", s.sum_sq);
  put_doubles(w, p + "/speed", s.speed);
  put_doubles(w, p + "/speed_sq", s.speed_sq);
  const std::vector<std::int64_t> count(s.count.begin(), s.count.end());
  if (!count.empty()) w.put(p + "/count", std::span<const std::int64_t>(count));
  w.put_scalar(p + "/pairs", static_cast<std::int64_t>(s.pairs));
  w.put_scalar(p + "/rejected", static_cast<std::int64_t>(s.rejected));
}

AxialAccelerationAccumulator::Sums get_sums(const ArchiveReader& r, const std::string& p) {
  AxialAccelerationAccumulator::Sums s;
  s.sum = r.doubles(p + "/sum");
  s.sum_sq = r.doubles(p + "/sum_sq");
  s.speed = r.doubles(p + "/speed");
  s.speed_sq = r.doubles(p + "/speed_sq");
  for (std::int64_t c : r.int64s(p + "/count")) {
    if (c < 0) throw Error(fmt::format("'{}/count' holds a negative count", p));
    s.count.push_back(static_cast<std::size_t>(c));
  }
  if (s.sum.size() != s.count.size() || s.sum_sq.size() != s.count.size() || s.speed.size() != s.count.size() ||
      s.speed_sq.size() != s.count.size())
    throw Error(fmt::format("'{}': sum, sum_sq, speed, speed_sq and count differ in length", p));
  s.pairs = count_of(r, p + "/pairs");
  s.rejected = count_of(r, p + "/rejected");
  return s;
}

void put_kept(ArchiveWriter& w, const std::string& p, const SnapshotPairing::Kept& k) {
  w.put_scalar(p + "/time", k.time);
  w.put(p + "/id", std::span<const std::int64_t>(k.id));
  put_doubles(w, p + "/position", k.position);
  put_doubles(w, p + "/velocity", k.velocity);
}

SnapshotPairing::Kept get_kept(const ArchiveReader& r, const std::string& p) {
  SnapshotPairing::Kept k;
  k.time = r.scalar_double(p + "/time");
  k.id = r.int64s(p + "/id");
  k.position = get_doubles(r, p + "/position");
  k.velocity = get_doubles(r, p + "/velocity");
  if (k.position.size() != 3 * k.id.size() || k.velocity.size() != 3 * k.id.size())
    throw Error(fmt::format("'{}': positions and velocities do not match the ids", p));
  return k;
}

void write_acceleration_file(const std::string& path, const AxialBinning& b, double dt, std::size_t snapshots,
                             const AxialAccelerationAccumulator& all,
                             const std::vector<AxialAccelerationAccumulator>& blocks) {
  ArchiveWriter w(path);
  w.put_string("format", kAccelerationFormat);
  w.put_scalar("dt", dt);
  w.put_scalar("bin_width", b.bin_width);
  w.put_scalar("n_bins", static_cast<std::int64_t>(b.n_bins));
  w.put_scalar("z_bottom", b.z_bottom);
  w.put_scalar("axis_x", b.axis_x);
  w.put_scalar("axis_y", b.axis_y);
  w.put_scalar("dim", static_cast<std::int64_t>(b.dim));
  w.put_scalar("snapshots", static_cast<std::int64_t>(snapshots));
  w.put_scalar("blocks", static_cast<std::int64_t>(blocks.size()));
  put_sums(w, "all", all.sums());
  for (std::size_t k = 0; k < blocks.size(); ++k) put_sums(w, fmt::format("block_{}", k), blocks[k].sums());
  const AccelerationProfile prof = all.profile();
  std::vector<std::int64_t> count(prof.count.begin(), prof.count.end());
  put_doubles(w, "profile/z", prof.z);
  put_doubles(w, "profile/a", prof.mean);
  put_doubles(w, "profile/a_error", prof.error);
  w.put("profile/count", std::span<const std::int64_t>(count));
  w.commit();
}

}  // namespace insitu_detail

using namespace insitu_detail;

bool has_insitu_outputs(const std::string& dir) { return fs::exists(fs::path(dir) / kFolder / "insitu.json"); }

InSituOutputs read_insitu_outputs(const std::string& dir) {
  const std::string man_path = (fs::path(dir) / kFolder / "insitu.json").string();
  InSituOutputs out;
  out.directory = dir;
  std::string file;  // the file being read, for messages
  try {
    file = man_path;
    const Json man = read_json_file(man_path);
    if (man.string_or("format", "") != "hourglass-insitu") throw Error("not an hourglass in-situ manifest");
    out.snapshots = static_cast<std::size_t>(man.at("snapshots").number());
    out.planned = static_cast<std::size_t>(man.at("snapshots_planned").number());
    out.complete = man.at("complete").boolean();
    if (man.contains("cg")) {
      const Json& c = man.at("cg");
      out.has_cg = true;
      out.blocks = static_cast<std::size_t>(c.at("blocks").number());
      for (double n : c.at("block_snapshots").numbers()) out.block_snapshots.push_back(static_cast<std::size_t>(n));
      if (out.complete)
        for (const Json& f : c.at("block_files").items()) {
          if (f.is_null()) throw Error("a block of a complete sampling has no file");
          file = (fs::path(dir) / f.string()).string();
          out.cg_blocks.push_back(cg::read_fields(file));
        }
      file = man_path;
    }
    if (man.contains("acceleration")) {
      file = (fs::path(dir) / man.at("acceleration").at("file").string()).string();
      const ArchiveReader r(file);
      if (r.string("format") != kAccelerationFormat) throw Error("not an in-situ acceleration file");
      out.has_acceleration = true;
      out.acceleration_dt = r.scalar_double("dt");
      out.binning.bin_width = r.scalar_double("bin_width");
      out.binning.n_bins = static_cast<std::size_t>(r.scalar_int64("n_bins"));
      out.binning.z_bottom = r.scalar_double("z_bottom");
      out.binning.axis_x = r.scalar_double("axis_x");
      out.binning.axis_y = r.scalar_double("axis_y");
      out.binning.dim = static_cast<int>(r.scalar_int64("dim"));
      out.acceleration = get_sums(r, "all");
      const std::int64_t nb = r.scalar_int64("blocks");
      for (std::int64_t k = 0; k < nb; ++k) out.acceleration_blocks.push_back(get_sums(r, fmt::format("block_{}", k)));
    }
  } catch (const IoError&) {
    throw;
  } catch (const Error& e) {
    throw IoError(fmt::format("{}: {}", file, e.what()));
  }
  return out;
}

}  // namespace hourglass::analysis
