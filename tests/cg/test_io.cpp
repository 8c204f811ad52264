// Output files, the config front end, the readers wired in (issue 3, item 6) and bad inputs
// (item 7).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

#include <fmt/format.h>

#include "cg_test_util.hpp"
#include "hourglass/cg/accumulator.hpp"
#include "hourglass/cg/config.hpp"
#include "hourglass/cg/job.hpp"
#include "hourglass/cg/output.hpp"
#include "hourglass/core/error.hpp"
#include "hourglass/io/liggghts_dump.hpp"
#include "hourglass/io/snapshot_file.hpp"

using namespace hourglass;
using namespace hourglass::cg;
namespace fs = std::filesystem;

namespace {

struct TempDir {
  fs::path path;
  TempDir() {
    static int counter = 0;
    path = fs::temp_directory_path() / fmt::format("hourglass_cg_test_{}_{}", ::getpid(), counter++);
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  std::string file(const std::string& name) const { return (path / name).string(); }
};

void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// One small grid of each kind over the random_snapshot box of the output tests.
Settings sample_settings(GridKind kind) {
  Settings s;
  s.width = 0.5;
  if (kind == GridKind::axisymmetric) s.grid = GridSpec::axisymmetric(Axis{0, 4, 9}, Axis{0, 6, 13});
  if (kind == GridKind::cartesian) s.grid = GridSpec::cartesian(Axis{-3, 3, 7}, Axis{-3, 3, 5}, Axis{0, 6, 4});
  if (kind == GridKind::planar) s.grid = GridSpec::planar(Plane::xz, Axis{-3, 3, 13}, Axis{0, 6, 7});
  if (kind == GridKind::points) s.grid = GridSpec::line({0, 0, 0}, {0, 0, 6}, 25);
  return s;
}

void expect_same_fields(const FieldSet& a, const FieldSet& b, double tol) {
  ASSERT_EQ(a.fields.size(), b.fields.size());
  for (std::size_t q = 0; q < a.fields.size(); ++q) {
    const Field& fa = a.fields[q];
    const Field& fb = b.field(fa.name);
    ASSERT_EQ(fa.mean.size(), fb.mean.size()) << fa.name;
    double scale = 0.0;
    for (double x : fa.mean) scale = std::max(scale, std::isnan(x) ? 0.0 : std::abs(x));
    for (std::size_t k = 0; k < fa.mean.size(); ++k) {
      if (std::isnan(fa.mean[k])) {
        EXPECT_TRUE(std::isnan(fb.mean[k])) << fa.name;
        continue;
      }
      EXPECT_NEAR(fa.mean[k], fb.mean[k], tol * scale) << fa.name << " [" << k << "]";
    }
  }
}

// The message of the hourglass::Error thrown by f ("" if none).
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

const char* kGoodConfig = R"(
[input]
format = "hourglass"
path = "run"
[kernel]
width = 0.5
[grid]
kind = "axisymmetric"
r_min = 0.0
r_max = 4.0
r_spacing = 0.5
z_min = 0.0
z_max = 6.0
z_points = 13
[statistics]
block_size = 1
[output]
path = "out.h5"
)";

}  // namespace

