// VTK XML output (io/vtk_file.hpp, io/vtk_snapshot.hpp) without ParaView: the file's structure is
// parsed back here (XML header, appended blocks), and the snapshot -> particles / contacts mapping
// is checked on hand-made snapshots. python/tests/test_paraview.py opens the same files in ParaView.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "hourglass/io/snapshot_file.hpp"
#include "hourglass/io/vtk_file.hpp"
#include "hourglass/io/vtk_snapshot.hpp"

#include "io_test_util.hpp"

using namespace hourglass;
using io_test::io_error_of;
using io_test::TempDir;

namespace {

// Three grains on the x axis; pairs (2, 1) and (3, 2); grain 1 touches the wall z = 0.
Snapshot three_grains() {
  Snapshot s;
  s.time = 0.25;
  s.step = 42;
  s.id = {1, 2, 3};
  s.position = {0, 0, 1, 1, 0, 1, 2, 0, 1};
  s.velocity = {0.1, 0, 0, 0.2, 0, 0, 0.3, 0, 0};
  s.angular_velocity = {0, 0, 1, 0, 0, 2, 0, 0, 3};
  s.radius = {0.5, 0.5, 0.5};
  s.mass = {1, 2, 3};
  s.has_contacts = true;
  auto& p = s.pair_contacts;
  p.i = {2, 3};
  p.j = {1, 2};
  p.force = {5, 0, 0, 7, 1, 0};   // pushing 2 away from 1 (+x), and 3 away from 2
  p.branch = {1, 0, 0, 1, 0, 0};  // r_i - r_j
  auto& w = s.wall_contacts;
  w.id = {1};
  w.wall = {0};
  w.force = {0, 0, 9};
  w.point = {0, 0, 0.5};
  return s;
}

const VtkArray& array(const std::vector<VtkArray>& arrays, const std::string& name) {
  for (const auto& a : arrays)
    if (a.name == name) return a;
  throw std::runtime_error("no array " + name);
}

std::string read_text(const std::string& path) {
  const std::vector<char> b = io_test::read_bytes(path);
  return {b.begin(), b.end()};
}

std::size_t attribute(const std::string& xml, std::size_t from, const std::string& name) {
  const std::size_t at = xml.find(name + "=\"", from);
  return std::stoull(xml.substr(at + name.size() + 2));
}

}  // namespace

TEST(Vtk, ParticlesCarryEverySnapshotArray) {
  Snapshot s = three_grains();
  VtkPolyData d = particles_vtk(s);
  EXPECT_EQ(d.n_points(), 3u);
  EXPECT_EQ(d.verts.size(), 3u);
  EXPECT_EQ(d.lines.size() + d.polys.size(), 0u);
  EXPECT_EQ(d.points, s.position);
  EXPECT_EQ(array(d.point_data, "velocity").f64, s.velocity);
  EXPECT_EQ(array(d.point_data, "angular_velocity").f64, s.angular_velocity);
  EXPECT_EQ(array(d.point_data, "id").i64, s.id);
  EXPECT_EQ(array(d.point_data, "mass").f64, s.mass);
  EXPECT_TRUE(d.has_time);
  EXPECT_EQ(d.time, 0.25);
  s.angular_velocity.clear();  // tracking data: no spin, no array
  d = particles_vtk(s);
  EXPECT_THROW(array(d.point_data, "angular_velocity"), std::runtime_error);
}

TEST(Vtk, ContactsAreLinesWithTheirForces) {
  Snapshot s = three_grains();
  VtkPolyData d = contacts_vtk(s);
  ASSERT_EQ(d.lines.size(), 3u);
  EXPECT_EQ(d.n_points(), 4u);  // three centres and the wall point
  // Pair lines from j to i (indices), the wall line from the centre to the contact point.
  EXPECT_EQ(d.lines.connectivity, (std::vector<std::int64_t>{0, 1, 1, 2, 0, 3}));
  EXPECT_EQ(d.points[9 + 2], 0.5);
  const auto& fn = array(d.cell_data, "normal_force").f64;
  EXPECT_DOUBLE_EQ(fn[0], 5.0);
  EXPECT_DOUBLE_EQ(fn[1], 7.0);
  EXPECT_DOUBLE_EQ(fn[2], 9.0);  // up, away from the wall below: positive
  EXPECT_EQ(array(d.cell_data, "kind").i32, (std::vector<std::int32_t>{0, 0, 1}));
  EXPECT_EQ(array(d.cell_data, "wall").i32, (std::vector<std::int32_t>{-1, -1, 0}));
  EXPECT_EQ(array(d.cell_data, "id_j").i64, (std::vector<std::int64_t>{1, 2, -1}));
  EXPECT_EQ(array(d.cell_data, "force").f64.size(), 9u);

  // Across a periodic boundary the line ends at r_i - branch, not at the far image of j.
  s.position[0] = 11.0;  // grain 1 moved one period of 10 m away; the branch still says 1 m
  d = contacts_vtk(s);
  ASSERT_EQ(d.n_points(), 5u);
  EXPECT_EQ(d.lines.connectivity[0], 3);  // the added point, before the wall point
  EXPECT_EQ(std::vector<double>(d.points.begin() + 9, d.points.begin() + 12), (std::vector<double>{0, 0, 1}));
  // r_2 - branch = (1, 0, 1) - (1, 0, 0)

  s.pair_contacts.j[1] = 99;
  EXPECT_NE(io_error_of([&] { contacts_vtk(s); }).find("particle id 99"), std::string::npos);
}

