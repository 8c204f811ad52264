// Issue 23, readers: gzip-compressed text inputs (LAMMPS writes `dump ... .gz` itself) and the
// per-atom wall forces of LIGGGHTS primitive walls (fixtures made by Debian's lmp and liggghts:
// tests/data/lammps_gz/in.fall, tests/data/liggghts_primitive/in.settle).
#include <gtest/gtest.h>

#include <zlib.h>

#include <cmath>
#include <map>

#include <fmt/format.h>

#include "hourglass/core/error.hpp"
#include "hourglass/io/liggghts_dump.hpp"
#include "hourglass/io/tracking_csv.hpp"
#include "io_test_util.hpp"

using namespace hourglass;
using io_test::io_error_of;
using io_test::TempDir;

namespace {

const std::string kData = std::string(HOURGLASS_SOURCE_DIR) + "/tests/data/";
constexpr double kGravity = 9.81;     // m/s^2
constexpr double kCylinder = 0.05;    // m, zcylinder radius of in.settle (axis x = y = 0)
constexpr double kKn = 1e8;           // N/m

void write_gzip(const std::string& path, const std::string& text) {
  gzFile f = gzopen(path.c_str(), "wb");
  ASSERT_NE(f, nullptr);
  ASSERT_EQ(gzwrite(f, text.data(), static_cast<unsigned>(text.size())), static_cast<int>(text.size()));
  gzclose(f);
}

LiggghtsDumpOptions primitive_options() {
  LiggghtsDumpOptions o;
  o.atoms_path = kData + "liggghts_primitive/atoms.dump";
  o.pairs_path = kData + "liggghts_primitive/pairs.dump";
  o.timestep = 1e-6;
  PrimitiveWall floor;
  floor.fix_id = "floor";
  floor.style = "zplane";
  floor.position = 0.0;
  PrimitiveWall cyl;
  cyl.fix_id = "cyl";
  cyl.style = "zcylinder";
  cyl.radius = kCylinder;
  o.primitive_walls = {floor, cyl};
  return o;
}

Vec3 at(const std::vector<double>& v, std::size_t k) { return {v[3 * k], v[3 * k + 1], v[3 * k + 2]}; }

}  // namespace

TEST(CompressedInput, GzippedLammpsDumpReadsLikeItsPlainTwin) {
  LiggghtsDumpOptions gz, plain;
  gz.atoms_path = kData + "lammps_gz/atoms.dump.gz";  // written by lmp itself
  plain.atoms_path = kData + "lammps_gz/atoms.dump";
  const auto a = read_liggghts_dump(gz), b = read_liggghts_dump(plain);
  ASSERT_EQ(a.size(), 3u);
  ASSERT_EQ(b.size(), 3u);
  for (std::size_t f = 0; f < a.size(); ++f) {
    EXPECT_EQ(a[f].step, static_cast<std::int64_t>(5000 * f));
    EXPECT_DOUBLE_EQ(a[f].time, 5000 * static_cast<double>(f) * 1e-5);  // from ITEM: TIME
    ASSERT_EQ(a[f].size(), 15u);
    EXPECT_EQ(a[f].id, b[f].id);
    EXPECT_EQ(a[f].position, b[f].position);
    EXPECT_EQ(a[f].velocity, b[f].velocity);
    EXPECT_EQ(a[f].radius, b[f].radius);
    EXPECT_EQ(a[f].mass, b[f].mass);
  }
  EXPECT_LT(a[2].position[2], a[0].position[2]);  // they fell
}

TEST(CompressedInput, GzippedTrackingCsvAndNameIndependentDetection) {
  TempDir dir;
  const std::string csv = "frame,time,id,x,y\n0,0,1,0.1,0.2\n1,0.01,1,0.1,0.19\n2,0.02,1,0.1,0.17\n";
  write_gzip(dir.file("t.csv"), csv);  // no .gz in the name: the magic bytes decide
  io_test::write_text(dir.file("plain.csv.gz"), csv);  // and a plain file named .gz still reads
  TrackingCsvOptions o;
  o.particle_radius = 1e-3;
  o.particle_mass = 1e-6;
  o.path = dir.file("t.csv");
  const auto a = read_tracking_csv(o);
  o.path = dir.file("plain.csv.gz");
  const auto b = read_tracking_csv(o);
  ASSERT_EQ(a.size(), 3u);
  ASSERT_EQ(b.size(), 3u);
  for (std::size_t f = 0; f < 3; ++f) {
    EXPECT_EQ(a[f].position, b[f].position);
    EXPECT_EQ(a[f].velocity, b[f].velocity);
  }
  EXPECT_NEAR(a[1].velocity[1], -1.5, 1e-12);  // central difference (0.17 - 0.2) / 0.02
}

