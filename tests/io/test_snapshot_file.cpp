#include <gtest/gtest.h>
#include <hdf5.h>

#include <chrono>
#include <thread>
#include <filesystem>

#include <fmt/format.h>

#include "hourglass/core/error.hpp"
#include "hourglass/core/rng.hpp"
#include "hourglass/io/hdf5_detail.hpp"
#include "hourglass/io/snapshot_file.hpp"
#include "io_test_util.hpp"

using namespace hourglass;
using io_test::io_error_of;
using io_test::TempDir;

namespace {

// A snapshot whose every value differs, so a swapped or misplaced array cannot pass.
Snapshot make_snapshot(std::size_t n, std::size_t pairs, std::size_t walls, int dim = 3, std::uint64_t seed = 7) {
  Rng rng(seed);
  Snapshot s;
  s.dim = dim;
  s.step = 123456789012;
  s.time = 0.123456789;
  s.has_contacts = true;
  for (std::size_t k = 0; k < n; ++k) {
    s.id.push_back(static_cast<std::int64_t>(1000 + 3 * k));
    for (int c = 0; c < 3; ++c) {
      const bool planar_z = dim == 2 && c == 2;
      s.position.push_back(planar_z ? 0.0 : rng.uniform() - 0.5);
      s.velocity.push_back(planar_z ? 0.0 : rng.uniform() * 2 - 1);
      s.angular_velocity.push_back(rng.uniform() * 10);
    }
    s.radius.push_back(0.015625 * (1 + 0.01 * rng.uniform()));
    s.mass.push_back(0.12 + rng.uniform());
  }
  for (std::size_t k = 0; k < pairs; ++k) {
    s.pair_contacts.i.push_back(static_cast<std::int64_t>(k));
    s.pair_contacts.j.push_back(static_cast<std::int64_t>(k + 1 + pairs));
    for (int c = 0; c < 3; ++c) {
      s.pair_contacts.force.push_back(rng.uniform() * 100 - 50);
      s.pair_contacts.branch.push_back(rng.uniform() * 0.03);
    }
  }
  for (std::size_t k = 0; k < walls; ++k) {
    s.wall_contacts.id.push_back(static_cast<std::int64_t>(7 * k));
    s.wall_contacts.wall.push_back(static_cast<std::int32_t>(k % 3));
    for (int c = 0; c < 3; ++c) {
      s.wall_contacts.force.push_back(rng.uniform() * 10);
      s.wall_contacts.point.push_back(rng.uniform());
    }
  }
  return s;
}

SnapshotMetadata make_meta() {
  SnapshotMetadata m;
  m.config_text = "# deck\n[silo]\nradius = 0.5  # m, \xc3\xa9t\xc3\xa9\n";
  m.wall_names = {"bottom plate z=0", "cylinder r=0.5", "orifice rim"};
  m.box_lo = {-0.5, -0.5, -0.1};
  m.box_hi = {0.5, 0.5, 3.5};
  return m;
}

void expect_same(const Snapshot& a, const Snapshot& b) {
  EXPECT_EQ(a.dim, b.dim);
  EXPECT_EQ(a.step, b.step);
  EXPECT_EQ(a.time, b.time);
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.position, b.position);
  EXPECT_EQ(a.velocity, b.velocity);
  EXPECT_EQ(a.angular_velocity, b.angular_velocity);
  EXPECT_EQ(a.radius, b.radius);
  EXPECT_EQ(a.mass, b.mass);
  EXPECT_EQ(a.species, b.species);
  EXPECT_EQ(a.has_contacts, b.has_contacts);
  EXPECT_EQ(a.pair_contacts.i, b.pair_contacts.i);
  EXPECT_EQ(a.pair_contacts.j, b.pair_contacts.j);
  EXPECT_EQ(a.pair_contacts.force, b.pair_contacts.force);
  EXPECT_EQ(a.pair_contacts.branch, b.pair_contacts.branch);
  EXPECT_EQ(a.wall_contacts.id, b.wall_contacts.id);
  EXPECT_EQ(a.wall_contacts.wall, b.wall_contacts.wall);
  EXPECT_EQ(a.wall_contacts.force, b.wall_contacts.force);
  EXPECT_EQ(a.wall_contacts.point, b.wall_contacts.point);
}

std::string snap_name(std::int64_t step) { return fmt::format("snap_{:012d}.h5", step); }