// The file parsed back: every appended block is where the header says, with its stated length,
// and the bytes are the values.
TEST(Vtk, AppendedBlocksMatchTheHeader) {
  TempDir dir;
  const Snapshot s = three_grains();
  const std::string path = dir.file("c.vtp");
  write_vtp(path, contacts_vtk(s));
  const std::vector<char> bytes = io_test::read_bytes(path);
  const std::string text(bytes.begin(), bytes.end());
  EXPECT_NE(text.find("NumberOfPoints=\"4\""), std::string::npos);
  EXPECT_NE(text.find("NumberOfLines=\"3\""), std::string::npos);
  const std::size_t start = text.find("encoding=\"raw\">\n   _") + std::strlen("encoding=\"raw\">\n   _");
  // The force array: 3 contacts x 3 float64.
  const std::size_t force_tag = text.find("Name=\"force\"");
  const std::size_t offset = attribute(text, force_tag, "offset");
  std::uint64_t length = 0;
  std::memcpy(&length, bytes.data() + start + offset, sizeof length);
  ASSERT_EQ(length, 9 * sizeof(double));
  std::vector<double> force(9);
  std::memcpy(force.data(), bytes.data() + start + offset + sizeof length, length);
  EXPECT_EQ(force, (std::vector<double>{5, 0, 0, 7, 1, 0, 0, 0, 9}));
  // Walking the blocks from the first one ends exactly at the closing tags.
  std::size_t at = start;
  int blocks = 0;
  while (at < bytes.size() && bytes[at] != '\n') {
    std::memcpy(&length, bytes.data() + at, sizeof length);
    at += sizeof length + length;
    ++blocks;
  }
  EXPECT_EQ(blocks, 6 + 1 + 2);  // cell arrays, points, connectivity and offsets
  EXPECT_EQ(text.substr(at), "\n  </AppendedData>\n</VTKFile>\n");
}

TEST(Vtk, InconsistentDataIsRefusedNamingTheArray) {
  TempDir dir;
  VtkPolyData d = particles_vtk(three_grains());
  d.point_data.push_back(VtkArray::doubles("speed", 1, {1.0, 2.0}));
  const std::string err = io_error_of([&] { write_vtp(dir.file("p.vtp"), d); });
  EXPECT_NE(err.find("'speed'"), std::string::npos) << err;
  EXPECT_NE(err.find("p.vtp"), std::string::npos) << err;
  d.point_data.pop_back();
  d.verts.connectivity[2] = 3;
  EXPECT_NE(io_error_of([&] { write_vtp(dir.file("p.vtp"), d); }).find("point index 3"), std::string::npos);
  EXPECT_EQ(dir.entries(), std::vector<std::string>{});  // nothing written, no temporary left
}

TEST(Vtk, CollectionsListTheSnapshotsThatHaveVtkFiles) {
  TempDir dir;
  std::filesystem::create_directories(dir.path() / "snapshots");
  Snapshot s = three_grains();
  for (const std::int64_t step : {100, 200, 300}) {
    s.step = step;
    s.time = 1e-3 * static_cast<double>(step);
    s.has_contacts = step != 300;
    write_snapshot_file(dir.file("snapshots/" + fmt::format("snap_{:012d}.h5", step)), s, {});
    if (step != 200) write_vtk_snapshot(dir.path().string(), s);
  }
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "vtk" / "contacts_000000000300.vtp"));
  write_vtk_collections(dir.path().string());
  const std::string pvd = read_text(dir.file("particles.pvd"));
  EXPECT_NE(pvd.find("timestep=\"0.10000000000000001\" part=\"0\" file=\"vtk/particles_000000000100.vtp\""),
            std::string::npos) << pvd;
  EXPECT_NE(pvd.find("file=\"vtk/particles_000000000300.vtp\""), std::string::npos);
  EXPECT_EQ(pvd.find("000000000200"), std::string::npos);
  const std::string contacts = read_text(dir.file("contacts.pvd"));
  EXPECT_NE(contacts.find("vtk/contacts_000000000100.vtp"), std::string::npos);
  EXPECT_EQ(contacts.find("000000000300"), std::string::npos);

  // A fresh run in the directory removes exactly these files.
  io_test::write_text(dir.file("vtk/notes.txt"), "mine");
  remove_vtk_outputs(dir.path().string());
  EXPECT_FALSE(std::filesystem::exists(dir.file("particles.pvd")));
  std::vector<std::string> left;
  for (const auto& e : std::filesystem::directory_iterator(dir.path() / "vtk")) left.push_back(e.path().filename());
  EXPECT_EQ(left, std::vector<std::string>{"notes.txt"});
}