TEST(CompressedInput, BrokenOrOtherCompressionSaysSo) {
  TempDir dir;
  const auto bytes = io_test::read_bytes(kData + "lammps_gz/atoms.dump.gz");
  io_test::write_bytes(dir.file("cut.gz"), std::vector<char>(bytes.begin(), bytes.begin() + bytes.size() / 2));
  LiggghtsDumpOptions o;
  o.atoms_path = dir.file("cut.gz");
  std::string msg = io_error_of([&] { read_liggghts_dump(o); });
  EXPECT_NE(msg.find(o.atoms_path + ": gzip-compressed data is corrupt or truncated after line"), std::string::npos)
      << msg;

  const std::vector<std::pair<std::string, std::string>> others = {
      {"BZh91AY&SY", "bzip2"}, {"\xFD" "7zXZ", "xz"}, {"\x28\xB5\x2F\xFD", "zstd"}, {"PK\x03\x04", "zip"}};
  for (const auto& [magic, name] : others) {
    std::string content = magic;
    if (name == "xz") content.push_back('\0');
    io_test::write_text(dir.file("x.dump"), content + "rest of the file");
    o.atoms_path = dir.file("x.dump");
    msg = io_error_of([&] { read_liggghts_dump(o); });
    EXPECT_NE(msg.find(o.atoms_path + ": the file is " + name + "-compressed; only plain text and gzip"),
              std::string::npos)
        << msg;
  }
  o.atoms_path = dir.file("missing.dump");
  msg = io_error_of([&] { read_liggghts_dump(o); });
  EXPECT_NE(msg.find(o.atoms_path + ": cannot open for reading (No such file"), std::string::npos) << msg;
}

TEST(PrimitiveWalls, SettledPileBalancesWithTheStoredWallForces) {
  LiggghtsDumpReader reader(primitive_options());
  std::vector<Snapshot> frames;
  Snapshot s;
  while (reader.next(s)) frames.push_back(s);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_TRUE(reader.warnings().empty()) << reader.warnings().front();
  const Snapshot& last = frames.back();
  ASSERT_EQ(last.size(), 40u);
  std::map<std::int64_t, std::size_t> row;
  for (std::size_t k = 0; k < last.size(); ++k) row[last.id[k]] = k;
  std::vector<Vec3> net(last.size());
  for (std::size_t k = 0; k < last.size(); ++k) net[k] = {0.0, 0.0, -last.mass[k] * kGravity};
  const auto& p = last.pair_contacts;
  for (std::size_t c = 0; c < p.size(); ++c) {
    net[row.at(p.i[c])] += at(p.force, c);
    net[row.at(p.j[c])] -= at(p.force, c);
  }
  const auto& w = last.wall_contacts;
  std::size_t on_floor = 0, on_cylinder = 0;
  double weight = 0.0, carried = 0.0;
  for (std::size_t c = 0; c < w.size(); ++c) {
    const std::size_t k = row.at(w.id[c]);
    const Vec3 point = at(w.point, c), from_wall = last.pos(k) - point;
    if (w.wall[c] == kPrimitiveWallIndexBase) {
      ++on_floor;
      EXPECT_EQ(point[2], 0.0);
      EXPECT_EQ(point[0], last.position[3 * k]);
    } else {
      ASSERT_EQ(w.wall[c], kPrimitiveWallIndexBase + 1);
      ++on_cylinder;
      EXPECT_NEAR(std::hypot(point[0], point[1]), kCylinder, 1e-15);
      EXPECT_EQ(point[2], last.position[3 * k + 2]);
    }
    // The grain overlaps the wall at the point, and the force's normal part is the spring's.
    const double overlap = last.radius[k] - norm(from_wall);
    ASSERT_GT(overlap, 0.0) << "wall contact " << c;
    EXPECT_NEAR(dot(at(w.force, c), from_wall / norm(from_wall)) / (kKn * overlap), 1.0, 1e-2) << "wall contact " << c;
    net[k] += at(w.force, c);
    carried += w.force[3 * c + 2];
  }
  EXPECT_EQ(on_floor, 7u);
  EXPECT_EQ(on_cylinder, 26u);
  for (double m : last.mass) weight += m * kGravity;
  EXPECT_NEAR(carried, weight, 1e-5 * weight);  // the walls carry the pile
  // Every grain at rest: contacts balance its weight (measured 1.5e-6 m g; a missing wall
  // contact would leave about m g).
  double worst = 0.0;
  for (std::size_t k = 0; k < last.size(); ++k) worst = std::max(worst, norm(net[k]) / (last.mass[k] * kGravity));
  EXPECT_LT(worst, 1e-4);
}