// Opens a written file for surgery (deleting or replacing datasets) the way a damaged or foreign
// file would look.
struct RawFile {
  hid_t id;
  explicit RawFile(const std::string& path) : id(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT)) {}
  ~RawFile() { H5Fclose(id); }
};

}  // namespace

TEST(SnapshotFile, RoundTripKeepsEveryFieldBitForBit) {
  TempDir dir;
  const Snapshot s = make_snapshot(57, 101, 23);
  const SnapshotMetadata meta = make_meta();
  const std::string path = dir.file(snap_name(s.step));
  write_snapshot_file(path, s, meta);
  SnapshotMetadata back_meta;
  const Snapshot back = read_snapshot_file(path, &back_meta);
  expect_same(s, back);
  EXPECT_EQ(back_meta.config_text, meta.config_text);
  EXPECT_EQ(back_meta.wall_names, meta.wall_names);
  EXPECT_EQ(back_meta.box_lo.z, meta.box_lo.z);
  EXPECT_EQ(back_meta.box_hi.y, meta.box_hi.y);
  // Only the published file is left: no temporary sibling.
  EXPECT_EQ(dir.entries(), std::vector<std::string>{snap_name(s.step)});
}

// Several species: each grain's species as the H5MD `species` element; one species: none written.
TEST(SnapshotFile, SpeciesRoundTripWhereGiven) {
  TempDir dir;
  Snapshot s = make_snapshot(12, 3, 1);
  const std::string one = dir.file("one.h5"), two = dir.file("two.h5");
  write_snapshot_file(one, s, make_meta());
  EXPECT_TRUE(read_snapshot_file(one).species.empty());
  for (std::size_t n = 0; n < s.size(); ++n) s.species.push_back(static_cast<std::int32_t>(n % 3));
  write_snapshot_file(two, s, make_meta());
  expect_same(s, read_snapshot_file(two));
  s.species.pop_back();
  EXPECT_THROW(write_snapshot_file(dir.file("bad.h5"), s, make_meta()), hourglass::IoError);
}

TEST(SnapshotFile, RoundTripOf2DDataWithoutContactsOrSpin) {
  TempDir dir;
  Snapshot s = make_snapshot(40, 0, 0, 2);
  s.has_contacts = false;
  s.angular_velocity.clear();
  const std::string path = dir.file("snap_000000000001.h5");
  write_snapshot_file(path, s, make_meta());
  const Snapshot back = read_snapshot_file(path);
  expect_same(s, back);
  EXPECT_FALSE(back.has_contacts);
  EXPECT_TRUE(back.angular_velocity.empty());
  // 2D data keeps 3 components (z = 0) in a 3-dimensional H5MD box; /parameters says dim = 2.
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  hid_t d = H5Dopen2(f, "particles/all/position/value", H5P_DEFAULT);
  hid_t sp = H5Dget_space(d);
  hsize_t dims[3] = {0, 0, 0};
  ASSERT_EQ(H5Sget_simple_extent_ndims(sp), 3);
  H5Sget_simple_extent_dims(sp, dims, nullptr);
  EXPECT_EQ(dims[1], 40u);
  EXPECT_EQ(dims[2], 3u);
  int dim = 0;
  hid_t a = H5Aopen_by_name(f, "parameters", "dim", H5P_DEFAULT, H5P_DEFAULT);
  H5Aread(a, H5T_NATIVE_INT, &dim);
  H5Aclose(a);
  EXPECT_EQ(dim, 2);
  H5Sclose(sp);
  H5Dclose(d);
  H5Fclose(f);
}

TEST(SnapshotFile, LargeConfigTextRoundTrips) {
  TempDir dir;
  SnapshotMetadata meta = make_meta();
  for (int k = 0; meta.config_text.size() < 200000; ++k) meta.config_text += fmt::format("key_{} = {}  # m\n", k, k);
  write_snapshot_file(dir.file("s.h5"), make_snapshot(3, 1, 1), meta);
  SnapshotMetadata back;
  read_snapshot_file(dir.file("s.h5"), &back);
  EXPECT_EQ(back.config_text, meta.config_text);
}