TEST(Output, RoundTripAndParaViewSidecar) {
  TempDir dir;
  const Snapshot snap = cgtest::random_snapshot(3, 120, {-3, -3, 0}, {3, 3, 6}, 0.4, 1.2, 10);
  for (GridKind kind : {GridKind::axisymmetric, GridKind::cartesian, GridKind::planar, GridKind::points}) {
    Settings s = sample_settings(kind);
    s.block_size = 1;
    if (kind == GridKind::axisymmetric) s.axisymmetric_kinetic = AxisymmetricKinetic::ring_velocity;
    Accumulator acc(s);
    acc.add(snap);
    acc.add(snap);
    FieldSet f = acc.result();
    f.metadata["note"] = "round trip";
    const std::string path = dir.file("f_" + to_string(kind) + ".h5");
    write_fields(f, path);
    const FieldSet g = read_fields(path);
    EXPECT_EQ(g.grid().kind, kind);
    EXPECT_EQ(g.grid().size(), f.grid().size());
    EXPECT_EQ(g.snapshots, 2u);
    EXPECT_EQ(g.settings.width, 0.5);
    EXPECT_EQ(g.settings.axisymmetric_kinetic, s.axisymmetric_kinetic);
    EXPECT_EQ(g.metadata.at("note"), "round trip");
    EXPECT_NE(g.metadata.at("pressure_definition").find("not divided by D"), std::string::npos);
    expect_same_fields(f, g, 0.0);
    EXPECT_EQ(g.field("contact_stress").unit, kind == GridKind::planar ? "N m^-1" : "Pa");
    const std::string xdmf = read_text(path + ".xdmf");
    EXPECT_NE(xdmf.find(kind == GridKind::points ? "Polyvertex" : "3DCoRectMesh"), std::string::npos);
    // Points grids list their vertex cells (0 .. n-1), without which the Xdmf3 reader makes none.
    if (kind == GridKind::points) {
      EXPECT_NE(xdmf.find(".h5:/paraview/vertices</DataItem>"), std::string::npos) << xdmf;
    }
    EXPECT_NE(xdmf.find("AttributeType=\"Tensor\""), std::string::npos);
    EXPECT_NE(xdmf.find("kinetic_pressure_mean_flow"), std::string::npos);
    EXPECT_FALSE(fs::exists(path + ".tmp"));
  }
}

TEST(Output, ProfileCsvHasEveryComponentAndError) {
  TempDir dir;
  const Snapshot snap = cgtest::random_snapshot(4, 80, {-2, -2, 0}, {2, 2, 5}, 0.4, 1.0, 0);
  Settings s;
  s.width = 0.5;
  s.grid = GridSpec::axisymmetric(Axis{0, 0, 1}, Axis{0, 5, 11});  // the axis r = 0
  const FieldSet f = coarse_grain(s, snap);
  const std::string path = dir.file("axis.csv");
  write_profile_csv(f, path);
  std::ifstream in(path);
  std::string line, header;
  int rows = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (header.empty()) {
      header = line;
      continue;
    }
    ++rows;
    if (rows == 6) {  // z = 2.5: check the density column against the field
      std::stringstream ss(line);
      std::string cell;
      std::vector<double> v;
      // An empty cell is an undefined value (one snapshot: no standard error), never "nan".
      EXPECT_EQ(line.find("nan"), std::string::npos) << line;
      while (std::getline(ss, cell, ',')) v.push_back(cell.empty() ? std::nan("") : std::stod(cell));
      EXPECT_DOUBLE_EQ(v[1], 2.5);
      EXPECT_NEAR(v[2], f.field("density").at(5), 1e-11 * f.field("density").at(5));
      EXPECT_TRUE(std::isnan(v[3]));  // density_stderr of a single snapshot
    }
  }
  EXPECT_EQ(rows, 11);
  EXPECT_EQ(header.rfind("r,z,density,density_stderr,solid_fraction,", 0), 0u) << header;
  EXPECT_NE(header.find("contact_stress_thetatheta_stderr"), std::string::npos);
  // A 2D grid has no CSV profile.
  Settings s2 = s;
  s2.grid = GridSpec::axisymmetric(Axis{0, 2, 3}, Axis{0, 5, 11});
  EXPECT_NE(error_of([&] { write_profile_csv(coarse_grain(s2, snap), dir.file("x.csv")); }).find("1D grid"), std::string::npos);
}

