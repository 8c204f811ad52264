// Acceptance items 6-8 of issue 2 on small silos: packing after settling, Beverloo flow rates at two
// outlets, determinism and restart equivalence.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "hourglass/dem/simulation.hpp"
#include "hourglass/io/config.hpp"

namespace hd = hourglass::dem;
namespace fs = std::filesystem;

namespace {

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The tiny preset with some `key = value` lines replaced (matched by section and key).
hd::SiloConfig tiny_config(const std::map<std::string, std::string>& overrides) {
  const std::string text = read_text(std::string(HOURGLASS_SOURCE_DIR) + "/examples/tiny.toml");
  std::istringstream in(text);
  std::string line, section, out;
  std::map<std::string, std::string> pending = overrides;
  auto flush_section = [&](const std::string& sec) {
    for (auto it = pending.begin(); it != pending.end();) {
      const auto dot = it->first.rfind('.');
      if (it->first.substr(0, dot) == sec) {
        out += it->first.substr(dot + 1) + " = " + it->second + "\n";
        it = pending.erase(it);
      } else {
        ++it;
      }
    }
  };
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] == '[') {
      flush_section(section);
      section = line.substr(1, line.find(']') - 1);
    } else {
      const auto eq = line.find(" = ");
      if (eq != std::string::npos && line[0] != '#') {
        const std::string key = section + "." + line.substr(0, eq);
        if (pending.count(key)) {
          line = line.substr(0, eq) + " = " + pending[key];
          pending.erase(key);
        }
      }
    }
    out += line + "\n";
  }
  flush_section(section);
  for (const auto& [k, v] : pending) {
    const auto dot = k.rfind('.');
    out += '[';
    out.append(k, 0, dot);
    out += "]\n";
    out.append(k, dot + 1, std::string::npos);
    out += " = ";
    out += v;
    out += '\n';
  }
  const hourglass::ConfigFile file = hourglass::ConfigFile::parse(out, "tiny.toml");
  return hd::parse_silo_config(file);
}

fs::path temp_dir(const std::string& name) {
  fs::path p = fs::temp_directory_path() / ("hourglass_test_" + name + "_" + std::to_string(::getpid()));
  fs::create_directories(p);
  return p;
}

struct Line {
  double slope, error;
};

// Least-squares slope of m(t), with the error from the scatter of the slopes of `blocks` blocks.
Line flow_rate(const std::vector<double>& t, const std::vector<double>& m, int blocks) {
  auto fit = [&](std::size_t a, std::size_t b) {
    double n = 0, st = 0, sm = 0, stt = 0, stm = 0;
    for (std::size_t k = a; k < b; ++k) { n += 1; st += t[k]; sm += m[k]; stt += t[k] * t[k]; stm += t[k] * m[k]; }
    return (n * stm - st * sm) / (n * stt - st * st);
  };
  Line out{fit(0, t.size()), 0.0};
  std::vector<double> s;
  const std::size_t per = t.size() / static_cast<std::size_t>(blocks);
  for (int b = 0; b < blocks; ++b) s.push_back(fit(static_cast<std::size_t>(b) * per, static_cast<std::size_t>(b + 1) * per));
  double mean = 0, var = 0;
  for (double v : s) mean += v / static_cast<double>(blocks);
  for (double v : s) var += (v - mean) * (v - mean) / static_cast<double>(blocks - 1);
  out.error = std::sqrt(var / static_cast<double>(blocks));
  return out;
}

}  // namespace

