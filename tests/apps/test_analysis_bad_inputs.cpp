// Issue 22: bad inputs to `hourglass analyze`, `sweep` and `cg`, driven as a user would. Each case
// gives the command, the fragments its message must hold, and checks that it exited 2 and wrote
// nothing: the scratch directory's files are byte-identical before and after (an earlier
// analysis.json included), and no output file appeared.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "apps_test_util.hpp"
#include "hourglass/core/snapshot.hpp"
#include "hourglass/io/snapshot_file.hpp"

namespace fs = std::filesystem;
using appstest::read_text;
using appstest::write_text;

namespace {

std::map<std::string, std::string> tree(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) out[e.path().string()] = read_text(e.path());
  return out;
}

struct Result {
  int status;
  std::string err;
};

Result run_cli(const std::string& args, const fs::path& err_file) {
  const std::string cmd = std::string(HOURGLASS_BINARY) + " " + args + " > /dev/null 2> " + err_file.string();
  const int raw = std::system(cmd.c_str());
  return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, read_text(err_file)};
}

// A run directory as `hourglass run` leaves it, without snapshots (enough for every check that
// comes before the coarse-graining).
void fake_run(const fs::path& dir, double outlet, const std::string& extra_config) {
  fs::create_directories(dir / "snapshots");
  write_text(dir / "run_info.json",
             fmt::format("{{\"geometry\": \"cylinder\", \"particle_radius\": 0.01, \"particle_density\": 2500, "
                         "\"gravity\": 9.81, \"silo_radius\": 0.16, \"outlet_radius\": {}, \"dt\": 1e-5, "
                         "\"t_open\": 0.5, \"t_end\": 0.6, \"snapshot_start\": 0.0}}\n",
                         outlet));
  write_text(dir / "config.toml", fmt::format("[outlet]\nradius = {}\n{}", outlet, extra_config));
  std::string log = "time,step,discharged_mass,discharged_count,column_height,kinetic_energy,contacts\n";
  for (int k = 0; k <= 10; ++k) log += fmt::format("{},{},{},0,0.4,1,0\n", 0.5 + 0.01 * k, 50000 + 1000 * k, 0.1 * k);
  write_text(dir / "discharge.csv", log);
}

const char* kCg = R"([input]
{}
[kernel]
width = {}
[grid]
kind = "cartesian"
x_min = 0.0
x_max = 1.0
x_points = 5
y_min = 0.0
y_max = 1.0
y_points = 5
z_min = 0.0
z_max = 1.0
z_points = 5
[fields]
contact_stress = false
[statistics]
block_size = 1
[output]
path = "{}"
)";

struct BadInput {
  std::string what;
  std::string args;                   // after `hourglass`
  std::vector<std::string> expected;  // fragments of stderr
  std::string must_not_exist;         // an output that must not appear ("" for none)
  bool by_parser = false;             // refused by the option parser (its own message and status)
};

}  // namespace

