#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include <fmt/format.h>

#include "hourglass/core/error.hpp"
#include "hourglass/io/liggghts_dump.hpp"
#include "hourglass/io/snapshot_file.hpp"
#include "io_test_util.hpp"

using namespace hourglass;
using io_test::io_error_of;
using io_test::TempDir;

namespace {

const std::string kFixture = std::string(HOURGLASS_SOURCE_DIR) + "/tests/data/liggghts_small/";

// Values of the fixture deck (tests/data/liggghts_small/in.settle).
constexpr double kKn = 1e8;        // N/m
constexpr double kMu = 0.5;
constexpr double kGravity = 9.81;  // m/s^2
constexpr double kHalfWidth = 0.0625;  // m, box walls at x, y = +-0.0625, bottom z = 0

LiggghtsDumpOptions fixture_options() {
  LiggghtsDumpOptions o;
  o.atoms_path = kFixture + "atoms.dump";
  o.pairs_path = kFixture + "pairs.dump";
  o.walls_path = kFixture + "walls.dump";
  o.timestep = 1e-6;
  return o;
}

// An independent reading of a dump: the rows of every frame split on blanks, parsed by strtod.
std::vector<std::vector<std::vector<double>>> plain_rows(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::vector<std::vector<std::vector<double>>> frames;
  while (std::getline(in, line)) {
    if (line.rfind("ITEM: NUMBER", 0) == 0) {
      std::getline(in, line);
      const int n = std::stoi(line);
      for (int k = 0; k < 5; ++k) std::getline(in, line);  // BOX BOUNDS (4 lines) + column header
      frames.emplace_back();
      for (int r = 0; r < n; ++r) {
        std::getline(in, line);
        std::istringstream ss(line);
        std::vector<double> row;
        std::string tok;
        while (ss >> tok) row.push_back(std::strtod(tok.c_str(), nullptr));
        frames.back().push_back(row);
      }
    }
  }
  return frames;
}

Vec3 at(const std::vector<double>& v, std::size_t k) { return {v[3 * k], v[3 * k + 1], v[3 * k + 2]}; }

}  // namespace

TEST(LiggghtsDump, ReadsEveryFrameValueForValue) {
  const auto frames = read_liggghts_dump(fixture_options());
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].step, 500000);
  EXPECT_EQ(frames[1].step, 1000000);
  EXPECT_DOUBLE_EQ(frames[1].time, 1.0);
  const auto atoms = plain_rows(kFixture + "atoms.dump");
  const auto pairs = plain_rows(kFixture + "pairs.dump");
  const auto walls = plain_rows(kFixture + "walls.dump");
  ASSERT_EQ(atoms.size(), 2u);
  for (std::size_t f = 0; f < 2; ++f) {
    const Snapshot& s = frames[f];
    EXPECT_EQ(s.dim, 3);
    EXPECT_TRUE(s.has_contacts);
    ASSERT_EQ(s.size(), 60u);
    ASSERT_EQ(s.size(), atoms[f].size());
    for (std::size_t k = 0; k < s.size(); ++k) {
      // columns: id type x y z vx vy vz omegax omegay omegaz radius mass
      const auto& row = atoms[f][k];
      EXPECT_EQ(s.id[k], static_cast<std::int64_t>(row[0]));
      for (int a = 0; a < 3; ++a) {
        EXPECT_EQ(s.position[3 * k + a], row[2 + a]);
        EXPECT_EQ(s.velocity[3 * k + a], row[5 + a]);
        EXPECT_EQ(s.angular_velocity[3 * k + a], row[8 + a]);
      }
      EXPECT_EQ(s.radius[k], row[11]);
      EXPECT_EQ(s.mass[k], row[12]);
    }
    ASSERT_EQ(s.pair_contacts.size(), pairs[f].size());
    for (std::size_t c = 0; c < s.pair_contacts.size(); ++c) {
      // columns: pos (6) id (3) force (3) contactPoint (3)
      const auto& row = pairs[f][c];
      EXPECT_EQ(s.pair_contacts.i[c], static_cast<std::int64_t>(row[6]));
      EXPECT_EQ(s.pair_contacts.j[c], static_cast<std::int64_t>(row[7]));
      for (int a = 0; a < 3; ++a) {
        EXPECT_EQ(s.pair_contacts.force[3 * c + a], row[9 + a]);
        // The branch comes from the atoms file; the dump's own pos columns agree to print precision.
        EXPECT_NEAR(s.pair_contacts.branch[3 * c + a], row[a] - row[3 + a], 1e-11);
      }
    }
    ASSERT_EQ(s.wall_contacts.size(), walls[f].size());
    for (std::size_t c = 0; c < s.wall_contacts.size(); ++c) {
      // columns: wall point (3) particle (3) mesh triangle particle-id (3) force (3)
      const auto& row = walls[f][c];
      EXPECT_EQ(s.wall_contacts.id[c], static_cast<std::int64_t>(row[8]));
      EXPECT_EQ(s.wall_contacts.wall[c], static_cast<std::int32_t>(row[6]));
      for (int a = 0; a < 3; ++a) {
        EXPECT_EQ(s.wall_contacts.point[3 * c + a], row[a]);
        EXPECT_EQ(s.wall_contacts.force[3 * c + a], row[9 + a]);
      }
    }
  }
  EXPECT_EQ(frames[0].pair_contacts.size(), 2u);  // still falling
  EXPECT_EQ(frames[1].pair_contacts.size(), 98u);
  EXPECT_EQ(frames[1].wall_contacts.size(), 45u);
}