// Items 6 and 7: one settled packing, then two outlet sizes discharged from it.
TEST(TinySilo, SettledPackingFractionAndBeverlooFitOfTwoOutlets) {
  const fs::path dir = temp_dir("beverloo");
  const std::string fill_ckpt = (dir / "fill.h5").string();
  double phi = 0.0;
  {
    hd::SiloSimulation sim(tiny_config({{"run.discharge_time", "0.0"}}), 1);
    sim.initialize();
    ASSERT_TRUE(sim.run({}));
    phi = sim.bulk_packing_fraction();
    std::cout << "tiny silo: settled at t = " << sim.t_open() << " s, bulk packing fraction " << phi
              << ", column " << sim.column_height() << " m\n";
    EXPECT_GE(phi, 0.57);
    EXPECT_LE(phi, 0.64);
    sim.write_checkpoint(fill_ckpt);
  }
  const double r = 0.015625, d = 2 * r, g = 9.81, rho_b = phi * 7520.0;
  const std::vector<double> outlets = {6.0 * r, 9.0 * r};
  std::vector<Line> flows;
  for (double R : outlets) {
    hd::SiloSimulation sim(tiny_config({{"outlet.radius", std::to_string(R)},
                                        {"initial.state", "\"" + fill_ckpt + "\""},
                                        {"run.discharge_time", "0.6"},
                                        {"output.log_interval", "0.005"}}),
                           1);
    sim.initialize();
    std::vector<double> t, m;
    hd::SiloSimulation::Hooks hooks;
    hooks.on_log = [&](const hd::DischargeRecord& rec) {
      if (sim.t_open() >= 0 && rec.time >= sim.t_open() + 0.15) { t.push_back(rec.time); m.push_back(rec.discharged_mass); }
    };
    ASSERT_TRUE(sim.run(hooks));
    flows.push_back(flow_rate(t, m, 5));
    std::cout << "tiny silo R = " << R / r << " r_p: flow " << flows.back().slope << " +- " << flows.back().error
              << " kg/s\n";
    EXPECT_GT(flows.back().slope, 0.0);
  }
  // Beverloo W = C rho_b sqrt(g) (D - k d)^(5/2) through both points, with errors by propagation.
  auto solve = [&](double w1, double w2, double& C, double& k) {
    const double q = std::pow(w2 / w1, 0.4);
    const double D1 = 2 * outlets[0], D2 = 2 * outlets[1];
    k = (D2 - q * D1) / (d * (1.0 - q));
    C = w1 / (rho_b * std::sqrt(g) * std::pow(D1 - k * d, 2.5));
  };
  double C, k;
  solve(flows[0].slope, flows[1].slope, C, k);
  double C1, k1, C2, k2;
  solve(flows[0].slope + flows[0].error, flows[1].slope, C1, k1);
  solve(flows[0].slope, flows[1].slope + flows[1].error, C2, k2);
  const double dC = std::hypot(C1 - C, C2 - C), dk = std::hypot(k1 - k, k2 - k);
  std::cout << "tiny silo Beverloo fit: C = " << C << " +- " << dC << ", k = " << k << " +- " << dk << "\n";
  // The band of fitted constants seen for dense, frictional spheres (C 0.45-0.7, k 1-3), widened by
  // twice the fit's own error: two flows of a 2000-grain silo carry 3-4 % each, which the
  // two-point fit amplifies (the build without -march=native, whose rounding takes another
  // trajectory, gave C = 0.41 +- 0.06, k = 1.2 +- 0.4; the native one C = 0.59 +- 0.06, k = 2.1 +- 0.3).
  EXPECT_GE(C + 2.0 * dC, 0.45);
  EXPECT_LE(C - 2.0 * dC, 0.7);
  EXPECT_GE(k + 2.0 * dk, 1.0);
  EXPECT_LE(k - 2.0 * dk, 3.0);
  fs::remove_all(dir);
}

namespace {

hd::SiloConfig small_config() {
  return tiny_config({{"particles.count", "700"},
                      {"silo.radius", "0.15625"},
                      {"silo.height", "1.0"},
                      {"outlet.radius", "0.078125"},
                      {"fill.settle_min_time", "0.12"},
                      {"fill.settle_max_time", "0.12"},
                      {"run.discharge_time", "0.24"},
                      {"output.snapshot_interval", "0.03"},
                      {"output.log_interval", "0.01"}});
}

struct Trace {
  std::vector<hourglass::Snapshot> snaps;
  std::vector<hd::DischargeRecord> logs;
};

void expect_same(const hourglass::Snapshot& a, const hourglass::Snapshot& b) {
  ASSERT_EQ(a.step, b.step);
  ASSERT_EQ(a.id, b.id);
  EXPECT_EQ(a.position, b.position);
  EXPECT_EQ(a.velocity, b.velocity);
  EXPECT_EQ(a.angular_velocity, b.angular_velocity);
  EXPECT_EQ(a.pair_contacts.i, b.pair_contacts.i);
  EXPECT_EQ(a.pair_contacts.force, b.pair_contacts.force);
  EXPECT_EQ(a.wall_contacts.force, b.wall_contacts.force);
}

}  // namespace

