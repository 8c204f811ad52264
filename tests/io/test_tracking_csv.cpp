#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include <fmt/format.h>

#include "hourglass/core/error.hpp"
#include "hourglass/io/snapshot_file.hpp"
#include "hourglass/io/tracking_csv.hpp"
#include "io_test_util.hpp"

using namespace hourglass;
using io_test::io_error_of;
using io_test::TempDir;

namespace {

constexpr double kDt = 0.004;  // s between frames
constexpr double kRadius = 0.0005, kMass = 4.1e-6;

// Uniformly accelerated grains: x = x0 + u t + a t^2 / 2. A central difference of a quadratic is
// exact (u + a t); a one-sided one is off by a dt / 2, which the tests tell apart.
struct Grain {
  std::int64_t id;
  double x0, y0, u, w, ax, ay;
  double x(double t) const { return x0 + u * t + 0.5 * ax * t * t; }
  double y(double t) const { return y0 + w * t + 0.5 * ay * t * t; }
};

const std::vector<Grain> kGrains = {
    {7, 0.010, 0.200, 0.05, -0.30, 0.0, -9.81},
    {3, -0.020, 0.150, -0.02, -0.10, 0.5, -4.0},
    {11, 0.000, 0.100, 0.00, -0.70, 0.0, -9.81},
};

TrackingCsvOptions options(const std::string& path) {
  TrackingCsvOptions o;
  o.path = path;
  o.particle_radius = kRadius;
  o.particle_mass = kMass;
  return o;
}

// frames 0..last; `present(id, frame)` decides which detections exist.
template <class Present>
std::string make_csv(int last, Present present, const std::string& header = "frame,time,id,x,y") {
  std::string csv = header + "\n";
  for (int f = 0; f <= last; ++f)
    for (const auto& g : kGrains)
      if (present(g.id, f)) {
        const double t = f * kDt;
        csv += fmt::format("{},{:.17g},{},{:.17g},{:.17g}\n", f, t, g.id, g.x(t), g.y(t));
      }
  return csv;
}

const Grain& grain(std::int64_t id) {
  for (const auto& g : kGrains)
    if (g.id == id) return g;
  throw std::runtime_error("no grain");
}

// Velocity of `id` in snapshot s.
std::pair<double, double> vel(const Snapshot& s, std::int64_t id) {
  for (std::size_t k = 0; k < s.size(); ++k)
    if (s.id[k] == id) return {s.velocity[3 * k], s.velocity[3 * k + 1]};
  throw std::runtime_error(fmt::format("id {} not in frame {}", id, s.step));
}

bool has(const Snapshot& s, std::int64_t id) {
  for (auto v : s.id)
    if (v == id) return true;
  return false;
}

}  // namespace

TEST(TrackingCsv, CentralDifferencesInsideOneSidedAtTrackEnds) {
  TempDir dir;
  io_test::write_text(dir.file("t.csv"), make_csv(5, [](std::int64_t, int) { return true; }));
  std::vector<std::string> warnings;
  const auto frames = read_tracking_csv(options(dir.file("t.csv")), &warnings);
  ASSERT_EQ(frames.size(), 6u);
  for (const auto& s : frames) {
    EXPECT_EQ(s.dim, 2);
    EXPECT_FALSE(s.has_contacts);
    ASSERT_EQ(s.size(), 3u);
    const double t = static_cast<double>(s.step) * kDt;
    EXPECT_NEAR(s.time, t, 1e-15);
    for (std::size_t k = 0; k < s.size(); ++k) {
      const Grain& g = grain(s.id[k]);
      EXPECT_EQ(s.position[3 * k + 2], 0.0);
      EXPECT_EQ(s.velocity[3 * k + 2], 0.0);
      EXPECT_EQ(s.radius[k], kRadius);
      EXPECT_EQ(s.mass[k], kMass);
      EXPECT_NEAR(s.position[3 * k], g.x(t), 1e-15);
      // Interior: exact; first frame forward (t + dt/2), last frame backward (t - dt/2).
      const double te = s.step == 0 ? t + kDt / 2 : s.step == 5 ? t - kDt / 2 : t;
      EXPECT_NEAR(s.velocity[3 * k], g.u + g.ax * te, 1e-9) << "frame " << s.step << " id " << g.id;
      EXPECT_NEAR(s.velocity[3 * k + 1], g.w + g.ay * te, 1e-9) << "frame " << s.step << " id " << g.id;
    }
  }
  ASSERT_EQ(warnings.size(), 1u);  // the one-sided summary
  EXPECT_NE(warnings[0].find("6 detection(s) got a one-sided velocity"), std::string::npos) << warnings[0];
}