TEST(LiggghtsDump, StaticPileObeysContactLawAndForceBalance) {
  const auto frames = read_liggghts_dump(fixture_options());
  const Snapshot& s = frames.back();
  std::map<std::int64_t, std::size_t> row;
  for (std::size_t k = 0; k < s.size(); ++k) row[s.id[k]] = k;
  std::vector<Vec3> net(s.size());
  for (std::size_t k = 0; k < s.size(); ++k) net[k] = {0.0, 0.0, -s.mass[k] * kGravity};

  const auto& p = s.pair_contacts;
  for (std::size_t c = 0; c < p.size(); ++c) {
    const std::size_t i = row.at(p.i[c]), j = row.at(p.j[c]);
    const Vec3 f = at(p.force, c), b = at(p.branch, c);
    const double dist = norm(b);
    const double overlap = s.radius[i] + s.radius[j] - dist;
    ASSERT_GT(overlap, 0.0) << "pair " << p.i[c] << "-" << p.j[c];
    const Vec3 n = b / dist;
    const double fn = dot(f, n);  // > 0: i is pushed away from j (force on i from j)
    EXPECT_NEAR(fn / (kKn * overlap), 1.0, 5e-3) << "pair " << p.i[c] << "-" << p.j[c];
    EXPECT_LE(norm(f - fn * n), kMu * fn * (1 + 1e-6));  // Coulomb
    net[i] += f;
    net[j] -= f;
  }
  const auto& w = s.wall_contacts;
  const double plane[5][2] = {{2, 0.0}, {0, -kHalfWidth}, {0, kHalfWidth}, {1, -kHalfWidth}, {1, kHalfWidth}};
  for (std::size_t c = 0; c < w.size(); ++c) {
    const std::size_t k = row.at(w.id[c]);
    ASSERT_GE(w.wall[c], 0);
    ASSERT_LT(w.wall[c], 5);
    const auto axis = static_cast<int>(plane[w.wall[c]][0]);
    const Vec3 point = at(w.point, c);
    EXPECT_NEAR(point[axis], plane[w.wall[c]][1], 1e-12) << "wall contact " << c;
    const Vec3 from_wall = s.pos(k) - point;
    const double overlap = s.radius[k] - norm(from_wall);
    ASSERT_GT(overlap, 0.0);
    EXPECT_NEAR(dot(at(w.force, c), from_wall / norm(from_wall)) / (kKn * overlap), 1.0, 5e-3);
    net[k] += at(w.force, c);
  }
  // At rest, contact forces carry every grain's weight: residual below 1% of m g for each grain.
  // (A reversed pair force would leave residuals of order 2 m g.)
  double worst = 0.0;
  for (std::size_t k = 0; k < s.size(); ++k) worst = std::max(worst, norm(net[k]) / (s.mass[k] * kGravity));
  EXPECT_LT(worst, 0.01);
}

