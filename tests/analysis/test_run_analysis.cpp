// The whole `analyze` pipeline on synthetic run directories with known answers: a uniform gas whose
// horizontal velocity fluctuations peak on a parabolic dome (the kinetic-pressure maxima), whose
// grains accelerate downwards by a known a(h) (gamma), and whose discharge log grows linearly.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <random>
#include <functional>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "hourglass/analysis/json.hpp"
#include "hourglass/analysis/run_analysis.hpp"
#include "hourglass/core/error.hpp"
#include "hourglass/io/snapshot_file.hpp"

using namespace hourglass;
using namespace hourglass::analysis;
namespace fs = std::filesystem;

namespace {
constexpr double kRp = 0.01, kSilo = 16 * kRp, kHeight = 40 * kRp, kG = 9.81, kDensity = 2500.0;
constexpr double kDomeA = 1.2, kDomeB = 0.6, kGammaScale = 0.8, kRate = 3.0;

double accel_over_g(double h) { return kGammaScale * std::exp(-h); }

// Velocity-fluctuation variance peaked on z_c(r) = R (a - b (r/R)^2).
double fluctuation_sd(double r, double z, double R) {
  const double zc = R * (kDomeA - kDomeB * (r / R) * (r / R));
  const double s = 0.4 * R;
  return 0.05 + 0.3 * std::exp(-0.5 * (z - zc) * (z - zc) / (s * s));
}

constexpr double kGap = 2.2 * kRp;

// slab: the quasi-2D geometry, x in [-kSilo, kSilo], y across the gap, fluctuations in x only.
void write_run(const fs::path& dir, double R, int n_snapshots, std::uint64_t seed, bool slab = false) {
  fs::create_directories(dir / "snapshots");
  const double mass = kDensity * 4.0 / 3.0 * M_PI * kRp * kRp * kRp;
  const double dt = 1e-5, t_open = 0.5, snapshot_start = 0.1;
  const double dt_s = std::sqrt(2 * 2 * kRp / kG) / 8;
  const double t_end = t_open + snapshot_start + n_snapshots * dt_s;
  {
    std::ofstream info(dir / "run_info.json");
    info << "{\"geometry\": \"" << (slab ? "slab" : "cylinder") << "\", \"particle_radius\": " << kRp
         << ", \"particle_density\": " << kDensity << ", \"particle_mass\": " << mass << ", \"gravity\": " << kG;
    if (slab)
      info << ", \"silo_half_width\": " << kSilo << ", \"slab_gap\": " << kGap << ", \"outlet_half_width\": " << R;
    else
      info << ", \"silo_radius\": " << kSilo << ", \"outlet_radius\": " << R;
    info << ", \"dt\": " << dt << ", \"n_particles\": 3000, \"t_open\": " << t_open
         << ", \"t_end\": " << t_end << ", \"snapshot_start\": " << snapshot_start << ", \"seed\": " << seed << "}\n";
    std::ofstream(dir / "config.toml") << "[outlet]\nradius = " << R << "\n";
  }
  {
    std::ofstream log(dir / "discharge.csv");
    log << "time,step,discharged_mass,discharged_count,column_height,kinetic_energy,contacts\n";
    // Every 5 ms, and (as `hourglass run` does) a last row at t_end: the run is finished.
    for (int k = 0;; ++k) {
      const double t = std::min(t_open + 0.005 * k, t_end);
      const double m = kRate * R / (5 * kRp) * (t - t_open) + 0.002 * std::sin(977.0 * t);
      log << std::setprecision(17) << t << ',' << static_cast<long>(std::llround(t / dt)) << ',' << m << ",0,"
          << kHeight << ",1,0\n";
      if (t == t_end) break;
    }
  }
  std::mt19937_64 gen(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  const int n = 3000;
  Snapshot snap;
  SnapshotMetadata meta;
  meta.box_lo = {-kSilo, -kSilo, 0};
  meta.box_hi = {kSilo, kSilo, kHeight};
  for (int k = 0; k < n_snapshots; ++k) {
    const double t = t_open + snapshot_start + k * dt_s;
    Snapshot next;
    next.time = t;
    next.step = static_cast<std::int64_t>(std::llround(t / dt));
    next.has_contacts = false;
    for (int i = 0; i < n; ++i) {
      double x, y, z, vz;
      if (k % 2 == 0) {
        // A fresh uniform gas, drifting down at 0.1 m/s.
        double r2;
        do {
          x = (2 * u(gen) - 1) * kSilo;
          y = slab ? (u(gen) - 0.5) * kGap : (2 * u(gen) - 1) * kSilo;
          r2 = slab ? 0.0 : x * x + y * y;
        } while (r2 > kSilo * kSilo);
        z = u(gen) * kHeight;
        vz = -0.1;
      } else {
        // The previous snapshot dt_s later: each grain accelerated by g F(z/R) at its midpoint.
        x = snap.position[3 * i];
        y = snap.position[3 * i + 1];
        const double za = snap.position[3 * i + 2], va = snap.velocity[3 * i + 2];
        const double a = kG * accel_over_g(std::max(za + 0.5 * va * dt_s, 0.0) / R);
        vz = va - a * dt_s;
        z = za + 0.5 * (va + vz) * dt_s;
        if (z < 0) z += kHeight;  // re-inserted: the pair must be rejected
      }
      const double sd = fluctuation_sd(slab ? std::abs(x) : std::hypot(x, y), z, R);
      // A fresh gas is made of other grains (new ids): only even -> odd pairs match.
      next.id.push_back(i + n * (k / 2));
      next.position.insert(next.position.end(), {x, y, z});
      // In the slab only the in-plane x fluctuation counts; give it the variance of both 3D ones.
      const double vx = slab ? std::sqrt(2.0) * sd * normal(gen) : sd * normal(gen);
      next.velocity.insert(next.velocity.end(), {vx, slab ? 0.0 : sd * normal(gen), vz});
      next.angular_velocity.insert(next.angular_velocity.end(), {0, 0, 0});
      next.radius.push_back(kRp);
      next.mass.push_back(mass);
    }
    char name[64];
    std::snprintf(name, sizeof name, "snap_%012lld.h5", static_cast<long long>(next.step));
    write_snapshot_file((dir / "snapshots" / name).string(), next, meta);
    snap = std::move(next);
  }
}

struct SyntheticSweep {
  fs::path root;
  explicit SyntheticSweep(bool slab) {
    root = fs::temp_directory_path() / ("hourglass_analysis_" + std::string(slab ? "slab_" : "") + std::to_string(::getpid()));
    fs::remove_all(root);
    write_run(root / "R04", 4 * kRp, 48, 1, slab);
    write_run(root / "R05", 5 * kRp, 48, 2, slab);
  }
  ~SyntheticSweep() { fs::remove_all(root); }
  Json analyze() const {
    AnalysisSettings st;
    st.blocks = 4;
    st.grid_spacing_rp = 0.5;
    st.maps_radius_rp = 5;
    return analyze_sweep({(root / "R05").string(), (root / "R04").string()}, st);
  }
};

void check_dome_and_gamma(const Json& doc) {
  for (const auto& run : doc.at("runs").items()) {
    const Json& km = run.at("kinetic_pressure_maximum");
    EXPECT_NEAR(km.at("z_over_R").number(), kDomeA, 0.12) << run.at("directory").string();
    EXPECT_GT(km.at("z_over_R_error").number(), 0.0);
  }
  const Json& dome = doc.at("sweep").at("dome");
  EXPECT_NEAR(dome.at("a").number(), kDomeA, 0.1);
  EXPECT_NEAR(dome.at("b").number(), kDomeB, 0.3);
  EXPECT_GT(dome.at("points").number(), 6.0);

  const double gamma_true = kGammaScale * (1 - std::exp(-6.0));
  for (const auto& run : doc.at("runs").items()) {
    const Json& acc = run.at("acceleration");
    // All 47 consecutive pairs are dt_s apart; only the 24 even -> odd ones share grains, and the
    // grains that wrapped from the bottom to the top in between are rejected.
    EXPECT_EQ(acc.at("pairs").number(), 47.0);
    EXPECT_GT(acc.at("rejected").number(), 0.0);
    const auto a = acc.at("a_over_g").numbers(), z = acc.at("z").numbers();
    const double R = run.at("outlet_radius").number();
    for (std::size_t b = 0; b < a.size(); ++b) EXPECT_NEAR(a[b], accel_over_g(z[b] / R), 0.05) << b;
    EXPECT_NEAR(run.at("gamma").at("value").number(), gamma_true, 0.05);
    EXPECT_TRUE(std::isfinite(run.at("outlet_velocity").at("ratio").number()));
  }
  EXPECT_NEAR(doc.at("sweep").at("gamma").at("mean").number(), gamma_true, 0.05);
}
}  // namespace

TEST(RunAnalysis, CylinderSweepKnownAnswers) {
  const SyntheticSweep sweep(false);
  const Json doc = sweep.analyze();
  EXPECT_EQ(doc.at("format").string(), "hourglass-analysis");
  EXPECT_EQ(doc.at("dim").number(), 3.0);
  ASSERT_EQ(doc.at("runs").items().size(), 2u);
  const Json& r5 = doc.at("runs").items()[1];  // sorted by outlet radius
  EXPECT_EQ(r5.at("directory").string(), "R05");
  EXPECT_NEAR(r5.at("flow_rate").at("value").number(), kRate, 0.01);
  EXPECT_GT(r5.at("flow_rate").at("error").number(), 0.0);
  EXPECT_TRUE(r5.contains("maps"));
  EXPECT_FALSE(doc.at("runs").items()[0].contains("maps"));
  EXPECT_EQ(r5.at("n_snapshots").number(), 48.0);
  // No contacts in the snapshots: the contact pressure is absent, not zero.
  EXPECT_TRUE(std::isnan(r5.at("contact_pressure_gradient").at("value").number()));
  // The document survives a write and a read.
  const Json back = Json::parse(doc.dump());
  EXPECT_EQ(back.at("runs").items()[1].at("flow_rate").at("value").number(), r5.at("flow_rate").at("value").number());

  const double mass = kDensity * 4.0 / 3.0 * M_PI * kRp * kRp * kRp;
  const double expected = 3000 * mass / (M_PI * kSilo * kSilo * kHeight);
  const Json& bulk = doc.at("bulk_density");
  EXPECT_NEAR(bulk.at("value").number(), expected, 0.06 * expected);
  EXPECT_NEAR(bulk.at("solid_fraction").number(), expected / kDensity, 0.06 * expected / kDensity);
  check_dome_and_gamma(doc);
}

TEST(RunAnalysis, SlabSweepFoldsThePlaneAndUsesSquareBins) {
  const SyntheticSweep sweep(true);
  const Json doc = sweep.analyze();
  EXPECT_EQ(doc.at("dim").number(), 2.0);
  EXPECT_EQ(doc.at("units").at("pressure").string(), "N/m");
  const Json& r5 = doc.at("runs").items()[1];
  // The folded grid runs from the slit centre outwards.
  const auto r = r5.at("maps").at("r").numbers();
  EXPECT_EQ(r.front(), 0.0);
  EXPECT_NEAR(r[1], 0.5 * kRp, 1e-12);
  // Areal CG density over the gap is the bulk density per volume.
  const double mass = kDensity * 4.0 / 3.0 * M_PI * kRp * kRp * kRp;
  const double expected = 3000 * mass / (2 * kSilo * kHeight * kGap);
  EXPECT_NEAR(doc.at("bulk_density").at("value").number(), expected, 0.06 * expected);
  EXPECT_EQ(doc.at("sweep").at("beverloo").at("exponent").number(), 1.5);
  EXPECT_NEAR(doc.at("sweep").at("beverloo").at("slab_depth").number(), kGap, 1e-15);
  check_dome_and_gamma(doc);
}

TEST(RunAnalysis, BadInputsNameTheProblem) {
  auto message = [](const std::vector<std::string>& dirs) {
    try {
      analyze_sweep(dirs, AnalysisSettings{});
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message({"/nonexistent/run"}).find("no run_info.json"), std::string::npos);
  EXPECT_NE(message({}).find("no run directories"), std::string::npos);
  const fs::path bad = fs::temp_directory_path() / ("hourglass_bad_" + std::to_string(::getpid()));
  fs::create_directories(bad);
  std::ofstream(bad / "run_info.json") << "{\"geometry\": \"cone\"}";
  EXPECT_NE(message({bad.string()}).find("none of cylinder, slab and hopper"), std::string::npos);
  std::ofstream(bad / "run_info.json") << "{\"geometry\": \"cylinder\", \"particle_radius\": 0.01, \"particle_density\": 1,"
                                          " \"gravity\": 9.81, \"dt\": 1e-5, \"silo_radius\": 0.1, \"outlet_radius\": 0.03,"
                                          " \"t_open\": null}";
  EXPECT_NE(message({bad.string()}).find("never opened"), std::string::npos);
  fs::remove_all(bad);
}

// ---- issue 22: what analyze refuses, warns about, and explains ----------------------------------

namespace {

struct SmallSweep {
  fs::path root;
  explicit SmallSweep(const std::string& name) {
    root = fs::temp_directory_path() / ("hourglass_analysis_" + name + "_" + std::to_string(::getpid()));
    fs::remove_all(root);
    write_run(root / "R04", 4 * kRp, 16, 1);
    write_run(root / "R05", 5 * kRp, 16, 2);
  }
  ~SmallSweep() { fs::remove_all(root); }
  std::vector<std::string> dirs() const { return {(root / "R04").string(), (root / "R05").string()}; }
};

AnalysisSettings small_settings() {
  AnalysisSettings st;
  st.blocks = 4;
  st.maps_radius_rp = 5;
  return st;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// Null members of objects with no `failure` in that object or above it.
void unexplained_nulls(const Json& j, const std::string& path, bool explained, std::vector<std::string>& out) {
  if (j.is_object()) {
    const bool here = explained || j.contains("failure");
    for (const auto& [k, v] : j.members()) {
      if (v.is_null() && !here) out.push_back(path + "." + k);
      unexplained_nulls(v, path + "." + k, here, out);
    }
  } else if (j.is_array()) {
    for (std::size_t k = 0; k < j.items().size(); ++k) unexplained_nulls(j.items()[k], path + "[]", explained, out);
  }
}

// Adds members to a run_info.json (a later value of a repeated key wins when read).
void append_to_run_info(const fs::path& dir, const std::string& members) {
  std::ifstream in(dir / "run_info.json");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  text.insert(text.rfind('}'), ", " + members);
  std::ofstream(dir / "run_info.json") << text;
}

bool has_line(const Json& list, const std::string& fragment) {
  for (const auto& w : list.items())
    if (w.string().find(fragment) != std::string::npos) return true;
  return false;
}

}  // namespace

TEST(RunAnalysis, RefusesToMergeRunsOfDifferentConfigs) {
  SmallSweep sweep("merge");
  const fs::path r5 = sweep.root / "R05";
  // Other gravity and re-insertion: both keys named, with both values.
  std::ofstream(r5 / "config.toml") << "[outlet]\nradius = 0.05\n[run]\ngravity = 5.0\n[reinsert]\nvelocity = -1\n";
  const std::string msg = error_of([&] { analyze_sweep(sweep.dirs(), small_settings()); });
  EXPECT_NE(msg.find("not runs of one sweep"), std::string::npos) << msg;
  EXPECT_NE(msg.find("run.gravity (absent in"), std::string::npos) << msg;
  EXPECT_NE(msg.find("5 in"), std::string::npos) << msg;
  EXPECT_NE(msg.find("reinsert.velocity"), std::string::npos) << msg;
  EXPECT_EQ(msg.find("outlet.radius"), msg.rfind("outlet.radius")) << "the swept key is not a difference: " << msg;
  // The same decks, but one run resumed with another gravity: run_info.json tells.
  std::ofstream(r5 / "config.toml") << "[outlet]\nradius = 0.05\n";
  {
    std::string info = [&] {
      std::ifstream in(r5 / "run_info.json");
      std::stringstream ss;
      ss << in.rdbuf();
      return ss.str();
    }();
    info.replace(info.find("\"gravity\": 9.81"), 15, "\"gravity\": 9.8");
    std::ofstream(r5 / "run_info.json") << info;
  }
  const std::string msg2 = error_of([&] { analyze_sweep(sweep.dirs(), small_settings()); });
  EXPECT_NE(msg2.find("run_info.json gravity (9.81"), std::string::npos) << msg2;
  // A key changed on resume (--allow-changed) is recorded in run_info.json's config_changes.
  append_to_run_info(r5, "\"gravity\": 9.81, \"config_changes\": [{\"step\": 100, \"key\": \"run.discharge_time\", "
                         "\"before\": \"0.5\", \"after\": \"2\"}]");
  const std::string msg3 = error_of([&] { analyze_sweep(sweep.dirs(), small_settings()); });
  EXPECT_NE(msg3.find("run.discharge_time (absent in"), std::string::npos) << msg3;
  EXPECT_NE(msg3.find("2 in"), std::string::npos) << msg3;
}

TEST(RunAnalysis, OutletAndInitialStateMayDifferAndNumbersAgree) {
  SmallSweep sweep("swept");
  // 9.81 and 9.810 are one value; initial.state and the outlet are what a sweep varies.
  std::ofstream(sweep.root / "R04" / "config.toml") << "[outlet]\nradius = 0.04\n[run]\ngravity = 9.81\n[initial]\nstate = \"a.h5\"\n";
  std::ofstream(sweep.root / "R05" / "config.toml") << "[outlet]\nradius = 0.05\n[run]\ngravity = 9.810\n[initial]\nstate = \"b.h5\"\n";
  const Json doc = analyze_sweep(sweep.dirs(), small_settings());
  EXPECT_EQ(doc.at("runs").items().size(), 2u);
  // No warning about the runs themselves (the synthetic snapshots have no contacts: that one is expected).
  for (const auto& w : doc.at("warnings").items())
    EXPECT_EQ(w.string().rfind("sweep.contact_pressure_gradient", 0), 0u) << w.string();
}

TEST(RunAnalysis, UnfinishedRunsAreAnalysedWithAWarning) {
  SmallSweep sweep("unfinished");
  // R05 killed early: its log stops before t_end.
  const fs::path log = sweep.root / "R05" / "discharge.csv";
  std::string kept;
  double t_cut = 0;
  {
    std::ifstream in(log);
    std::string line;
    int rows = 0;
    while (std::getline(in, line)) {
      if (rows++ > 0 && rows > 40) break;
      kept += line + "\n";
      if (rows > 1) t_cut = std::stod(line.substr(0, line.find(',')));
    }
  }
  std::ofstream(log) << kept;
  // In a sweep directory, R04 has its end marker and R05 has none.
  std::ofstream(sweep.root / "sweep.json") << "{}";
  std::ofstream(sweep.root / "R04" / ".sweep_done") << "finished\n";
  append_to_run_info(sweep.root / "R05", "\"status\": \"stopped\", \"error\": null");
  std::vector<std::string> warned;
  const Json doc = analyze_sweep(sweep.dirs(), small_settings(), {}, [&](const std::string& w) { warned.push_back(w); });
  EXPECT_TRUE(has_line(doc.at("warnings"), "R05: unfinished: discharge.csv ends at t = ")) << doc.at("warnings").dump();
  EXPECT_TRUE(has_line(doc.at("warnings"), "R05: no end marker"));
  EXPECT_TRUE(has_line(doc.at("warnings"), "R05: run_info.json says status 'stopped': the run did not finish"));
  EXPECT_FALSE(has_line(doc.at("warnings"), "R04: no end marker"));
  EXPECT_FALSE(has_line(doc.at("warnings"), "R04: unfinished"));
  // The same warnings reach the caller's stderr, before the analysis of the runs.
  ASSERT_GE(warned.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) EXPECT_EQ(warned[k].rfind("R05: ", 0), 0u) << warned[k];
  const Json& r5 = doc.at("runs").items()[1];
  EXPECT_TRUE(has_line(r5.at("warnings"), "unfinished"));
  EXPECT_EQ(r5.at("steady_window").numbers()[1], t_cut);  // analysed up to where the log ends
  EXPECT_LE(r5.at("flow_rate").at("t_end").number(), t_cut);
}

TEST(RunAnalysis, NumbersThatCannotBeComputedSayWhy) {
  SmallSweep sweep("why");
  AnalysisSettings st = small_settings();
  // No snapshot pair matches an acceleration step 3.5 snapshot intervals long: no gamma.
  const double dt_s = std::sqrt(2 * 2 * kRp / kG) / 8;
  st.acceleration_dt = 3.5 * dt_s;
  std::vector<std::string> warned;
  const Json doc = analyze_sweep(sweep.dirs(), st, {}, [&](const std::string& w) { warned.push_back(w); });
  const Json back = Json::parse(doc.dump());  // nulls as written
  for (const auto& run : back.at("runs").items()) {
    const Json& gam = run.at("gamma");
    EXPECT_TRUE(gam.at("value").is_null());
    EXPECT_TRUE(gam.at("error").is_null());
    const std::string why = gam.at("failure").string();
    EXPECT_NE(why.find("no snapshot pair"), std::string::npos) << why;
    EXPECT_NE(why.find("--acceleration-dt"), std::string::npos) << why;
    EXPECT_NE(run.at("outlet_velocity").at("failure").string().find("no gamma"), std::string::npos);
  }
  EXPECT_TRUE(back.at("sweep").at("gamma").at("mean").is_null());
  EXPECT_TRUE(back.at("sweep").at("gamma").contains("failure"));
  EXPECT_TRUE(has_line(back.at("warnings"), "R04: gamma: no snapshot pair"));
  EXPECT_TRUE(has_line(back.at("warnings"), "sweep.gamma: "));
  EXPECT_GE(warned.size(), 3u);
  // Every number is finite or null, and every null says why (slab_depth: not a slab).
  const std::string text = doc.dump();
  EXPECT_EQ(text.find("nan"), std::string::npos);
  EXPECT_EQ(text.find("inf"), std::string::npos);
  std::vector<std::string> nulls;
  unexplained_nulls(back, "", false, nulls);
  EXPECT_EQ(nulls, std::vector<std::string>{".sweep.beverloo.slab_depth"});
}

TEST(RunAnalysis, SettingsOutOfRangeNameTheOption) {
  struct Case {
    std::function<void(AnalysisSettings&)> set;
    std::string expected;
  };
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<Case> cases = {
      {[&](AnalysisSettings& s) { s.t_begin = inf; }, "--t-begin"},
      {[](AnalysisSettings& s) { s.t_begin = -1; }, "--t-begin"},
      {[](AnalysisSettings& s) { s.acceleration_dt = -0.01; }, "--acceleration-dt"},
      {[&](AnalysisSettings& s) { s.acceleration_dt = inf; }, "--acceleration-dt"},
      {[](AnalysisSettings& s) { s.cg_width_rp = std::nan(""); }, "--width"},
      {[](AnalysisSettings& s) { s.grid_spacing_rp = std::nan(""); }, "--spacing"},
      {[](AnalysisSettings& s) { s.cg_cutoff = 0.5; }, "--cutoff"},
      {[](AnalysisSettings& s) { s.maps_radius_rp = -2; }, "--maps-radius"},
      {[](AnalysisSettings& s) { s.maxima_z_hi_over_R = std::nan(""); }, "--maxima-window"},
      {[](AnalysisSettings& s) { s.cg_width_rp = 0.1; s.cg_cutoff = 1; s.grid_spacing_rp = 10; }, "half a cell"},
  };
  for (const auto& c : cases) {
    AnalysisSettings st;
    c.set(st);
    // Refused before any run directory is read.
    const std::string msg = error_of([&] { analyze_sweep({"/nonexistent/run"}, st); });
    EXPECT_NE(msg.find(c.expected), std::string::npos) << c.expected << ": " << msg;
  }
}

// A hopper (the cylinder on a cone ending at the outlet, z = 0) is analysed as the cylinder, with the
// bulk density taken above the cone: z from z_c + 2 r_p, z_c = (W - R) / tan(angle). Runs of one
// sweep share the angle.
TEST(RunAnalysis, HopperIsTheCylinderWithItsBulkAboveTheCone) {
  SmallSweep sweep("hopper");
  for (const char* name : {"R04", "R05"})
    append_to_run_info(sweep.root / name, "\"geometry\": \"hopper\", \"hopper_half_angle\": 30");
  const Json doc = analyze_sweep(sweep.dirs(), small_settings());
  EXPECT_EQ(doc.at("geometry").string(), "hopper");
  EXPECT_EQ(doc.at("dim").number(), 3.0);
  for (const auto& run : doc.at("runs").items()) {
    const double R = run.at("outlet_radius").number();
    const double z_c = (kSilo - R) / std::tan(30.0 * M_PI / 180.0);
    const Json& bulk = run.at("bulk_density");
    EXPECT_NEAR(bulk.at("z_window").numbers()[0], z_c + 2 * kRp, 1e-12) << run.at("directory").string();
    EXPECT_TRUE(std::isfinite(bulk.at("value").number())) << run.at("directory").string();
  }
  append_to_run_info(sweep.root / "R05", "\"hopper_half_angle\": 35");
  const std::string msg = error_of([&] { analyze_sweep(sweep.dirs(), small_settings()); });
  EXPECT_NE(msg.find("hopper_half_angle"), std::string::npos) << msg;
  append_to_run_info(sweep.root / "R05", "\"geometry\": \"funnel\"");
  EXPECT_NE(error_of([&] { analyze_sweep(sweep.dirs(), small_settings()); }).find("none of cylinder, slab and hopper"),
            std::string::npos);
}