TEST(TinySilo, SameSeedSameSnapshotsAndResumedRunEqualsUninterrupted) {
  const fs::path dir = temp_dir("restart");
  const int threads = 2;
  auto full_run = [&](Trace& tr) {
    hd::SiloSimulation sim(small_config(), threads);
    sim.initialize();
    hd::SiloSimulation::Hooks hooks;
    hooks.on_snapshot = [&](const hourglass::Snapshot& s) { tr.snaps.push_back(s); };
    hooks.on_log = [&](const hd::DischargeRecord& r) { tr.logs.push_back(r); };
    EXPECT_TRUE(sim.run(hooks));
    // The plan the in-situ sampling splits into blocks (snapshot_start = 0: none at the opening).
    EXPECT_EQ(static_cast<std::int64_t>(tr.snaps.size()), sim.snapshots_planned());
    tr.snaps.push_back(sim.engine().snapshot(false));
  };
  Trace a, b;
  full_run(a);
  full_run(b);
  ASSERT_GE(a.snaps.size(), 8u);
  ASSERT_EQ(a.snaps.size(), b.snaps.size());
  for (std::size_t k = 0; k < a.snaps.size(); ++k) expect_same(a.snaps[k], b.snaps[k]);
  EXPECT_GT(a.snaps[3].pair_contacts.size(), 100u);
  EXPECT_GT(a.logs.back().discharged_count, 0);  // the outlet did discharge

  // Stopped mid-discharge (as by SIGINT), checkpointed, resumed in a fresh simulation.
  const std::string ckpt = (dir / "ck.h5").string();
  Trace c;
  {
    hd::SiloSimulation sim(small_config(), threads);
    sim.initialize();
    std::atomic<int> stop{0};
    hd::SiloSimulation::Hooks hooks;
    hooks.on_snapshot = [&](const hourglass::Snapshot& s) { c.snaps.push_back(s); };
    hooks.on_poll = [&](double) {
      if (sim.engine().time() > sim.t_open() + 0.1 && sim.t_open() > 0) stop = 1;
    };
    EXPECT_FALSE(sim.run(hooks, &stop));
    sim.write_checkpoint(ckpt);
  }
  {
    hd::SiloSimulation sim(small_config(), threads);
    sim.restore_checkpoint(ckpt);
    hd::SiloSimulation::Hooks hooks;
    hooks.on_snapshot = [&](const hourglass::Snapshot& s) { c.snaps.push_back(s); };
    EXPECT_TRUE(sim.run(hooks));
    c.snaps.push_back(sim.engine().snapshot(false));
  }
  ASSERT_EQ(a.snaps.size(), c.snaps.size());
  for (std::size_t k = 0; k < a.snaps.size(); ++k) expect_same(a.snaps[k], c.snaps[k]);
  fs::remove_all(dir);
}

// The quasi-2D slab of the experiment is the same engine with another config: grains stay between
// the plates and leave through the slit.
TEST(SlabSilo, GrainsStayBetweenThePlatesAndLeaveThroughTheSlit) {
  const std::string text = read_text(std::string(HOURGLASS_SOURCE_DIR) + "/examples/slab_2d.toml");
  std::string deck = text;
  auto set = [&](const std::string& key, const std::string& value) {
    const auto at = deck.find("\n" + key + " = ");
    ASSERT_NE(at, std::string::npos) << key;
    const auto end = deck.find('\n', at + 1);
    deck.replace(at + 1, end - at - 1, key + " = " + value);
  };
  set("count", "600");
  set("half_width", "0.015");
  set("height", "0.05");
  set("settle_min_time", "0.1");
  set("settle_max_time", "0.1");
  set("discharge_time", "0.15");
  set("snapshot_interval", "0.0");
  const hd::SiloConfig config = hd::parse_silo_config(hourglass::ConfigFile::parse(deck, "slab.toml"));
  hd::SiloSimulation sim(config, 1);
  sim.initialize();
  ASSERT_TRUE(sim.run({}));
  const auto& p = sim.engine().particles;
  const double r = config.radius;
  for (std::size_t i = 0; i < p.n_owned; ++i) {
    // Elastic overlap with a plate is allowed (well under 2% of r); leaving the slab is not.
    ASSERT_LE(std::fabs(p.y(i)), 0.5 * config.gap - r + 0.02 * r) << "grain " << p.id[i] << " left the slab";
    ASSERT_LE(std::fabs(p.x(i)), config.half_width);
  }
  EXPECT_EQ(p.n_owned, 600u);  // re-insertion keeps N
  EXPECT_GT(sim.discharged_count(), 20);
  std::cout << "slab: discharged " << sim.discharged_count() << " beads in " << config.discharge_time << " s\n";
}