TEST(LiggghtsDump, SurvivesRoundTripThroughSnapshotFile) {
  TempDir dir;
  const auto frames = read_liggghts_dump(fixture_options());
  write_snapshot_file(dir.file("s.h5"), frames[1], {});
  const Snapshot back = read_snapshot_file(dir.file("s.h5"));
  EXPECT_EQ(back.position, frames[1].position);
  EXPECT_EQ(back.pair_contacts.branch, frames[1].pair_contacts.branch);
  EXPECT_EQ(back.wall_contacts.wall, frames[1].wall_contacts.wall);
}

TEST(LiggghtsDump, ColumnsInAnyOrderAndSubsetsOfComputeValues) {
  TempDir dir;
  // Atoms: the last frame with columns permuted, diameter instead of radius, no spin.
  const auto rows = plain_rows(kFixture + "atoms.dump")[1];
  std::string atoms = "ITEM: TIMESTEP\n1000000\nITEM: NUMBER OF ATOMS\n60\nITEM: BOX BOUNDS ff ff ff\n"
                      "-0.07 0.07\n-0.07 0.07\n-0.01 0.61\nITEM: ATOMS mass vz z vy y vx x type diameter id\n";
  for (const auto& r : rows)
    atoms += fmt::format("{:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} 1 {:.17g} {}\n", r[12], r[7], r[4],
                         r[6], r[3], r[5], r[2], 2 * r[11], static_cast<long>(r[0]));
  io_test::write_text(dir.file("atoms.dump"), atoms);
  // Pairs: only force and ids, labelled by their compute index, in another order.
  const auto prow = plain_rows(kFixture + "pairs.dump")[1];
  std::string pairs = fmt::format("ITEM: TIMESTEP\n1000000\nITEM: NUMBER OF ENTRIES\n{}\nITEM: BOX BOUNDS ff ff ff\n"
                                  "-0.07 0.07\n-0.07 0.07\n-0.01 0.61\nITEM: ENTRIES c_pgl[12] c_pgl[8] c_pgl[10] "
                                  "c_pgl[7] c_pgl[11]\n",
                                  prow.size());
  for (const auto& r : prow)
    pairs += fmt::format("{:.17g} {} {:.17g} {} {:.17g}\n", r[11], static_cast<long>(r[7]), r[9],
                         static_cast<long>(r[6]), r[10]);
  io_test::write_text(dir.file("pairs.dump"), pairs);
  LiggghtsDumpOptions o;
  o.atoms_path = dir.file("atoms.dump");
  o.pairs_path = dir.file("pairs.dump");
  o.timestep = 1e-6;
  const auto mine = read_liggghts_dump(o);
  const auto ref = read_liggghts_dump(fixture_options());
  ASSERT_EQ(mine.size(), 1u);
  EXPECT_EQ(mine[0].id, ref[1].id);
  EXPECT_EQ(mine[0].position, ref[1].position);
  EXPECT_EQ(mine[0].velocity, ref[1].velocity);
  EXPECT_EQ(mine[0].radius, ref[1].radius);
  EXPECT_EQ(mine[0].mass, ref[1].mass);
  EXPECT_TRUE(mine[0].angular_velocity.empty());
  EXPECT_EQ(mine[0].pair_contacts.i, ref[1].pair_contacts.i);
  EXPECT_EQ(mine[0].pair_contacts.force, ref[1].pair_contacts.force);
  EXPECT_EQ(mine[0].pair_contacts.branch, ref[1].pair_contacts.branch);
  EXPECT_TRUE(mine[0].wall_contacts.id.empty());
}

TEST(LiggghtsDump, PeriodicBranchUsesMinimumImage) {
  TempDir dir;
  io_test::write_text(dir.file("a.dump"),
                      "ITEM: TIMESTEP\n7\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp ff ff\n0 1\n0 1\n0 1\n"
                      "ITEM: ATOMS id x y z vx vy vz radius mass\n"
                      "1 0.01 0.5 0.5 0 0 0 0.02 1\n2 0.99 0.5 0.5 0 0 0 0.02 1\n");
  io_test::write_text(dir.file("p.dump"),
                      "ITEM: TIMESTEP\n7\nITEM: NUMBER OF ENTRIES\n1\nITEM: BOX BOUNDS pp ff ff\n0 1\n0 1\n0 1\n"
                      "ITEM: ENTRIES c_c[1] c_c[2] c_c[3] c_c[4] c_c[5] c_c[6]\n1 2 1 5 0 0\n");
  LiggghtsDumpOptions o{dir.file("a.dump"), dir.file("p.dump"), "", {"id", "force"}, {}, 3, 1e-3, {}};
  const auto f = read_liggghts_dump(o);
  ASSERT_EQ(f.size(), 1u);
  EXPECT_NEAR(f[0].pair_contacts.branch[0], 0.02, 1e-12);  // not -0.98
  EXPECT_DOUBLE_EQ(f[0].time, 7e-3);
}