TEST(SnapshotFile, ReadsFilesOfOtherH5mdWriters) {
  // Another writer's file: no checksums, no box corners, a 2-dimensional box with (1, N, 2)
  // vectors and no /parameters. Data are read (z = 0), metadata default to the box edges.
  TempDir dir;
  const std::string path = dir.file("s.h5");
  const Snapshot s = make_snapshot(6, 2, 1, 2);
  write_snapshot_file(path, s, make_meta());
  {
    RawFile f(path);
    H5Ldelete(f.id, "parameters", H5P_DEFAULT);
    H5Adelete_by_name(f.id, "contacts/pair/force", "crc32c", H5P_DEFAULT);
    int two = 2;
    H5Adelete_by_name(f.id, "particles/all/box", "dimension", H5P_DEFAULT);
    hid_t scalar = H5Screate(H5S_SCALAR);
    hid_t a = H5Acreate_by_name(f.id, "particles/all/box", "dimension", H5T_NATIVE_INT, scalar, H5P_DEFAULT,
                                H5P_DEFAULT, H5P_DEFAULT);
    ASSERT_GE(H5Awrite(a, H5T_NATIVE_INT, &two), 0);
    H5Aclose(a);
    H5Sclose(scalar);
    for (const char* name : {"particles/all/position/value", "particles/all/velocity/value"}) {
      const auto& src = std::string(name).find("position") != std::string::npos ? s.position : s.velocity;
      std::vector<double> xy;
      for (std::size_t k = 0; k < s.size(); ++k) xy.insert(xy.end(), {src[3 * k], src[3 * k + 1]});
      H5Ldelete(f.id, name, H5P_DEFAULT);
      const hsize_t dims[3] = {1, s.size(), 2};
      hid_t sp = H5Screate_simple(3, dims, nullptr);
      hid_t d = H5Dcreate2(f.id, name, H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, xy.data());
      H5Dclose(d);
      H5Sclose(sp);
    }
  }
  SnapshotMetadata meta;
  const Snapshot back = read_snapshot_file(path, &meta);
  EXPECT_EQ(back.dim, 2);
  EXPECT_EQ(back.position, s.position);
  EXPECT_EQ(back.velocity, s.velocity);
  EXPECT_EQ(back.pair_contacts.force, s.pair_contacts.force);
  EXPECT_TRUE(meta.config_text.empty());
  EXPECT_EQ(meta.box_lo.x, 0.0);
  EXPECT_EQ(meta.box_hi.x, make_meta().box_hi.x - make_meta().box_lo.x);
}

TEST(SnapshotFile, EmptySnapshotRoundTrips) {
  TempDir dir;
  Snapshot s;
  s.has_contacts = true;
  s.step = 5;
  const std::string path = dir.file("snap_000000000005.h5");
  write_snapshot_file(path, s, {});
  const Snapshot back = read_snapshot_file(path);
  EXPECT_EQ(back.size(), 0u);
  EXPECT_TRUE(back.has_contacts);
  EXPECT_EQ(back.step, 5);
}

TEST(SnapshotFile, LayoutIsH5md11) {
  TempDir dir;
  const std::string path = dir.file("s.h5");
  write_snapshot_file(path, make_snapshot(10, 3, 2), make_meta());
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  int version[2] = {0, 0};
  hid_t a = H5Aopen_by_name(f, "h5md", "version", H5P_DEFAULT, H5P_DEFAULT);
  H5Aread(a, H5T_NATIVE_INT, version);
  H5Aclose(a);
  EXPECT_EQ(version[0], 1);
  EXPECT_EQ(version[1], 1);
  for (const char* group : {"h5md/author", "h5md/creator", "particles/all/box", "particles/all/velocity/step",
                            "particles/all/mass/time", "contacts/pair/branch", "contacts/wall/point"})
    EXPECT_TRUE(io_detail::link_exists(f, group)) << group;
  EXPECT_GT(H5Aexists_by_name(f, "h5md/author", "name", H5P_DEFAULT), 0);
  EXPECT_GT(H5Aexists_by_name(f, "h5md/creator", "version", H5P_DEFAULT), 0);
  EXPECT_GT(H5Aexists_by_name(f, "particles/all/box", "boundary", H5P_DEFAULT), 0);
  int dimension = 0;
  a = H5Aopen_by_name(f, "particles/all/box", "dimension", H5P_DEFAULT, H5P_DEFAULT);
  H5Aread(a, H5T_NATIVE_INT, &dimension);
  H5Aclose(a);
  EXPECT_EQ(dimension, 3);
  // step/time of every element are the same objects (hard links), as H5MD permits.
  H5O_info_t pos_info, mass_info;
  H5Oget_info_by_name(f, "particles/all/position/time", &pos_info, H5P_DEFAULT);
  H5Oget_info_by_name(f, "particles/all/mass/time", &mass_info, H5P_DEFAULT);
  EXPECT_EQ(pos_info.addr, mass_info.addr);
  H5Fclose(f);
}