// The `hourglass cg` front end end to end on a run directory of our snapshot files.
TEST(Job, RunsOnSnapshotDirectory) {
  TempDir dir;
  fs::create_directories(dir.path / "run" / "snapshots");
  std::vector<Snapshot> snaps;
  for (int k = 0; k < 6; ++k) {
    Snapshot s = cgtest::random_snapshot(10 + static_cast<std::uint64_t>(k), 100, {-3, -3, 0}, {3, 3, 6}, 0.4, 1.1, 8);
    s.time = 0.1 * k;
    s.step = 1000 * k;
    write_snapshot_file((dir.path / "run" / "snapshots" / fmt::format("snap_{:012d}.h5", s.step)).string(), s, {});
    snaps.push_back(s);
  }
  write_text(dir.file("cg.toml"), std::string(kGoodConfig) + "[input_extra_never_used]\n");
  // Unknown sections are errors naming them.
  const auto bad = ConfigFile::load(dir.file("cg.toml"));
  EXPECT_NE(error_of([&] { job_from_config(bad); }).find("input_extra_never_used"), std::string::npos);
  std::string text = kGoodConfig;
  text.replace(text.find("block_size = 1"), 14, "blocks = 3");
  text += "profile_csv = \"\"\n";
  text.replace(text.find("format = \"hourglass\""), 20, "format = \"hourglass\"\nt_min = 0.05\nt_max = 0.45");
  write_text(dir.file("cg.toml"), text);
  const Job job = job_from_config(ConfigFile::load(dir.file("cg.toml")));
  EXPECT_EQ(job.input.path, (dir.path / "run").lexically_normal().string());
  const FieldSet f = run_job(job);
  EXPECT_EQ(f.snapshots, 4u);  // t = 0.1 .. 0.4
  EXPECT_EQ(f.settings.block_size, 1u);  // floor(4 snapshots / 3 blocks)
  EXPECT_EQ(f.blocks, 4u);
  EXPECT_TRUE(fs::exists(dir.file("out.h5")));
  // The same four snapshots through the accumulator directly.
  Settings s = job.settings;
  s.block_size = 1;
  Accumulator acc(s);
  for (int k = 1; k <= 4; ++k) acc.add(snaps[static_cast<std::size_t>(k)]);
  expect_same_fields(acc.result(), read_fields(dir.file("out.h5")), 0.0);
}

// Issue 3, acceptance 6 (tracking): the same 2D data as tracking CSV and as HDF5 snapshots give
// identical fields.
TEST(Readers, TrackingCsvAndSnapshotsGiveIdenticalFields) {
  TempDir dir;
  Rng rng(8);
  const double radius = 0.0005, mass = 4.1e-6, dt = 0.004;
  std::string csv = "frame,time,id,x,y,vx,vy\n";
  fs::create_directories(dir.path / "run" / "snapshots");
  for (int frame = 0; frame < 5; ++frame) {
    Snapshot s;
    s.dim = 2;
    s.time = frame * dt;
    s.step = frame;
    for (int i = 0; i < 150; ++i) {
      if ((i + frame) % 17 == 0) continue;  // grains leave and come back between frames
      const double x = rng.uniform(-0.02, 0.02), y = rng.uniform(0.0, 0.05), vx = cgtest::gaussian(rng), vy = cgtest::gaussian(rng);
      csv += fmt::format("{},{:.17g},{},{:.17g},{:.17g},{:.17g},{:.17g}\n", frame, s.time, i, x, y, vx, vy);
      cgtest::add_particle(s, i, x, y, 0.0, vx, vy, 0.0, radius, mass);
    }
    write_snapshot_file((dir.path / "run" / "snapshots" / fmt::format("snap_{:012d}.h5", frame)).string(), s, {});
  }
  write_text(dir.file("tracks.csv"), csv);
  const std::string common = R"(
[kernel]
width = 0.001
[grid]
kind = "planar"
plane = "xy"
x_min = -0.02
x_max = 0.02
x_spacing = 0.0005
y_min = 0.0
y_max = 0.05
y_spacing = 0.0005
[fields]
contact_stress = false
[statistics]
block_size = 1
[output]
path = ""
)";
  write_text(dir.file("a.toml"), "[input]\nformat = \"tracking_csv\"\npath = \"tracks.csv\"\nparticle_radius = 0.0005\n"
                                 "particle_mass = 4.1e-6\n" + common);
  write_text(dir.file("b.toml"), "[input]\nformat = \"hourglass\"\npath = \"run\"\n" + common);
  Job a = job_from_config(ConfigFile::load(dir.file("a.toml")));
  Job b = job_from_config(ConfigFile::load(dir.file("b.toml")));
  a.output.clear();
  b.output.clear();
  const FieldSet fa = run_job(a), fb = run_job(b);
  EXPECT_EQ(fa.snapshots, 5u);
  EXPECT_EQ(fa.field("density").unit, "kg m^-2");
  expect_same_fields(fa, fb, 0.0);
  double total = 0.0;
  for (double x : fa.field("kinetic_pressure").mean) total += std::abs(x);
  EXPECT_GT(total, 0.0);
}