TEST(PrimitiveWalls, StaleForcesAreDroppedAndUndescribedWallsReported) {
  TempDir dir;
  // A grain far from the cylinder keeps a stored cylinder force (as LIGGGHTS leaves it).
  const auto bytes = io_test::read_bytes(kData + "liggghts_primitive/atoms.dump");
  std::string text(bytes.begin(), bytes.end());
  LiggghtsDumpOptions o = primitive_options();
  const auto frames = read_liggghts_dump(o);
  std::size_t inner = frames[0].size();
  for (std::size_t k = 0; k < frames[0].size() && inner == frames[0].size(); ++k)
    if (std::hypot(frames[0].position[3 * k], frames[0].position[3 * k + 1]) < kCylinder - 2 * frames[0].radius[k])
      inner = k;
  ASSERT_LT(inner, frames[0].size());
  const std::string id = fmt::format("\n{} 1 ", frames[0].id[inner]);
  const auto line = text.find(id);
  ASSERT_NE(line, std::string::npos);
  const auto end = text.find('\n', line + 1);
  std::string row = text.substr(line + 1, end - line - 1);
  row = row.substr(0, row.rfind(" 0 0 0")) + " 5 0 0";  // rows end with a blank after the last value
  text.replace(line + 1, end - line - 1, row + " ");
  io_test::write_text(dir.file("atoms.dump"), text);
  o.atoms_path = dir.file("atoms.dump");
  {
    LiggghtsDumpReader reader(o);
    Snapshot s;
    ASSERT_TRUE(reader.next(s));
    EXPECT_EQ(s.wall_contacts.size(), frames[0].wall_contacts.size());
    ASSERT_EQ(reader.warnings().size(), 1u);
    EXPECT_NE(reader.warnings()[0].find("1 stored primitive-wall forces of atoms that no longer touch"),
              std::string::npos)
        << reader.warnings()[0];
  }
  // Without the walls described, their stress is not silently missing: the reader says so.
  o = primitive_options();
  o.primitive_walls.pop_back();
  LiggghtsDumpReader reader(o);
  Snapshot s;
  ASSERT_TRUE(reader.next(s));
  ASSERT_EQ(reader.warnings().size(), 1u);
  EXPECT_NE(reader.warnings()[0].find("columns f_force_cyl[1..3] hold the per-atom forces of a wall/gran fix 'cyl'"),
            std::string::npos)
      << reader.warnings()[0];
}

TEST(PrimitiveWalls, BadDescriptionsAreErrors) {
  LiggghtsDumpOptions o = primitive_options();
  o.primitive_walls[1].fix_id = "cylinder";
  EXPECT_NE(io_error_of([&] { read_liggghts_dump(o); })
                .find(":9: no column f_force_cylinder[1] in the ATOMS header for primitive wall 'cylinder'"),
            std::string::npos);
  o = primitive_options();
  o.primitive_walls[1].style = "sphere";
  EXPECT_NE(io_error_of([&] { read_liggghts_dump(o); }).find("style 'sphere' is not one of"), std::string::npos);
  o = primitive_options();
  o.primitive_walls[1].radius = 0.0;
  EXPECT_NE(io_error_of([&] { read_liggghts_dump(o); }).find("cylinder radius 0 m (must be > 0)"), std::string::npos);
  o = primitive_options();
  o.pairs_path.clear();
  EXPECT_NE(io_error_of([&] { read_liggghts_dump(o); }).find("primitive walls need the pair contact file too"),
            std::string::npos);
}