TEST(TrackingCsv, TrackBrokenByMissingFramesIsSplitAtTheGap) {
  TempDir dir;
  // id 7 is missing from frames 3 and 4; the whole of frame 7 is missing.
  io_test::write_text(dir.file("t.csv"), make_csv(9, [](std::int64_t id, int f) {
                        return f != 7 && !(id == 7 && (f == 3 || f == 4));
                      }));
  TrackingCsvReader reader(options(dir.file("t.csv")));
  std::map<std::int64_t, Snapshot> frames;
  Snapshot s;
  while (reader.next(s)) frames[s.step] = s;
  ASSERT_EQ(frames.size(), 9u);
  EXPECT_FALSE(frames.count(7));
  EXPECT_FALSE(has(frames[3], 7));
  auto expect_velocity = [&](int frame, std::int64_t id, double t_eval) {
    const Grain& g = grain(id);
    const auto v = vel(frames[frame], id);
    EXPECT_NEAR(v.first, g.u + g.ax * t_eval, 1e-9) << "frame " << frame << " id " << id;
    EXPECT_NEAR(v.second, g.w + g.ay * t_eval, 1e-9) << "frame " << frame << " id " << id;
  };
  expect_velocity(2, 7, 2 * kDt - kDt / 2);  // backward: the track stops after frame 2
  expect_velocity(5, 7, 5 * kDt + kDt / 2);  // forward: it resumes at frame 5
  expect_velocity(6, 3, 6 * kDt - kDt / 2);  // backward: frame 7 is missing
  expect_velocity(8, 3, 8 * kDt + kDt / 2);  // forward
  expect_velocity(4, 3, 4 * kDt);            // central, exact
  EXPECT_EQ(reader.isolated_count(), 0u);
}

TEST(TrackingCsv, IsolatedDetectionsFollowThePolicyAndAreReported) {
  TempDir dir;
  // id 11 is seen only at frame 2.
  const std::string csv = make_csv(4, [](std::int64_t id, int f) { return id != 11 || f == 2; });
  io_test::write_text(dir.file("t.csv"), csv);
  TrackingCsvOptions o = options(dir.file("t.csv"));
  std::vector<std::string> warnings;
  auto frames = read_tracking_csv(o, &warnings);
  ASSERT_EQ(frames.size(), 5u);
  EXPECT_FALSE(has(frames[2], 11));
  EXPECT_EQ(frames[2].size(), 2u);
  ASSERT_FALSE(warnings.empty());
  // Header at line 1, frames 0 and 1 with 2 rows each, then 7, 3, 11 of frame 2: line 8.
  ASSERT_EQ(warnings.size(), 2u);  // the isolated detection, the one-sided summary
  EXPECT_NE(warnings[0].find(dir.file("t.csv") + ":8: frame 2: 1 detection(s) alone in their track segment (ids 11): dropped"),
            std::string::npos)
      << warnings[0];

  o.isolated = IsolatedDetections::keep_at_rest;
  frames = read_tracking_csv(o, &warnings);
  ASSERT_TRUE(has(frames[2], 11));
  EXPECT_EQ(vel(frames[2], 11).first, 0.0);
  EXPECT_EQ(frames[2].mass.size(), 3u);
  EXPECT_NE(warnings[0].find("kept with velocity 0"), std::string::npos);

  o.isolated = IsolatedDetections::fail;
  const std::string msg = io_error_of([&] { read_tracking_csv(o); });
  EXPECT_NE(msg.find(dir.file("t.csv") + ":8: id 11 in frame 2 has no detection in frames 1 and 3"), std::string::npos)
      << msg;
}

TEST(TrackingCsv, GivenVelocitiesAndScalesAreUsed) {
  TempDir dir;
  // Pixels and milliseconds, extra column, comments, blank lines, any column order and case.
  io_test::write_text(dir.file("t.csv"),
                      "# camera 2\nID, Frame, Time, X, Y, quality, VX, VY\n"
                      "1, 10, 40, 100, 200, 0.9, 5, -7\n2, 10, 40, 150, 210, 0.8, 6, -8\n\n"
                      "1, 11, 44, 120, 172, 0.9, 5, -7\n");
  TrackingCsvOptions o = options(dir.file("t.csv"));
  o.length_scale = 1e-4;  // m per pixel
  o.time_scale = 1e-3;    // s per ms
  std::vector<std::string> warnings;
  const auto frames = read_tracking_csv(o, &warnings);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].step, 10);
  EXPECT_DOUBLE_EQ(frames[0].time, 0.040);
  EXPECT_DOUBLE_EQ(frames[0].position[3], 150 * 1e-4);
  EXPECT_DOUBLE_EQ(frames[0].velocity[3], 6 * 1e-4 / 1e-3);  // as given, not differenced
  EXPECT_DOUBLE_EQ(frames[1].velocity[1], -7 * 0.1);
  EXPECT_EQ(frames[1].size(), 1u);  // a lone detection with a given velocity is kept
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("columns ignored: quality"), std::string::npos) << warnings[0];
}

TEST(TrackingCsv, SpreadsheetExportWithByteOrderMarkAndQuotes) {
  TempDir dir;
  io_test::write_text(dir.file("t.csv"), "\xEF\xBB\xBF\"frame\",\"time\",\"id\",\"x\",\"y\"\r\n"
                                         "0,0,\"5\",0.1,0.2\r\n1,0.01,5,0.11,0.18\r\n");
  const auto frames = read_tracking_csv(options(dir.file("t.csv")));
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].id[0], 5);
  EXPECT_NEAR(frames[0].velocity[0], 1.0, 1e-12);
  EXPECT_NEAR(frames[1].velocity[1], -2.0, 1e-12);
}

