// `hourglass export-vtk DIR`: the VTK series of a run directory (what `output.vtk = true` writes
// during the run) from its snapshot files, for runs made without it: DIR/particles.pvd,
// DIR/contacts.pvd, DIR/vtk/*.vtp and, from DIR/config.toml, DIR/walls.vtp. Also rewrites
// DIR/snapshots.xdmf, so that indexes of older versions open with ParaView's default reader.
// Only files of the VTK series and the index are written; the snapshots are only read.
#include <filesystem>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "commands.hpp"
#include "hourglass/core/error.hpp"
#include "hourglass/dem/silo_config.hpp"
#include "hourglass/dem/wall_mesh.hpp"
#include "hourglass/io/config.hpp"
#include "hourglass/io/snapshot_file.hpp"
#include "hourglass/io/vtk_snapshot.hpp"

namespace hourglass::cli {
namespace {

namespace fs = std::filesystem;

void export_vtk(const std::string& dir) {
  if (!fs::is_directory(fs::path(dir) / "snapshots"))
    throw IoError(fmt::format("{}: not a run directory (no snapshots/ folder)", dir));
  const auto files = list_snapshot_files(dir);
  if (files.empty()) throw IoError(fmt::format("{}: the run has no snapshots (snapshots/snap_*.h5)", dir));
  Snapshot snap;
  std::size_t contacts = 0;
  for (std::size_t k = 0; k < files.size(); ++k) {
    read_snapshot_file(files[k], snap);
    write_vtk_snapshot(dir, snap);
    contacts += snap.has_contacts ? 1 : 0;
    fmt::print(stderr, "hourglass export-vtk: snapshot {} of {} (t = {:.6g} s)\n", k + 1, files.size(), snap.time);
  }
  write_vtk_collections(dir);
  write_xdmf_index(dir, files);
  std::string walls = "no walls.vtp (no config.toml)";
  const fs::path config = fs::path(dir) / "config.toml";
  if (fs::exists(config)) {
    const dem::SiloConfig c = dem::parse_silo_config(ConfigFile::load(config.string()));
    dem::write_walls_vtp((fs::path(dir) / "walls.vtp").string(), c);
    walls = "walls.vtp";
  }
  fmt::print(stderr, "hourglass export-vtk: wrote {}/particles.pvd ({} snapshots){}, {}\n", dir, files.size(),
             contacts > 0 ? fmt::format(", contacts.pvd ({} with contacts)", contacts) : std::string(), walls);
}

}  // namespace

void add_export_vtk_command(CLI::App& app) {
  auto dir = std::make_shared<std::string>();
  auto* sub = app.add_subcommand(
      "export-vtk", "Write a run's snapshots as VTK files for ParaView (particles.pvd, contacts.pvd, walls.vtp)");
  sub->add_option("dir", *dir, "run directory (holds snapshots/ and config.toml)")->required();
  sub->callback([dir] { export_vtk(*dir); });
}

}  // namespace hourglass::cli