TEST(SnapshotFile, SameDataGivesIdenticalBytes) {
  TempDir dir;
  const Snapshot s = make_snapshot(30, 20, 5);
  write_snapshot_file(dir.file("a.h5"), s, make_meta());
  // HDF5 stamps objects with times of whole seconds unless told not to: cross a second boundary.
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  write_snapshot_file(dir.file("b.h5"), s, make_meta());
  const auto a = io_test::read_bytes(dir.file("a.h5")), b = io_test::read_bytes(dir.file("b.h5"));
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k)
    if (a[k] != b[k]) {
      ADD_FAILURE() << "files differ from byte " << k << " of " << a.size();
      break;
    }
}

TEST(SnapshotFile, FailedWriteLeavesPreviousFileIntactAndNoTemporary) {
  TempDir dir;
  const std::string path = dir.file("snap_000000000001.h5");
  const Snapshot first = make_snapshot(20, 10, 4, 3, 1);
  write_snapshot_file(path, first, make_meta());
  const auto before = io_test::read_bytes(path);
  for (int fail_at : {1, 4, 9, 14}) {
    io_detail::inject_write_failure_after(fail_at);
    const std::string msg = io_error_of([&] { write_snapshot_file(path, make_snapshot(25, 3, 1, 3, 2), make_meta()); });
    io_detail::inject_write_failure_after(0);
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_EQ(io_test::read_bytes(path), before) << "after failure at dataset " << fail_at;
    EXPECT_EQ(dir.entries(), std::vector<std::string>{"snap_000000000001.h5"});
  }
  expect_same(read_snapshot_file(path), first);
}

TEST(SnapshotFile, RenameFailureRemovesTemporary) {
  TempDir dir;
  // A non-empty directory where the file should go: rename() must fail, and nothing is left.
  std::filesystem::create_directory(dir.file("snap_000000000001.h5"));
  io_test::write_text(dir.file("snap_000000000001.h5/keep.txt"), "keep");
  const std::string msg =
      io_error_of([&] { write_snapshot_file(dir.file("snap_000000000001.h5"), make_snapshot(5, 1, 1), {}); });
  EXPECT_NE(msg.find("snap_000000000001.h5"), std::string::npos) << msg;
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"snap_000000000001.h5"});
  EXPECT_TRUE(std::filesystem::exists(dir.file("snap_000000000001.h5/keep.txt")));
}

TEST(SnapshotFile, InconsistentSnapshotIsRefusedBeforeTouchingDisk) {
  TempDir dir;
  Snapshot s = make_snapshot(5, 2, 1);
  s.mass.pop_back();
  const std::string msg = io_error_of([&] { write_snapshot_file(dir.file("x.h5"), s, {}); });
  EXPECT_NE(msg.find("mass has 4 values, expected 5"), std::string::npos) << msg;
  EXPECT_TRUE(dir.entries().empty());
}

TEST(SnapshotFile, MissingDirectoryIsNamed) {
  TempDir dir;
  const std::string msg = io_error_of([&] { write_snapshot_file(dir.file("nope/x.h5"), make_snapshot(2, 0, 0), {}); });
  EXPECT_NE(msg.find("does not exist"), std::string::npos) << msg;
}