// Issue 3, acceptance 6 (LIGGGHTS): a LIGGGHTS dump (atoms, pair/gran/local and wall/gran/local of
// the fixture tests/data/liggghts_small, 60 spheres settled in a box by Debian's liggghts) gives
// the same fields as our snapshot files of the same frames.
TEST(Readers, LiggghtsDumpAndSnapshotsGiveSameFields) {
  TempDir dir;
  const std::string data = std::string(HOURGLASS_SOURCE_DIR) + "/tests/data/liggghts_small/";
  LiggghtsDumpOptions o;
  o.atoms_path = data + "atoms.dump";
  o.pairs_path = data + "pairs.dump";
  o.walls_path = data + "walls.dump";
  o.timestep = 2e-6;
  const auto frames = read_liggghts_dump(o);
  ASSERT_EQ(frames.size(), 2u);
  ASSERT_GT(frames[1].pair_contacts.size(), 50u);
  ASSERT_GT(frames[1].wall_contacts.size(), 10u);
  fs::create_directories(dir.path / "run" / "snapshots");
  for (const auto& f : frames)
    write_snapshot_file((dir.path / "run" / "snapshots" / fmt::format("snap_{:012d}.h5", f.step)).string(), f, {});
  const std::string common = R"(
[kernel]
width = 0.015625
[grid]
kind = "cartesian"
x_min = -0.125
x_max = 0.125
x_spacing = 0.0078125
y_min = -0.125
y_max = 0.125
y_spacing = 0.0078125
z_min = -0.0625
z_max = 0.25
z_spacing = 0.0078125
[statistics]
block_size = 1
[output]
path = ""
)";
  write_text(dir.file("a.toml"), fmt::format("[input]\nformat = \"liggghts\"\natoms = \"{0}atoms.dump\"\npairs = \"{0}pairs.dump\"\n"
                                             "walls = \"{0}walls.dump\"\ntimestep = 2e-6\n",
                                             data) + common);
  write_text(dir.file("b.toml"), "[input]\nformat = \"hourglass\"\npath = \"run\"\n" + common);
  Job a = job_from_config(ConfigFile::load(dir.file("a.toml")));
  Job b = job_from_config(ConfigFile::load(dir.file("b.toml")));
  a.output.clear();
  b.output.clear();
  const FieldSet fa = run_job(a), fb = run_job(b);
  EXPECT_EQ(fa.snapshots, 2u);
  expect_same_fields(fa, fb, 1e-14);
  // The settled frame: the contact stress integrates to minus the virial of the dumped contacts
  // (the grid's Riemann sum with the default cut holds it to ~1e-3).
  const FieldSet one = coarse_grain(a.settings, frames[1]);
  double trace = 0.0;
  for (std::size_t q = 0; q < one.grid().size(); ++q) trace -= one.field("contact_pressure").at(q) * std::pow(0.0078125, 3);
  double want = 0.0;
  const auto& pc = frames[1].pair_contacts;
  for (std::size_t k = 0; k < pc.size(); ++k)
    for (int a3 = 0; a3 < 3; ++a3) want -= pc.force[3 * k + a3] * pc.branch[3 * k + a3];
  std::map<std::int64_t, std::size_t> index;
  for (std::size_t i = 0; i < frames[1].size(); ++i) index[frames[1].id[i]] = i;
  const auto& wc = frames[1].wall_contacts;
  for (std::size_t k = 0; k < wc.size(); ++k) {
    const std::size_t i = index.at(wc.id[k]);
    for (int a3 = 0; a3 < 3; ++a3) want -= wc.force[3 * k + a3] * (frames[1].position[3 * i + a3] - wc.point[3 * k + a3]);
  }
  EXPECT_NEAR(trace, want, 2e-3 * std::abs(want));
}

