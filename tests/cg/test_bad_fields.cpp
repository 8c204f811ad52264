// Issue 22: inputs that used to give all-zero or NaN fields silently are now errors that name the
// problem, and a job refused for it writes nothing. Each case of the table: the input, a fragment
// of the expected message, and (for jobs) that no output file appeared.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "cg_test_util.hpp"
#include "hourglass/cg/accumulator.hpp"
#include "hourglass/cg/job.hpp"
#include "hourglass/core/error.hpp"

using namespace hourglass;
using namespace hourglass::cg;
namespace fs = std::filesystem;

namespace {

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

Settings cube_settings() {
  Settings s;
  s.width = 0.2;
  s.fields.contact_stress = false;
  s.grid = GridSpec::cartesian(Axis{0, 1, 5}, Axis{0, 1, 5}, Axis{0, 1, 5});
  return s;
}

Snapshot gas(int n = 40) { return cgtest::random_snapshot(3, n, {0, 0, 0}, {1, 1, 1}, 0.05, 0.3, 0); }

struct Case {
  std::string what;
  std::function<void()> run;
  std::string expected;
};

}  // namespace

TEST(BadFields, EveryCaseIsRefusedWithItsReason) {
  std::vector<Case> cases;
  cases.push_back({"width far below the grid spacing", [] {
                     Settings s = cube_settings();
                     s.width = 1e-9;
                     Accumulator acc(s);
                   },
                   "less than half a grid cell's diagonal"});
  cases.push_back({"1e200 velocities (the kinetic stress overflows)", [] {
                     Snapshot snap = gas();
                     for (double& v : snap.velocity) v = 1e200;
                     coarse_grain(cube_settings(), snap);
                   },
                   "overflow"});
  cases.push_back({"negative radius", [] {
                     Snapshot snap = gas();
                     snap.radius[3] = -snap.radius[3];
                     coarse_grain(cube_settings(), snap);
                   },
                   "invalid radius"});
  cases.push_back({"NaN radius", [] {
                     Snapshot snap = gas();
                     snap.radius[0] = std::nan("");
                     coarse_grain(cube_settings(), snap);
                   },
                   "invalid radius"});
  cases.push_back({"non-finite contact force", [] {
                     Snapshot snap = cgtest::random_snapshot(4, 40, {0, 0, 0}, {1, 1, 1}, 0.1, 0.5, 2);
                     ASSERT_GT(snap.pair_contacts.size(), 0u);
                     snap.pair_contacts.force[1] = std::numeric_limits<double>::infinity();
                     Settings s = cube_settings();
                     s.fields.contact_stress = true;
                     coarse_grain(s, snap);
                   },
                   "non-finite force"});
  cases.push_back({"1e200 contact forces", [] {
                     Snapshot snap = cgtest::random_snapshot(4, 40, {0, 0, 0}, {1, 1, 1}, 0.1, 0.5, 2);
                     for (double& f : snap.pair_contacts.force) f *= 1e307;
                     Settings s = cube_settings();
                     s.fields.contact_stress = true;
                     coarse_grain(s, snap);
                   },
                   "overflow"});
  for (const auto& c : cases) {
    const std::string msg = error_of(c.run);
    EXPECT_NE(msg.find(c.expected), std::string::npos) << c.what << ": '" << msg << "'";
  }
}

// The refused snapshot leaves the accumulator as it was: the next good one gives the same fields as
// a fresh accumulator would.
TEST(BadFields, RefusedSnapshotDoesNotEnterTheSums) {
  const Settings s = cube_settings();
  Accumulator acc(s);
  Snapshot bad = gas();
  bad.velocity[0] = 1e200;
  bad.velocity[3] = -1e200;
  EXPECT_THROW(acc.add(bad), Error);
  acc.add(gas());
  const FieldSet a = acc.result(), b = coarse_grain(s, gas());
  EXPECT_EQ(a.snapshots, 1u);
  for (const auto& f : a.fields)
    for (std::size_t k = 0; k < f.mean.size(); ++k)
      if (!std::isnan(f.mean[k])) {
        EXPECT_EQ(f.mean[k], b.field(f.name).mean[k]) << f.name;
      }
  // Every number is finite except where undefined as documented (V without mass).
  for (const auto& f : a.fields)
    for (double v : f.mean) EXPECT_TRUE(std::isfinite(v) || f.name == "velocity") << f.name;
}

