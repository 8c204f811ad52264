#include "hourglass/dem/run_directory.hpp"

#include <cstdio>
#include <filesystem>
#include <sstream>

#include <fmt/format.h>

#include "hourglass/core/error.hpp"
#include "hourglass/dem/wall_mesh.hpp"
#include "hourglass/io/snapshot_file.hpp"
#include "hourglass/io/vtk_snapshot.hpp"

namespace fs = std::filesystem;

namespace hourglass::dem {

void write_file_atomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw IoError(fmt::format("cannot write '{}'", tmp));
    out << text;
    out.flush();
    if (!out) throw IoError(fmt::format("cannot write '{}'", tmp));
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw IoError(fmt::format("cannot rename '{}' to '{}': {}", tmp, path, ec.message()));
}

RunDirectory::RunDirectory(std::string dir) : dir_(std::move(dir)) {
  while (dir_.size() > 1 && dir_.back() == '/') dir_.pop_back();
  if (dir_.empty()) throw IoError("the output directory name is empty");
}

bool RunDirectory::holds_run() const { return fs::exists(dir_ + "/run_info.json") || fs::exists(dir_ + "/discharge.csv"); }

void RunDirectory::prepare(const std::string& config_text) {
  std::error_code ec;
  fs::create_directories(dir_ + "/snapshots", ec);
  if (ec) throw IoError(fmt::format("cannot create output directory '{}': {}", dir_, ec.message()));
  const std::string probe = dir_ + "/.hourglass_write_test";
  {
    std::ofstream out(probe);
    if (!out) throw IoError(fmt::format("output directory '{}' is not writable", dir_));
  }
  fs::remove(probe, ec);
  write_file_atomically(dir_ + "/config.toml", config_text);
  // Snapshots from an earlier run in this directory would mix into the index: start clean.
  for (const auto& f : list_snapshot_files(dir_)) fs::remove(f, ec);
  remove_vtk_outputs(dir_);
}

void RunDirectory::write_run_info(const SiloSimulation& sim, int threads) const {
  const SiloConfig& c = sim.config();
  std::ostringstream j;
  j << "{\n";
  j << fmt::format("  \"geometry\": \"{}\",\n", c.geometry == Geometry::cylinder ? "cylinder" : "slab");
  j << fmt::format("  \"particle_radius\": {:.17g},\n", c.radius);
  j << fmt::format("  \"particle_density\": {:.17g},\n", c.density);
  j << fmt::format("  \"particle_mass\": {:.17g},\n", c.particle_mass());
  j << fmt::format("  \"gravity\": {:.17g},\n", c.gravity);
  if (c.geometry == Geometry::cylinder) {
    j << fmt::format("  \"silo_radius\": {:.17g},\n", c.silo_radius);
    j << fmt::format("  \"outlet_radius\": {:.17g},\n", c.outlet);
  } else {
    j << fmt::format("  \"silo_half_width\": {:.17g},\n", c.half_width);
    j << fmt::format("  \"slab_gap\": {:.17g},\n", c.gap);
    j << fmt::format("  \"outlet_half_width\": {:.17g},\n", c.outlet);
  }
  j << fmt::format("  \"silo_height\": {:.17g},\n", c.height);
  j << fmt::format("  \"dt\": {:.17g},\n", c.dt);
  j << fmt::format("  \"n_particles\": {},\n", c.count);
  if (sim.t_open() >= 0.0) {
    j << fmt::format("  \"t_open\": {:.17g},\n", sim.t_open());
    j << fmt::format("  \"t_end\": {:.17g},\n", sim.t_end());
  } else {
    j << "  \"t_open\": null,\n  \"t_end\": null,\n";
  }
  j << fmt::format("  \"reinsertion\": {},\n", c.reinsert ? "true" : "false");
  j << fmt::format("  \"snapshot_interval\": {:.17g},\n", c.snapshot_interval);
  j << fmt::format("  \"snapshot_start\": {:.17g},\n", c.snapshot_start);
  j << fmt::format("  \"threads\": {},\n", threads);
  j << fmt::format("  \"seed\": {}\n", c.seed);
  j << "}\n";
  write_file_atomically(dir_ + "/run_info.json", j.str());
}

void RunDirectory::open_discharge_log(bool resume, std::int64_t step) {
  const std::string path = dir_ + "/discharge.csv";
  const std::string header = "time,step,discharged_mass,discharged_count,column_height,kinetic_energy,contacts";
  std::string kept = header + "\n";
  if (resume) {
    std::ifstream in(path);
    std::string line;
    bool first = true;
    while (std::getline(in, line)) {
      if (first) { first = false; continue; }
      const auto comma = line.find(',');
      if (comma == std::string::npos) continue;
      const auto comma2 = line.find(',', comma + 1);
      try {
        if (std::stoll(line.substr(comma + 1, comma2 - comma - 1)) <= step) kept += line + "\n";
      } catch (const std::exception&) {
        // A torn last line from a crash: dropped.
      }
    }
  }
  write_file_atomically(path, kept);
  log_.open(path, std::ios::app);
  if (!log_) throw IoError(fmt::format("cannot append to '{}'", path));
  if (resume) {
    // Snapshots written after the checkpoint will be rewritten by the continued run.
    for (const auto& f : list_snapshot_files(dir_)) snapshots_.push_back(f);
  }
}

void RunDirectory::append(const DischargeRecord& r) {
  log_ << fmt::format("{:.9g},{},{:.17g},{},{:.9g},{:.9g},{}\n", r.time, r.step, r.discharged_mass, r.discharged_count,
                      r.column_height, r.kinetic_energy, r.contacts);
  log_.flush();
  if (!log_) throw IoError(fmt::format("cannot write to '{}/discharge.csv'", dir_));
}

void RunDirectory::write_snapshot(const Snapshot& snap, const SiloSimulation& sim) {
  SnapshotMetadata meta;
  meta.config_text = sim.config().config_text;
  meta.wall_names = sim.wall_names();
  double lo[3], hi[3];
  sim.domain(lo, hi);
  meta.box_lo = {lo[0], lo[1], lo[2]};
  meta.box_hi = {hi[0], hi[1], hi[2]};
  const std::string path = fmt::format("{}/snapshots/snap_{:012d}.h5", dir_, snap.step);
  write_snapshot_file(path, snap, meta);
  if (std::find(snapshots_.begin(), snapshots_.end(), path) == snapshots_.end()) snapshots_.push_back(path);
  std::sort(snapshots_.begin(), snapshots_.end());
  write_xdmf_index(dir_, snapshots_);
  if (sim.config().vtk) {
    write_vtk_snapshot(dir_, snap);
    write_vtk_collections(dir_);
    if (!walls_written_) write_walls_vtp(dir_ + "/walls.vtp", sim.config());
    walls_written_ = true;
  }
}

void RunDirectory::write_checkpoint(const SiloSimulation& sim, const std::function<void(ArchiveWriter&)>& extra) const {
  sim.write_checkpoint(checkpoint_path(), extra);
}

}  // namespace hourglass::dem