TEST(LiggghtsDump, PeriodicFlagsOfEveryAxisSurviveLongBoundLines) {
  // Found by fuzz/fuzz_liggghts_dump (a heap-use-after-free): the y and z flags of BOX BOUNDS were
  // read after the bound lines had replaced the header line, so with bounds written at full
  // precision (as LAMMPS does) y and z lost "pp" and the branch vectors silently skipped the
  // minimum image. Pairs across the y and the z boundary must come out wrapped.
  TempDir dir;
  const std::string box = "ITEM: BOX BOUNDS pp pp pp\n"
                          "-5.0000000000000000e-01 5.0000000000000000e-01\n"
                          "-5.0000000000000000e-01 5.0000000000000000e-01\n"
                          "0.0000000000000000e+00 1.0000000000000000e+00\n";
  io_test::write_text(dir.file("a.dump"), "ITEM: TIMESTEP\n7\nITEM: NUMBER OF ATOMS\n3\n" + box +
                                              "ITEM: ATOMS id x y z vx vy vz radius mass\n"
                                              "1 0 -0.49 0.01 0 0 0 0.02 1\n2 0 0.49 0.01 0 0 0 0.02 1\n"
                                              "3 0 -0.49 0.99 0 0 0 0.02 1\n");
  io_test::write_text(dir.file("p.dump"), "ITEM: TIMESTEP\n7\nITEM: NUMBER OF ENTRIES\n2\n" + box +
                                              "ITEM: ENTRIES c_c[1] c_c[2] c_c[3] c_c[4] c_c[5] c_c[6]\n"
                                              "1 2 1 5 0 0\n1 3 1 0 0 5\n");
  LiggghtsDumpOptions o{dir.file("a.dump"), dir.file("p.dump"), "", {"id", "force"}, {}, 3, 1e-3, {}};
  const auto f = read_liggghts_dump(o);
  ASSERT_EQ(f.size(), 1u);
  const auto& b = f[0].pair_contacts.branch;
  ASSERT_EQ(b.size(), 6u);
  EXPECT_NEAR(b[1], 0.02, 1e-12);  // y: not -0.98
  EXPECT_NEAR(b[5], 0.02, 1e-12);  // z: not -0.98
}

namespace {

struct BadDump {
  const char* what;
  std::string atoms;
  std::string pairs;  // empty: no pair file
  std::string expected;  // substring of the message, with "{a}" / "{p}" for the file paths
};

const char* kHead = "ITEM: TIMESTEP\n10\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\n";
const char* kCols = "ITEM: ATOMS id x y z vx vy vz radius mass\n";
const char* kAtom1 = "1 0.1 0.1 0.1 0 0 0 0.05 1\n";
const char* kAtom2 = "2 0.2 0.1 0.1 0 0 0 0.05 1\n";
const char* kPairHead = "ITEM: TIMESTEP\n10\nITEM: NUMBER OF ENTRIES\n1\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\n"
                        "ITEM: ENTRIES c_p[1] c_p[2] c_p[3] c_p[4] c_p[5] c_p[6]\n";

std::string good_atoms() { return std::string(kHead) + kCols + kAtom1 + kAtom2; }

}  // namespace