TEST(SnapshotFile, MissingGarbageAndTruncatedFilesGiveIoErrorWithPath) {
  TempDir dir;
  const std::string missing = dir.file("missing.h5");
  std::string msg = io_error_of([&] { read_snapshot_file(missing); });
  EXPECT_NE(msg.find(missing), std::string::npos) << msg;
  EXPECT_NE(msg.find("no such file"), std::string::npos) << msg;

  const std::string garbage = dir.file("garbage.h5");
  io_test::write_text(garbage, "this is not HDF5\n");
  msg = io_error_of([&] { read_snapshot_file(garbage); });
  EXPECT_NE(msg.find(garbage), std::string::npos) << msg;
  EXPECT_NE(msg.find("not an HDF5 file"), std::string::npos) << msg;

  const std::string path = dir.file("trunc.h5");
  write_snapshot_file(path, make_snapshot(500, 800, 50), make_meta());
  auto bytes = io_test::read_bytes(path);
  for (double keep : {0.9, 0.5, 0.1}) {
    const std::string cut = dir.file(fmt::format("cut_{}.h5", keep));
    io_test::write_bytes(cut, std::vector<char>(bytes.begin(), bytes.begin() + static_cast<long>(keep * static_cast<double>(bytes.size()))));
    msg = io_error_of([&] { read_snapshot_file(cut); });
    EXPECT_NE(msg.find(cut), std::string::npos) << "keep " << keep << ": " << msg;
  }
}

TEST(SnapshotFile, DamagedFileWhoseLookupFailsSaysWhy) {
  // Found by fuzz/fuzz_snapshot_file: a damaged file of another writer (HDF5's default format,
  // no checksums) whose group heap claims an impossible size. HDF5 cannot allocate it and the
  // lookup fails; the error said "missing dataset", as if the file simply lacked it. It now adds
  // HDF5's reason.
  const std::string path = std::string(HOURGLASS_SOURCE_DIR) + "/fuzz/corpus/fuzz_snapshot_file/regress_other_writer_huge_local_heap.h5";
  const std::string msg = io_error_of([&] { read_snapshot_file(path); });
  EXPECT_NE(msg.find(path + ": missing dataset 'particles/all/id/value' (HDF5: "), std::string::npos) << msg;
}

TEST(SnapshotFile, FlippedByteInPositionsIsDetectedByItsChecksum) {
  TempDir dir;
  const std::string path = dir.file("s.h5");
  write_snapshot_file(path, make_snapshot(200, 10, 2), make_meta());
  haddr_t addr = 0;
  hsize_t size = 0;
  {
    RawFile f(path);
    hid_t d = H5Dopen2(f.id, "particles/all/position/value", H5P_DEFAULT);
    addr = H5Dget_offset(d);
    size = H5Dget_storage_size(d);
    ASSERT_NE(addr, HADDR_UNDEF);
    H5Dclose(d);
  }
  auto bytes = io_test::read_bytes(path);
  ASSERT_LT(addr + size, bytes.size());
  bytes[addr + size / 2] = static_cast<char>(bytes[addr + size / 2] ^ 0x10);
  io_test::write_bytes(path, bytes);
  const std::string msg = io_error_of([&] { read_snapshot_file(path); });
  EXPECT_NE(msg.find(path), std::string::npos) << msg;
  EXPECT_NE(msg.find("particles/all/position/value"), std::string::npos) << msg;
  EXPECT_NE(msg.find("checksum mismatch"), std::string::npos) << msg;
}

