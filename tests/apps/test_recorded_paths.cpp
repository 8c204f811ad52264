// The paths a run records in DIR/config.toml (the deck's own in the header, initial.state, the
// [[wall]] mesh files) are relative to DIR, so they resolve from there and name no folder of the
// machine that made the run; `hourglass export-vtk DIR` finds the mesh from any working directory.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <string>

#include "apps_test_util.hpp"
#include "hourglass/dem/silo_config.hpp"
#include "hourglass/io/config.hpp"

namespace fs = std::filesystem;
using appstest::read_text;
using appstest::shell;
using appstest::write_text;

TEST(RecordedPaths, RunDirectoryConfigNamesItsPathsRelativeToTheRun) {
  const fs::path scratch = fs::temp_directory_path() / ("hourglass_recorded_paths_" + std::to_string(::getpid()));
  fs::remove_all(scratch);
  fs::create_directories(scratch / "decks");
  fs::create_directories(scratch / "elsewhere");
  // A flat mesh floor under the silo's bottom, in the deck's folder.
  write_text(scratch / "decks" / "floor.stl",
             "solid floor\n  facet normal 0 0 1\n    outer loop\n      vertex -1 -1 -0.01\n      vertex 1 -1 -0.01\n"
             "      vertex 0 1 -0.01\n    endloop\n  endfacet\nendsolid floor\n");
  write_text(scratch / "decks" / "mesh.toml", read_text(std::string(HOURGLASS_SOURCE_DIR) + "/examples/tiny.toml") +
                                                  "\n[[wall]]\ntype = \"mesh\"\nfile = \"floor.stl\"\n");
  const std::string run = "cd " + scratch.string() + " && " + HOURGLASS_BINARY +
                          " run decks/mesh.toml --threads 1 --set particles.count=300 --set fill.settle_min_time=0 "
                          "--set fill.settle_max_time=0.003 --set output.checkpoint_interval=0";
  auto r = shell(run + " --out runs/fill --set run.discharge_time=0");
  ASSERT_EQ(r.status, 0) << r.output;
  // Paths relative to the working directory, as a user (or a sweep, with absolute ones) gives them.
  r = shell(run + " --out runs/flow --set run.discharge_time=0.003 --set output.snapshot_interval=0.001 "
                  "--set initial.state=runs/fill/checkpoint.h5");
  ASSERT_EQ(r.status, 0) << r.output;
  const fs::path dir = scratch / "runs" / "flow";
  const std::string recorded = read_text(dir / "config.toml");
  EXPECT_NE(recorded.find("# hourglass run: ../../decks/mesh.toml with overrides"), std::string::npos) << recorded;
  EXPECT_NE(recorded.find("--set initial.state=../fill/checkpoint.h5"), std::string::npos) << recorded;
  EXPECT_NE(recorded.find("state = \"../fill/checkpoint.h5\""), std::string::npos) << recorded;
  EXPECT_NE(recorded.find("file = \"../../decks/floor.stl\""), std::string::npos) << recorded;
  EXPECT_EQ(recorded.find(scratch.string()), std::string::npos) << recorded;
  // The recorded deck is a valid deck whose mesh resolves from DIR.
  const hourglass::dem::SiloConfig c =
      hourglass::dem::parse_silo_config(hourglass::ConfigFile::load((dir / "config.toml").string()));
  ASSERT_FALSE(c.walls.empty());
  EXPECT_TRUE(fs::exists(c.walls.back().mesh_file)) << c.walls.back().mesh_file;
  // export-vtk from another working directory finds the STL and writes the walls.
  fs::remove(dir / "walls.vtp");
  r = shell("cd " + (scratch / "elsewhere").string() + " && " + HOURGLASS_BINARY + " export-vtk " + dir.string());
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(dir / "walls.vtp")) << r.output;
  EXPECT_NE(read_text(dir / "walls.vtp").find("NumberOfPolys"), std::string::npos);
  fs::remove_all(scratch);
}