TEST(LiggghtsDump, MalformedInputsNameFileAndLine) {
  const std::vector<BadDump> cases = {
      {"missing mass column", std::string(kHead) + "ITEM: ATOMS id x y z vx vy vz radius\n" + kAtom1 + kAtom2, "",
       "{a}:9: no column 'mass'"},
      {"short row", std::string(kHead) + kCols + kAtom1 + "2 0.2 0.1 0.1 0 0 0 0.05\n", "",
       "{a}:11: expected 9 values"},
      {"not a number", std::string(kHead) + kCols + kAtom1 + "2 0.2 abc 0.1 0 0 0 0.05 1\n", "",
       "{a}:11: column 'y': 'abc' is not a finite number"},
      {"nan position", std::string(kHead) + kCols + kAtom1 + "2 0.2 nan 0.1 0 0 0 0.05 1\n", "",
       "{a}:11: column 'y': 'nan' is not a finite number"},
      {"truncated frame", std::string(kHead) + kCols + kAtom1, "", "{a}:10: file ends after 1 of the 2 atoms"},
      {"duplicate id", std::string(kHead) + kCols + kAtom1 + kAtom1, "", "{a}:11: atom id 1 appears twice"},
      {"fractional id", std::string(kHead) + kCols + kAtom1 + "2.5 0.2 0.1 0.1 0 0 0 0.05 1\n", "",
       "{a}:11: column 'id': '2.5' is not an integer"},
      {"negative radius", std::string(kHead) + kCols + kAtom1 + "2 0.2 0.1 0.1 0 0 0 -0.05 1\n", "",
       "{a}:11: atom 2 has radius -0.05"},
      {"garbage instead of item", "TIMESTEP 10\n", "", "{a}:1: expected an 'ITEM:' line"},
      {"next frame starts early", std::string(kHead) + kCols + kAtom1 + kHead, "",
       "{a}:11: frame of step 10 announces 2 atoms but holds 1"},
      {"triclinic box", "ITEM: TIMESTEP\n10\nITEM: NUMBER OF ATOMS\n0\nITEM: BOX BOUNDS xy xz yz pp pp pp\n", "",
       "{a}:5: only orthogonal boxes"},
      // Found by fuzz/fuzz_liggghts_dump: these gave NaN or infinite positions and branch vectors.
      {"empty periodic box", "ITEM: TIMESTEP\n10\nITEM: NUMBER OF ATOMS\n0\nITEM: BOX BOUNDS pp ff ff\n1 1\n", "",
       "{a}:6: the box must have a finite, non-zero size: bounds '1 1'"},
      {"overflowing box", "ITEM: TIMESTEP\n10\nITEM: NUMBER OF ATOMS\n0\nITEM: BOX BOUNDS ff ff ff\n-1e308 1e308\n", "",
       "{a}:6: the box must have a finite, non-zero size"},
      {"overflowing scaled position",
       "ITEM: TIMESTEP\n10\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS ff ff ff\n0 1e300\n0 1\n0 1\n"
       "ITEM: ATOMS id xs y z vx vy vz radius mass\n1 1e10 0.1 0.1 0 0 0 0.05 1\n",
       "", "{a}:10: column 'xs': the position overflows"},
      {"overflowing branch vector",
       std::string(kHead) + kCols + "1 -1e308 0.1 0.1 0 0 0 0.05 1\n2 1e308 0.1 0.1 0 0 0 0.05 1\n",
       std::string(kPairHead) + "1 2 0 1 0 0\n", "{p}:10: the branch vector of pair (1, 2) overflows"},
      // Found by fuzz/fuzz_liggghts_dump: the arrays were sized to the announced count at once.
      {"huge atom count", "ITEM: TIMESTEP\n10\nITEM: NUMBER OF ATOMS\n1000000000000\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\n" +
                              std::string(kCols) + kAtom1,
       "", "{a}:10: file ends after 1 of the 1000000000000 atoms"},
      {"huge entry count", good_atoms(),
       "ITEM: TIMESTEP\n10\nITEM: NUMBER OF ENTRIES\n1000000000000\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\n"
       "ITEM: ENTRIES c_p[1] c_p[2] c_p[3] c_p[4] c_p[5] c_p[6]\n1 2 0 1 0 0\n",
       "{p}:10: file ends after 1 of the 1000000000000 entries"},
      {"contact with unknown atom", good_atoms(), std::string(kPairHead) + "1 3 0 1 0 0\n",
       "{p}:10: particle id 3 is not in the atoms frame of step 10"},
      {"pair listed twice", good_atoms(),
       "ITEM: TIMESTEP\n10\nITEM: NUMBER OF ENTRIES\n2\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\n"
       "ITEM: ENTRIES c_p[1] c_p[2] c_p[3] c_p[4] c_p[5] c_p[6]\n1 2 0 1 0 0\n2 1 0 -1 0 0\n",
       "{p}:11: pair (1, 2) appears twice in the frame of step 10 (first at line 10)"},
      {"self contact", good_atoms(), std::string(kPairHead) + "2 2 0 1 0 0\n", "{p}:10: contact of particle 2 with itself"},
      {"contact file at another step", good_atoms(),
       "ITEM: TIMESTEP\n20\nITEM: NUMBER OF ENTRIES\n0\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\nITEM: ENTRIES c_p[1]\n",
       "{p}:1: frame of step 20 where the atoms file has step 10"},
      {"contact column beyond compute", good_atoms(),
       "ITEM: TIMESTEP\n10\nITEM: NUMBER OF ENTRIES\n0\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\nITEM: ENTRIES c_p[1] c_p[9]\n",
       "{p}:9: column 'c_p[9]' is beyond the 6 values"},
      {"contact file lacks forces", good_atoms(),
       "ITEM: TIMESTEP\n10\nITEM: NUMBER OF ENTRIES\n0\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\nITEM: ENTRIES c_p[1] c_p[2]\n",
       "{p}:9: no column holds the contact force"},
  };
  for (const auto& c : cases) {
    TempDir dir;
    const std::string a = dir.file("atoms.dump"), p = dir.file("pairs.dump");
    io_test::write_text(a, c.atoms);
    LiggghtsDumpOptions o;
    o.atoms_path = a;
    o.pair_keywords = {"id", "force"};
    o.timestep = 1e-6;
    if (!c.pairs.empty()) {
      io_test::write_text(p, c.pairs);
      o.pairs_path = p;
    }
    std::string expected = c.expected;
    for (auto [key, value] : {std::pair{std::string("{a}"), a}, {std::string("{p}"), p}})
      if (auto pos = expected.find(key); pos != std::string::npos) expected.replace(pos, key.size(), value);
    const std::string msg = io_error_of([&] { read_liggghts_dump(o); });
    EXPECT_NE(msg.find(expected), std::string::npos) << c.what << "\n  got: " << msg << "\n  want: " << expected;
    if (std::getenv("HOURGLASS_SHOW_MESSAGES")) std::printf("%-28s %s\n", c.what, msg.c_str());
  }
}