TEST(TrackingCsv, SameDataThroughSnapshotFile) {
  TempDir dir;
  io_test::write_text(dir.file("t.csv"), make_csv(3, [](std::int64_t, int) { return true; }));
  const auto frames = read_tracking_csv(options(dir.file("t.csv")));
  write_snapshot_file(dir.file("s.h5"), frames[1], {});
  const Snapshot back = read_snapshot_file(dir.file("s.h5"));
  EXPECT_EQ(back.dim, 2);
  EXPECT_EQ(back.position, frames[1].position);
  EXPECT_EQ(back.velocity, frames[1].velocity);
  EXPECT_EQ(back.id, frames[1].id);
}

TEST(TrackingCsv, MalformedInputsNameFileAndLine) {
  struct Bad {
    const char* what;
    std::string csv;
    std::string expected;  // after "<path>:"
  };
  const std::string h = "frame,time,id,x,y\n";
  const std::vector<Bad> cases = {
      {"empty file", "", "0: empty file"},
      {"missing column", "frame,time,id,x\n0,0,1,0.1\n", "1: header has no column 'y'"},
      {"only vx", "frame,time,id,x,y,vx\n", "1: header has only one of vx, vy"},
      {"duplicate column", "frame,time,id,x,y,x\n", "1: column 'x' appears twice"},
      {"wrong field count", h + "0,0,1,0.1,0.2\n0,0,2,0.1\n", "3: expected 5 fields as in the header, found 4"},
      {"not a number", h + "0,0,1,0.1,0.2\n0,0,2,0.1,abc\n", "3: column 'y': 'abc' is not a finite number"},
      {"empty field", h + "0,0,1,,0.2\n", "2: column 'x' is empty"},
      {"fractional frame", h + "0.5,0,1,0.1,0.2\n", "2: column 'frame': '0.5' is not an integer"},
      {"duplicate id", h + "0,0,1,0.1,0.2\n0,0,2,0.1,0.2\n0,0,1,0.3,0.2\n", "4: id 1 appears twice in frame 0 (first at line 2)"},
      {"frames not grouped", h + "0,0,1,0.1,0.2\n1,0.1,1,0.1,0.2\n0,0,2,0.1,0.2\n", "4: frame 0 after frame 1 (line 3)"},
      {"time going back", h + "0,0.5,1,0.1,0.2\n1,0.4,1,0.1,0.2\n", "3: time of frame 1 is not after that of frame 0"},
      {"time varies in frame", h + "0,0,1,0.1,0.2\n0,0.001,2,0.1,0.2\n", "3: time differs from that of the first row of frame 0"},
      {"infinite coordinate", h + "0,0,1,inf,0.2\n", "2: column 'x': 'inf' is not a finite number"},
  };
  for (const auto& c : cases) {
    TempDir dir;
    const std::string path = dir.file("bad.csv");
    io_test::write_text(path, c.csv);
    const std::string msg = io_error_of([&] { read_tracking_csv(options(path)); });
    EXPECT_NE(msg.find(path + ":" + c.expected), std::string::npos) << c.what << "\n  got: " << msg;
    if (std::getenv("HOURGLASS_SHOW_MESSAGES")) std::printf("%-22s %s\n", c.what, msg.c_str());
  }
  // Found by fuzz/fuzz_tracking_csv: finite values and scales gave infinite velocities.
  const std::vector<std::pair<Bad, double>> overflows = {
      {{"scaled coordinate", h + "0,0,1,1e300,0.2\n", "2: column 'x': the value in SI units overflows"}, 1e10},
      {{"differenced velocity", h + "0,0,1,1,1\n1,1e-300,1,1e300,1\n", "2: id 1 in frame 0: the velocity differenced along its track overflows"}, 1.0},
      {{"given velocity", "frame,time,id,x,y,vx,vy\n0,0,1,1,1,1e300,0\n", "2: column 'vx': the value in SI units overflows"}, 1e10},
  };
  for (const auto& [c, length_scale] : overflows) {
    TempDir dir;
    const std::string path = dir.file("bad.csv");
    io_test::write_text(path, c.csv);
    TrackingCsvOptions o = options(path);
    o.length_scale = length_scale;
    const std::string msg = io_error_of([&] { read_tracking_csv(o); });
    EXPECT_NE(msg.find(path + ":" + c.expected), std::string::npos) << c.what << "\n  got: " << msg;
  }
  TempDir dir;
  TrackingCsvOptions o = options(dir.file("none.csv"));
  EXPECT_NE(io_error_of([&] { read_tracking_csv(o); }).find("none.csv: cannot open"), std::string::npos);
  io_test::write_text(dir.file("ok.csv"), h);
  o = options(dir.file("ok.csv"));
  o.particle_radius = 0.0;
  EXPECT_NE(io_error_of([&] { read_tracking_csv(o); }).find("particle_radius must be > 0 m"), std::string::npos);
}