TEST(SnapshotFile, MissingOrMisshapenDatasetIsNamed) {
  TempDir dir;
  const std::string path = dir.file("s.h5");
  write_snapshot_file(path, make_snapshot(12, 4, 2), make_meta());
  {
    RawFile f(path);
    H5Ldelete(f.id, "particles/all/velocity/value", H5P_DEFAULT);
  }
  std::string msg = io_error_of([&] { read_snapshot_file(path); });
  EXPECT_NE(msg.find(path), std::string::npos) << msg;
  EXPECT_NE(msg.find("missing dataset 'particles/all/velocity/value'"), std::string::npos) << msg;

  write_snapshot_file(path, make_snapshot(12, 4, 2), make_meta());
  {
    RawFile f(path);
    H5Ldelete(f.id, "contacts/pair/force", H5P_DEFAULT);
    const hsize_t dims[2] = {5, 3};  // 5 rows where i holds 4
    hid_t sp = H5Screate_simple(2, dims, nullptr);
    hid_t d = H5Dcreate2(f.id, "contacts/pair/force", H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dclose(d);
    H5Sclose(sp);
  }
  msg = io_error_of([&] { read_snapshot_file(path); });
  EXPECT_NE(msg.find("'contacts/pair/force' has shape (5, 3), expected (4, 3)"), std::string::npos) << msg;
}

TEST(SnapshotFile, ListsSnapshotsInStepOrderIgnoringOthers) {
  TempDir dir;
  std::filesystem::create_directory(dir.file("snapshots"));
  const Snapshot s = make_snapshot(3, 0, 0);
  for (std::int64_t step : {std::int64_t{1000}, std::int64_t{20}, std::int64_t{300000000000}})
    write_snapshot_file(dir.file("snapshots/" + snap_name(step)), s, {});
  io_test::write_text(dir.file("snapshots/.snap_000000000005.h5.tmp.1.1"), "partial");
  io_test::write_text(dir.file("snapshots/notes.txt"), "x");
  io_test::write_text(dir.file("snapshots/snap_abc.h5"), "x");
  const auto files = list_snapshot_files(dir.path().string());
  ASSERT_EQ(files.size(), 3u);
  EXPECT_EQ(std::filesystem::path(files[0]).filename(), snap_name(20));
  EXPECT_EQ(std::filesystem::path(files[1]).filename(), snap_name(1000));
  EXPECT_EQ(std::filesystem::path(files[2]).filename(), snap_name(300000000000));
  EXPECT_EQ(list_snapshot_files(dir.file("snapshots")).size(), 3u);
  EXPECT_NE(io_error_of([&] { list_snapshot_files(dir.file("none")); }).find("no such directory"), std::string::npos);
}

TEST(SnapshotFile, XdmfIndexReferencesEveryFileRelatively) {
  TempDir dir;
  std::filesystem::create_directory(dir.file("snapshots"));
  for (std::int64_t step : {10, 20}) {
    Snapshot s = make_snapshot(static_cast<std::size_t>(step), 2, 1);
    s.step = step;
    s.time = 1e-6 * static_cast<double>(step);
    write_snapshot_file(dir.file("snapshots/" + snap_name(step)), s, make_meta());
  }
  write_xdmf_index(dir.path().string(), list_snapshot_files(dir.path().string()));
  std::ifstream in(dir.file("snapshots.xdmf"));
  const std::string xml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(xml.find("CollectionType=\"Temporal\""), std::string::npos);
  EXPECT_NE(xml.find("snapshots/snap_000000000010.h5:/particles/all/position/value"), std::string::npos) << xml;
  EXPECT_NE(xml.find("NumberOfElements=\"20\""), std::string::npos);
  // Whole (1, N, 3) datasets, no hyperslabs: ParaView's default reader (Xdmf3) cannot read those.
  EXPECT_NE(xml.find("Dimensions=\"1 20 3\""), std::string::npos);
  EXPECT_EQ(xml.find("HyperSlab"), std::string::npos);
  EXPECT_NE(xml.find(fmt::format("<Time Value=\"{:.17g}\"/>", 1e-6 * 20.0)), std::string::npos) << xml;
  std::size_t grids = 0;
  for (std::size_t p = xml.find("Name=\"step_"); p != std::string::npos; p = xml.find("Name=\"step_", p + 1)) ++grids;
  EXPECT_EQ(grids, 2u);
  EXPECT_EQ(dir.entries(), (std::vector<std::string>{"snapshots", "snapshots.xdmf"}));
}

// Timing, not a correctness check: run with --gtest_also_run_disabled_tests.
TEST(SnapshotFile, DISABLED_WriteSpeedOfPaperSizedSnapshot) {
  TempDir dir;
  const Snapshot s = make_snapshot(262144, 1000000, 20000);
  using clock = std::chrono::steady_clock;
  auto seconds = [](clock::time_point a, clock::time_point b) { return std::chrono::duration<double>(b - a).count(); };
  Snapshot back;
  for (int round = 0; round < 3; ++round) {
    const auto t0 = clock::now();
    write_snapshot_file(dir.file("big.h5"), s, make_meta());
    const auto t1 = clock::now();
    write_snapshot_file(dir.file("big.h5"), s, make_meta(), /*durable=*/false);
    const auto t2 = clock::now();
    read_snapshot_file(dir.file("big.h5"), back);  // reuses `back` from the second round on
    const auto t3 = clock::now();
    std::printf("262144 particles, 1e6 pair + 2e4 wall contacts, %.1f MB: write %.3f s (durable), %.3f s (not), "
                "read %.3f s\n",
                static_cast<double>(std::filesystem::file_size(dir.file("big.h5"))) / 1e6, seconds(t0, t1),
                seconds(t1, t2), seconds(t2, t3));
    EXPECT_LT(seconds(t1, t2), 1.0);
  }
  EXPECT_EQ(back.pair_contacts.size(), 1000000u);
}