// A width that resolves the grid passes (the bound is half a cell's diagonal, not the spacing).
TEST(BadFields, ResolutionBoundIsHalfTheCellDiagonal) {
  Settings s = cube_settings();  // spacing 0.25: half diagonal 0.2165
  s.cutoff = 1.0;
  s.width = 0.22;
  EXPECT_TRUE(kernel_resolution_problem(s).empty());
  s.width = 0.21;
  EXPECT_NE(kernel_resolution_problem(s).find("at least 0.216506"), std::string::npos) << kernel_resolution_problem(s);
  // A line grid: half the gap between its points.
  s.grid = GridSpec::line({0, 0, 0}, {0, 0, 1}, 11);
  s.width = 0.049;
  EXPECT_FALSE(kernel_resolution_problem(s).empty());
  s.width = 0.05;
  EXPECT_TRUE(kernel_resolution_problem(s).empty());
  // A free list of probes has no spacing to resolve.
  s.grid = GridSpec::point_list({{0, 0, 0}, {5, 0, 0}, {5, 7, 0}});
  s.width = 1e-9;
  EXPECT_TRUE(kernel_resolution_problem(s).empty());
}

namespace {

struct JobDir {
  fs::path path;
  JobDir() {
    static int counter = 0;
    path = fs::temp_directory_path() / fmt::format("hourglass_bad_fields_{}_{}", ::getpid(), counter++);
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~JobDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  void write(const std::string& name, const std::string& text) const { std::ofstream(path / name) << text; }
};

const char* kTrackingJob = R"([input]
format = "tracking_csv"
path = "tracks.csv"
particle_radius = 0.001
particle_mass = 1e-6
{}
[kernel]
width = {}
[grid]
kind = "planar"
plane = "xy"
x_min = {}
x_max = {}
x_spacing = 0.002
y_min = 0.0
y_max = 0.02
y_spacing = 0.002
[fields]
contact_stress = false
{}
[statistics]
block_size = 1
[output]
path = "out.h5"
)";

// Three frames of ten grains each; `tracked` = false gives every detection a fresh id.
std::string tracks(bool tracked) {
  std::string csv = "frame,time,id,x,y\n";
  for (int f = 0; f < 3; ++f)
    for (int i = 0; i < 10; ++i)
      csv += fmt::format("{},{},{},{},{}\n", f, 0.01 * f, tracked ? i : 100 * f + i, 0.002 * i, 0.01 + 0.001 * f);
  return csv;
}

struct JobCase {
  std::string what;
  bool tracked;
  std::string input_extra, width, x_lo, x_hi, fields_extra;
  std::string expected;
};

}  // namespace

TEST(BadFields, JobsWithoutContentWriteNothing) {
  const std::vector<JobCase> cases = {
      {"every detection alone in its track (dropped)", false, "", "0.002", "0.0", "0.02", "", "no velocity could be formed"},
      {"every detection alone in its track (kept at rest)", false, "isolated = \"keep_at_rest\"", "0.002", "0.0", "0.02",
       "", "alone in its track"},
      {"all dropped, density only", false, "", "0.002", "0.0", "0.02", "momentum = false\nkinetic_stress = false",
       "no particle is left"},
      {"grid away from every grain", true, "", "0.002", "5.0", "5.02", "", "density is zero at every grid point"},
      {"width 1e-9 m on a 2 mm grid", true, "", "1e-9", "0.0", "0.02", "", "kernel.width"},
  };
  for (const auto& c : cases) {
    JobDir dir;
    dir.write("tracks.csv", tracks(c.tracked));
    dir.write("job.toml", fmt::format(fmt::runtime(kTrackingJob), c.input_extra, c.width, c.x_lo, c.x_hi, c.fields_extra));
    std::vector<std::string> warnings;
    const std::string msg = error_of([&] {
      run_job(job_from_config(ConfigFile::load((dir.path / "job.toml").string())), {},
              [&](const std::string& w) { warnings.push_back(w); });
    });
    EXPECT_NE(msg.find(c.expected), std::string::npos) << c.what << ": '" << msg << "'";
    EXPECT_FALSE(fs::exists(dir.path / "out.h5")) << c.what;
    EXPECT_FALSE(fs::exists(dir.path / "out.xdmf")) << c.what;
    if (!c.tracked && c.width != "1e-9") {
      // The per-frame notes reach the caller, not only the output's metadata.
      EXPECT_EQ(warnings.size(), 3u) << c.what;
      for (const auto& w : warnings) EXPECT_NE(w.find("alone in their track"), std::string::npos) << w;
    }
  }
  // Tracked grains pass, with their velocities.
  JobDir dir;
  dir.write("tracks.csv", tracks(true));
  dir.write("job.toml", fmt::format(fmt::runtime(kTrackingJob), "", "0.002", "0.0", "0.02", ""));
  const FieldSet f = run_job(job_from_config(ConfigFile::load((dir.path / "job.toml").string())));
  EXPECT_EQ(f.snapshots, 3u);
  EXPECT_TRUE(fs::exists(dir.path / "out.h5"));
}