// Finite discharge: without re-insertion the grains that leave are removed and counted.
TEST(TinySilo, FiniteDischargeWithoutReinsertionRemovesAndCountsGrains) {
  hd::SiloConfig config = small_config();
  config.reinsert = false;
  hd::SiloSimulation sim(config, 1);
  sim.initialize();
  ASSERT_TRUE(sim.run({}));
  const auto n_left = static_cast<std::int64_t>(sim.engine().particles.n_owned);
  EXPECT_GT(sim.discharged_count(), 20);
  EXPECT_EQ(n_left + sim.discharged_count(), config.count);
  EXPECT_NEAR(sim.discharged_mass(), static_cast<double>(sim.discharged_count()) * config.particle_mass(), 1e-9);
  for (std::size_t i = 0; i < sim.engine().particles.n_owned; ++i)
    EXPECT_GT(sim.engine().particles.z(i), -config.reinsert_margin);
}

// Every run deck shipped in examples/ is valid: a preset that a change of keys or checks breaks is
// found here, not by the user who runs it. (Decks of `hourglass cg` have no [run] section.) The
// in-situ sections ([cg...], [acceleration]) are the analysis module's: dropped here, the whole deck
// is read by tests/apps (InSituPresets).
namespace {
std::string without_insitu_sections(const std::string& text) {
  std::string out, line;
  std::istringstream in(text);
  bool skip = false;
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] == '[')
      skip = line.rfind("[cg]", 0) == 0 || line.rfind("[cg.", 0) == 0 || line.rfind("[acceleration]", 0) == 0;
    if (!skip) out += line + "\n";
  }
  return out;
}
}  // namespace

TEST(Presets, EveryRunDeckInExamplesParses) {
  int decks = 0;
  for (const auto& entry : fs::directory_iterator(std::string(HOURGLASS_SOURCE_DIR) + "/examples")) {
    if (entry.path().extension() != ".toml") continue;
    const std::string text = without_insitu_sections(read_text(entry.path().string()));
    if (text.find("\n[run]") == std::string::npos && text.rfind("[run]", 0) != 0) continue;
    SCOPED_TRACE(entry.path().filename().string());
    EXPECT_NO_THROW(hd::parse_silo_config(hourglass::ConfigFile::parse(text, entry.path().string())));
    ++decks;
  }
  EXPECT_GE(decks, 10);
}

// The open-source silo benchmark's decks hold its geometry and materials (docs/os_silo_benchmark.md).
TEST(Presets, OpenSourceSiloBenchmarkDecks) {
  for (const char* name : {"os_silo_M1.toml", "os_silo_M2.toml"}) {
    SCOPED_TRACE(name);
    const std::string path = std::string(HOURGLASS_SOURCE_DIR) + "/examples/" + name;
    const hd::SiloConfig c = hd::parse_silo_config(hourglass::ConfigFile::parse(read_text(path), path));
    EXPECT_DOUBLE_EQ(c.silo_radius, 0.1);
    EXPECT_DOUBLE_EQ(c.outlet, 0.03);
    EXPECT_DOUBLE_EQ(c.radius, 0.002);
    EXPECT_EQ(c.count, 100000);
    EXPECT_FALSE(c.reinsert);
    EXPECT_DOUBLE_EQ(c.discharge_time, 5.0);
  }
}