TEST(AnalysisBadInputs, EachIsRefusedClearlyAndWritesNothing) {
  const fs::path root = fs::temp_directory_path() / ("hourglass_analysis_bad_" + std::to_string(::getpid()));
  fs::remove_all(root);
  const fs::path scratch = root / "scratch", err = root / "stderr.txt";
  fs::create_directories(scratch);

  // A sweep of two runs, an earlier analysis.json, and sweeps whose runs differ in gravity or
  // re-insertion.
  const fs::path sweep = scratch / "sweep";
  fake_run(sweep / "R04", 0.04, "");
  fake_run(sweep / "R05", 0.05, "");
  write_text(sweep / "analysis.json", "{\"earlier\": true}\n");
  fake_run(scratch / "gravity" / "R04", 0.04, "");
  fake_run(scratch / "gravity" / "R05", 0.05, "[run]\ngravity = 1.62\n");
  fake_run(scratch / "reinsert" / "R04", 0.04, "[reinsert]\nvelocity = 0.0\n");
  fake_run(scratch / "reinsert" / "R05", 0.05, "[reinsert]\nvelocity = -100.0\n");

  // Inputs of `hourglass cg`: snapshots with 1e200 m/s or a negative radius, tracking data
  // whose every detection is alone in its track.
  hourglass::Snapshot snap;
  for (int i = 0; i < 20; ++i) {
    snap.id.push_back(i);
    snap.position.insert(snap.position.end(), {0.05 * i, 0.5, 0.5});
    snap.velocity.insert(snap.velocity.end(), {1e200, 0.0, -1e200});
    snap.angular_velocity.insert(snap.angular_velocity.end(), {0.0, 0.0, 0.0});
    snap.radius.push_back(0.02);
    snap.mass.push_back(1e-3);
  }
  fs::create_directories(scratch / "fast" / "snapshots");
  hourglass::write_snapshot_file((scratch / "fast" / "snapshots" / "snap_000000000000.h5").string(), snap, {});
  for (double& v : snap.velocity) v = 0.1;
  snap.radius[7] = -0.02;
  fs::create_directories(scratch / "negative" / "snapshots");
  hourglass::write_snapshot_file((scratch / "negative" / "snapshots" / "snap_000000000000.h5").string(), snap, {});
  std::string csv = "frame,time,id,x,y\n";
  for (int f = 0; f < 4; ++f)
    for (int i = 0; i < 5; ++i) csv += fmt::format("{},{},{},{},0.5\n", f, 0.01 * f, 10 * f + i, 0.2 * i);
  write_text(scratch / "untracked.csv", csv);
  const std::string hourglass_input = "format = \"hourglass\"\npath = \"{}\"";
  const std::string tracking_input =
      "format = \"tracking_csv\"\npath = \"untracked.csv\"\nparticle_radius = 0.01\nparticle_mass = 1e-3";
  auto cg_deck = [&](const std::string& name, const std::string& input, const std::string& width) {
    write_text(scratch / (name + ".toml"), fmt::format(fmt::runtime(kCg), input, width, name + ".h5"));
    return "cg " + (scratch / (name + ".toml")).string() + " --quiet";
  };
  const std::string fast = cg_deck("cg_fast", fmt::format(fmt::runtime(hourglass_input), "fast"), "0.2");
  const std::string negative = cg_deck("cg_negative", fmt::format(fmt::runtime(hourglass_input), "negative"), "0.2");
  const std::string narrow = cg_deck("cg_narrow", fmt::format(fmt::runtime(hourglass_input), "negative"), "1e-9");
  {
    // Tracking data lie in the x-y plane: a planar grid instead of the cube.
    std::string deck = fmt::format(fmt::runtime(kCg), tracking_input, "0.2", "cg_untracked.h5");
    deck.replace(deck.find("kind = \"cartesian\""), 18, "kind = \"planar\"\nplane = \"xy\"");
    deck.erase(deck.find("z_min"), deck.find("[fields]") - deck.find("z_min"));
    write_text(scratch / "cg_untracked.toml", deck);
  }
  const std::string untracked = "cg " + (scratch / "cg_untracked.toml").string() + " --quiet";

  const std::string tiny = std::string(HOURGLASS_SOURCE_DIR) + "/examples/tiny.toml";
  const std::string s = sweep.string();
  const std::vector<BadInput> cases = {
      {"analyze --t-begin nan", "analyze " + s + " --t-begin nan", {"--t-begin", "finite"}, ""},
      {"analyze --t-begin inf", "analyze " + s + " --t-begin inf", {"--t-begin"}, ""},
      {"analyze --t-begin -1", "analyze " + s + " --t-begin -1", {"--t-begin", "out of range"}, ""},
      {"analyze --acceleration-dt -0.01", "analyze " + s + " --acceleration-dt -0.01", {"--acceleration-dt", "positive"}, ""},
      {"analyze --acceleration-dt nan", "analyze " + s + " --acceleration-dt nan", {"--acceleration-dt"}, ""},
      {"analyze --acceleration-dt 0", "analyze " + s + " --acceleration-dt 0", {"--acceleration-dt"}, ""},
      {"analyze --width nan", "analyze " + s + " --width nan", {"--width"}, ""},
      {"analyze --spacing nan", "analyze " + s + " --spacing nan", {"--spacing"}, ""},
      {"analyze --maps-radius -1", "analyze " + s + " --maps-radius -1", {"--maps-radius"}, ""},
      {"analyze --max-snapshots -1", "analyze " + s + " --max-snapshots -1", {"--max-snapshots", "not in range"}, "", true},
      {"analyze --blocks nan", "analyze " + s + " --blocks nan", {"--blocks"}, "", true},
      {"analyze kernel below the grid", "analyze " + s + " --width 0.1 --cutoff 1 --spacing 10", {"--width", "half a cell"}, ""},
      {"analyze --out with a bad option", "analyze " + s + " --t-begin nan --out " + (root / "x.json").string(),
       {"--t-begin"}, (root / "x.json").string()},
      {"analyze runs with other gravity", "analyze " + (scratch / "gravity").string(),
       {"not runs of one sweep", "run.gravity", "1.62"}, (scratch / "gravity" / "analysis.json").string()},
      {"analyze runs with other re-insertion", "analyze " + (scratch / "reinsert").string(),
       {"reinsert.velocity", "-100"}, (scratch / "reinsert" / "analysis.json").string()},
      {"sweep: the last radius too large", "sweep " + tiny + " --out " + (root / "sw").string() + " --radii-rp 4,5,40",
       {"outlet.radius", "40 r_p", "silo radius", "nothing was run"}, (root / "sw").string()},
      {"sweep: a bad --set", "sweep " + tiny + " --out " + (root / "sw").string() + " --radii-rp 4 --set contact.kn=-1",
       {"contact.kn", "out of range", "nothing was run"}, (root / "sw").string()},
      {"cg: 1e200 m/s", fast, {"overflow"}, (scratch / "cg_fast.h5").string()},
      {"cg: a negative radius", negative, {"invalid radius"}, (scratch / "cg_negative.h5").string()},
      {"cg: a kernel of 1e-9 m", narrow, {"kernel.width", "half a grid cell"}, (scratch / "cg_narrow.h5").string()},
      {"cg: every detection alone in its track", untracked,
       {"cg: warning:", "alone in their track", "no velocity could be formed", "nothing written"},
       (scratch / "cg_untracked.h5").string()},
  };
  const auto before = tree(scratch);
  for (const auto& c : cases) {
    const Result r = run_cli(c.args, err);
    if (c.by_parser) {
      EXPECT_NE(r.status, 0) << c.what << ": " << r.err;
    } else {
      EXPECT_EQ(r.status, 2) << c.what << ": " << r.err;
      EXPECT_NE(r.err.find("hourglass: error:"), std::string::npos) << c.what << ": " << r.err;
    }
    for (const auto& f : c.expected)
      EXPECT_NE(r.err.find(f), std::string::npos) << c.what << ": '" << f << "' not in: " << r.err;
    EXPECT_EQ(tree(scratch), before) << c.what << " changed or added files";
    if (!c.must_not_exist.empty()) {
      EXPECT_FALSE(fs::exists(c.must_not_exist)) << c.what;
    }
  }
  if (!::testing::Test::HasFailure()) fs::remove_all(root);  // kept for a look when a case failed
}