// Issue 23: LIGGGHTS primitive walls (tests/data/liggghts_primitive: a zcylinder and a zplane with
// store_force yes) described in [[input.primitive_walls]] give the wall stress: the settled pile's
// contact stress integrates to minus the virial of pairs and walls, the walls' part computed here
// from the dumped per-atom forces and the walls' geometry; without them, only the pairs' part.
TEST(Readers, LiggghtsPrimitiveWallsGiveTheWallStress) {
  TempDir dir;
  const std::string data = std::string(HOURGLASS_SOURCE_DIR) + "/tests/data/liggghts_primitive/";
  const std::string input = fmt::format(
      "[input]\nformat = \"liggghts\"\natoms = \"{0}atoms.dump\"\npairs = \"{0}pairs.dump\"\ntimestep = 1e-6\n"
      "t_min = 1.0\n",
      data);
  const std::string walls = R"(
[[input.primitive_walls]]
fix = "floor"
style = "zplane"
position = 0.0
[[input.primitive_walls]]
fix = "cyl"
style = "zcylinder"
radius = 0.05
axis = [0.0, 0.0]
)";
  const std::string rest = R"(
[kernel]
width = 0.015625
[grid]
kind = "cartesian"
x_min = -0.1
x_max = 0.1
x_spacing = 0.0078125
y_min = -0.1
y_max = 0.1
y_spacing = 0.0078125
z_min = -0.07
z_max = 0.25
z_spacing = 0.0078125
[statistics]
block_size = 1
[output]
path = ""
)";
  write_text(dir.file("with.toml"), input + walls + rest);
  write_text(dir.file("without.toml"), input + rest);
  auto trace_of = [&](const std::string& config) {
    Job job = job_from_config(ConfigFile::load(config));
    const FieldSet f = run_job(job);
    EXPECT_EQ(f.snapshots, 1u);
    double trace = 0.0;
    for (std::size_t q = 0; q < f.grid().size(); ++q) trace -= f.field("contact_pressure").at(q) * std::pow(0.0078125, 3);
    return std::pair{trace, f.metadata.count("input_warnings") ? f.metadata.at("input_warnings") : std::string()};
  };
  const auto [with, with_warnings] = trace_of(dir.file("with.toml"));
  const auto [without, without_warnings] = trace_of(dir.file("without.toml"));
  EXPECT_EQ(with_warnings, "");
  EXPECT_NE(without_warnings.find("f_force_floor[1..3]"), std::string::npos) << without_warnings;

  // The virial from the raw files: the last frame's rows (atoms: id type x y z vx vy vz radius
  // mass f_force_floor[1..3] f_force_cyl[1..3]; pairs: pos(6) id(3) force(3) contactPoint(3)).
  auto last_rows = [](const std::string& path) {
    std::ifstream in(path);
    std::string line;
    std::vector<std::vector<double>> rows;
    bool data_rows = false;
    while (std::getline(in, line)) {
      if (line.rfind("ITEM: TIMESTEP", 0) == 0) rows.clear();
      if (line.rfind("ITEM:", 0) == 0) {
        data_rows = line.rfind("ITEM: ATOMS", 0) == 0 || line.rfind("ITEM: ENTRIES", 0) == 0;
        continue;
      }
      if (!data_rows) continue;
      std::istringstream ss(line);
      std::vector<double> row;
      for (double v; ss >> v;) row.push_back(v);
      rows.push_back(row);
    }
    return rows;
  };
  const auto atoms = last_rows(data + "atoms.dump"), pairs = last_rows(data + "pairs.dump");
  double pair_part = 0.0, wall_part = 0.0;
  for (const auto& p : pairs)
    for (int a = 0; a < 3; ++a) pair_part -= p[9 + a] * (p[a] - p[3 + a]);
  for (const auto& r : atoms) {
    const double x = r[2], y = r[3], z = r[4], radius = r[8], rho = std::hypot(x, y);
    if (z <= radius) wall_part -= r[12] * z;  // centre minus the floor point (x, y, 0)
    if (0.05 - rho <= radius) {
      const double s = 1.0 - 0.05 / rho;  // centre minus the cylinder point (0.05 x / rho, 0.05 y / rho, z)
      wall_part -= r[13] * x * s + r[14] * y * s;
    }
  }
  EXPECT_GT(std::abs(wall_part), 0.3 * std::abs(pair_part));  // the walls matter
  EXPECT_NEAR(with, pair_part + wall_part, 2e-3 * std::abs(pair_part + wall_part));
  EXPECT_NEAR(without, pair_part, 2e-3 * std::abs(pair_part));

  // Bad wall descriptions name the key.
  auto error_with = [&](const std::string& from, const std::string& to) {
    std::string text = input + walls + rest;
    text.replace(text.find(from), from.size(), to);
    write_text(dir.file("bad.toml"), text);
    return error_of([&] { job_from_config(ConfigFile::load(dir.file("bad.toml"))); });
  };
  EXPECT_NE(error_with("radius = 0.05", "radius = -0.05").find("radius"), std::string::npos);
  EXPECT_NE(error_with("radius = 0.05", "radius = 0.05\nposition = 1.0").find("position"), std::string::npos);
  EXPECT_NE(error_with("\"zcylinder\"", "\"sphere\"").find("style"), std::string::npos);
  EXPECT_NE(error_with("fix = \"cyl\"", "fix = \"floor\"").find("given twice"), std::string::npos);

  // The example deck runs as it is and agrees.
  Job example = job_from_config(ConfigFile::load(std::string(HOURGLASS_SOURCE_DIR) + "/examples/cg_liggghts_primitive.toml"));
  example.output.clear();
  const FieldSet ex = run_job(example);
  EXPECT_EQ(ex.snapshots, 1u);
  EXPECT_EQ(ex.metadata.count("input_warnings"), 0u);
  EXPECT_EQ(example.input.primitive_walls.size(), 2u);
}