TEST(LiggghtsDump, FrameCountsOfAtomAndContactFilesMustAgree) {
  TempDir dir;
  const std::string a = dir.file("atoms.dump"), p = dir.file("pairs.dump");
  io_test::write_text(a, good_atoms() + good_atoms());
  io_test::write_text(p, std::string(kPairHead) + "1 2 0 1 0 0\n");
  LiggghtsDumpOptions o{a, p, "", {"id", "force"}, {}, 3, 1e-6, {}};
  std::string msg = io_error_of([&] { read_liggghts_dump(o); });
  EXPECT_NE(msg.find(p + ": file ends before the frame of step 10 (" + a + ":12)"), std::string::npos) << msg;

  io_test::write_text(a, good_atoms());
  io_test::write_text(p, std::string(kPairHead) + "1 2 0 1 0 0\n" + kPairHead + "1 2 0 1 0 0\n");
  msg = io_error_of([&] { read_liggghts_dump(o); });
  EXPECT_NE(msg.find(p + ":11: frame of step 10 after the last frame of the atoms file"), std::string::npos) << msg;

  o.pairs_path.clear();
  o.timestep = 0.0;
  msg = io_error_of([&] { read_liggghts_dump(o); });
  EXPECT_NE(msg.find(a + ":1: the dump has no 'ITEM: TIME'"), std::string::npos) << msg;

  o.pair_keywords = {"id", "forces"};
  o.pairs_path = p;
  msg = io_error_of([&] { read_liggghts_dump(o); });
  EXPECT_NE(msg.find("compute keyword 'forces' is not supported"), std::string::npos) << msg;
}

TEST(LiggghtsDump, ReadsLammpsTimeItem) {
  TempDir dir;
  io_test::write_text(dir.file("a.dump"), "ITEM: TIME\n0.125\n" + good_atoms());
  LiggghtsDumpOptions o;
  o.atoms_path = dir.file("a.dump");
  const auto f = read_liggghts_dump(o);
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].time, 0.125);
  EXPECT_FALSE(f[0].has_contacts);
}