// Issue 3, acceptance 7: malformed files and configs each give a clear error naming the culprit.
TEST(BadInputs, EachGivesAClearError) {
  TempDir dir;
  auto config_error = [&](const std::string& from, const std::string& to) {
    std::string text = kGoodConfig;
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
    write_text(dir.file("bad.toml"), text);
    return error_of([&] { job_from_config(ConfigFile::load(dir.file("bad.toml"))); });
  };
  auto has = [](const std::string& msg, const std::string& what) {
    EXPECT_NE(msg.find(what), std::string::npos) << "message '" << msg << "' lacks '" << what << "'";
  };
  // 1. unknown key
  has(config_error("z_points = 13", "z_points = 13\nz_pionts = 4"), "grid.z_pionts");
  // 2. negative width
  has(config_error("width = 0.5", "width = -0.5"), "kernel.width");
  // 3. unknown kernel
  has(config_error("width = 0.5", "width = 0.5\ntype = \"cubic\""), "kernel.type");
  // 4. r below the axis
  has(config_error("r_min = 0.0", "r_min = -1.0"), "grid.r_min");
  // 5. inverted axis
  has(config_error("z_max = 6.0", "z_max = -6.0"), "grid.z_max");
  // 6. points and spacing both given
  has(config_error("z_points = 13", "z_points = 13\nz_spacing = 0.5"), "z_spacing");
  // 7. cut-off out of range
  has(config_error("width = 0.5", "width = 0.5\ncutoff = 0.2"), "kernel.cutoff");
  // 8. missing input path
  has(config_error("path = \"run\"", ""), "input.path");
  // 9. unknown input format
  has(config_error("format = \"hourglass\"", "format = \"vtk\""), "input.format");
  // 10. inverted time window
  has(config_error("path = \"run\"", "path = \"run\"\nt_min = 2.0\nt_max = 1.0"), "input.t_max");
  // 11. wrong type
  has(config_error("z_points = 13", "z_points = \"13\""), "grid.z_points");
  // 12. no snapshot directory
  write_text(dir.file("good.toml"), kGoodConfig);
  has(error_of([&] { run_job(job_from_config(ConfigFile::load(dir.file("good.toml")))); }), "run");
  // 13. contact stress asked of tracking data
  write_text(dir.file("t.csv"), "frame,time,id,x,y\n0,0,1,0,0\n");
  has(config_error("format = \"hourglass\"\npath = \"run\"",
                   "format = \"tracking_csv\"\npath = \"t.csv\"\nparticle_radius = 1e-3\nparticle_mass = 1e-6"),
      "fields.contact_stress");
  // 14. malformed tracking CSV: the reader names file and line
  write_text(dir.file("t.csv"), "frame,time,id,x,y\n0,0,1,0,0\n0,0,2,zero,0\n");
  {
    std::string text = kGoodConfig;
    text.replace(text.find("format = \"hourglass\"\npath = \"run\""), 33,
                 "format = \"tracking_csv\"\npath = \"t.csv\"\nparticle_radius = 1e-3\nparticle_mass = 1e-6");
    text += "[fields]\ncontact_stress = false\n";
    write_text(dir.file("t.toml"), text);
    const std::string msg = error_of([&] { run_job(job_from_config(ConfigFile::load(dir.file("t.toml")))); });
    has(msg, "t.csv:3");
  }
  // 15. a contact that refers to a particle the snapshot does not have
  Snapshot snap = cgtest::random_snapshot(1, 20, {0, 0, 0}, {1, 1, 1}, 0.1, 0.5, 0);
  ASSERT_GT(snap.pair_contacts.size(), 0u);
  snap.pair_contacts.j[0] = 999999;
  Settings s;
  s.width = 0.2;
  s.grid = GridSpec::cartesian(Axis{0, 1, 3}, Axis{0, 1, 3}, Axis{0, 1, 3});
  has(error_of([&] { coarse_grain(s, snap); }), "particle id 999999");
  // 16. contact stress from a snapshot without contacts
  snap.has_contacts = false;
  has(error_of([&] { coarse_grain(s, snap); }), "no contacts");
  // 17. a file that is not a CG output
  write_text(dir.file("not.h5"), "hello");
  has(error_of([&] { read_fields(dir.file("not.h5")); }), "not.h5");
  // 18. NaN position
  Snapshot nan = cgtest::random_snapshot(2, 5, {0, 0, 0}, {1, 1, 1}, 0.1, 0.0, 0);
  nan.position[4] = std::nan("");
  s.fields.contact_stress = false;
  has(error_of([&] { coarse_grain(s, nan); }), "non-finite");
  // 19. an unknown kinetic-stress variant of the axisymmetric grid
  has(config_error("block_size = 1", "block_size = 1\n[fields]\naxisymmetric_kinetic = \"ring\""),
      "fields.axisymmetric_kinetic");
}
