#include <gtest/gtest.h>
#include <hdf5.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <limits>

#include "hourglass/core/error.hpp"
#include "hourglass/io/archive.hpp"
#include "hourglass/io/hdf5_detail.hpp"
#include "hourglass/io/snapshot_file.hpp"
#include "io_test_util.hpp"

using namespace hourglass;
using io_test::io_error_of;
using io_test::TempDir;

namespace {

const std::vector<double> kDoubles = {1.5, -0.0, std::numeric_limits<double>::denorm_min(),
                                      std::numeric_limits<double>::infinity(), 6.02214076e23};
const std::vector<std::int64_t> kInt64 = {std::numeric_limits<std::int64_t>::min(), -1, 0, 42};
const std::vector<std::uint64_t> kUint64 = {std::numeric_limits<std::uint64_t>::max(), 0x9E3779B97F4A7C15ULL};
const std::vector<std::int32_t> kInt32 = {-7, 0, std::numeric_limits<std::int32_t>::max()};

void write_sample(const std::string& path) {
  ArchiveWriter w(path);
  w.put("particles/position", std::span<const double>(kDoubles));
  w.put("particles/id", std::span<const std::int64_t>(kInt64));
  w.put("rng_state", std::span<const std::uint64_t>(kUint64));
  w.put("contacts/wall_index", std::span<const std::int32_t>(kInt32));
  w.put("empty", std::span<const double>());
  w.put_scalar("time", 0.25);
  w.put_scalar("step", std::int64_t{250000});
  w.put_string("config", std::string("a = 1\n\0tail\0", 13));
  w.put_string("empty_string", "");
  w.commit();
}

// Byte offset of a contiguous dataset's data in the file.
haddr_t data_offset(const std::string& path, const char* name) {
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  hid_t d = H5Dopen2(f, name, H5P_DEFAULT);
  const haddr_t addr = H5Dget_offset(d);
  H5Dclose(d);
  H5Fclose(f);
  return addr;
}

}  // namespace

TEST(Archive, RoundTripOfEveryKind) {
  TempDir dir;
  const std::string path = dir.file("checkpoint.h5");
  write_sample(path);
  ArchiveReader r(path);
  EXPECT_TRUE(r.contains("particles/position"));
  EXPECT_TRUE(r.contains("time"));
  EXPECT_FALSE(r.contains("particles"));  // a group, not a dataset
  EXPECT_FALSE(r.contains("nothing"));
  const auto d = r.doubles("particles/position");
  ASSERT_EQ(d.size(), kDoubles.size());
  EXPECT_EQ(std::memcmp(d.data(), kDoubles.data(), d.size() * sizeof(double)), 0);  // -0.0 kept
  EXPECT_EQ(r.int64s("particles/id"), kInt64);
  EXPECT_EQ(r.uint64s("rng_state"), kUint64);
  EXPECT_EQ(r.int32s("contacts/wall_index"), kInt32);
  EXPECT_TRUE(r.doubles("empty").empty());
  EXPECT_EQ(r.scalar_double("time"), 0.25);
  EXPECT_EQ(r.scalar_int64("step"), 250000);
  EXPECT_EQ(r.string("config"), std::string("a = 1\n\0tail\0", 13));
  EXPECT_EQ(r.string("empty_string"), "");
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"checkpoint.h5"});
}

TEST(Archive, NothingAppearsBeforeCommitAndAbandonedWriterLeavesNothing) {
  TempDir dir;
  const std::string path = dir.file("c.h5");
  {
    ArchiveWriter w(path);
    w.put_scalar("x", 1.0);
    EXPECT_FALSE(std::filesystem::exists(path));
  }
  EXPECT_TRUE(dir.entries().empty());
}

TEST(Archive, FailedCommitKeepsThePreviousCheckpoint) {
  TempDir dir;
  const std::string path = dir.file("c.h5");
  write_sample(path);
  const auto before = io_test::read_bytes(path);
  {
    ArchiveWriter abandoned(path);  // destroyed without commit
    abandoned.put_scalar("time", 9.0);
  }
  // A writer that throws half-way (here: a name added twice) and is then destroyed.
  const std::string msg = io_error_of([&] {
    ArchiveWriter w(path);
    w.put_scalar("time", 9.0);
    w.put_scalar("time", 10.0);
  });
  EXPECT_NE(msg.find("'time' added twice"), std::string::npos) << msg;
  EXPECT_EQ(io_test::read_bytes(path), before);
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"c.h5"});
  EXPECT_EQ(ArchiveReader(path).scalar_double("time"), 0.25);
}

TEST(Archive, DiskFullMidWriteKeepsThePreviousCheckpoint) {
  TempDir dir;
  const std::string path = dir.file("c.h5");
  write_sample(path);
  const auto before = io_test::read_bytes(path);
  io_detail::inject_write_failure_after(3);  // the third dataset write fails as on a full disk
  const std::string msg = io_error_of([&] { write_sample(path); });
  io_detail::inject_write_failure_after(0);
  EXPECT_NE(msg.find(path + ": cannot write dataset 'rng_state'"), std::string::npos) << msg;
  EXPECT_EQ(io_test::read_bytes(path), before);
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"c.h5"});
}

TEST(Archive, FlippedDataByteIsDetectedAndNamed) {
  TempDir dir;
  const std::string path = dir.file("c.h5");
  write_sample(path);
  const haddr_t addr = data_offset(path, "particles/id");
  ASSERT_NE(addr, HADDR_UNDEF);
  auto bytes = io_test::read_bytes(path);
  bytes[addr + 9] = static_cast<char>(bytes[addr + 9] ^ 0x01);  // one bit of the second id
  io_test::write_bytes(path, bytes);
  const std::string msg = io_error_of([&] { ArchiveReader r(path); });
  EXPECT_NE(msg.find(path), std::string::npos) << msg;
  EXPECT_NE(msg.find("checksum mismatch in dataset 'particles/id'"), std::string::npos) << msg;
}

TEST(Archive, FlippedStringByteIsDetected) {
  TempDir dir;
  const std::string path = dir.file("c.h5");
  write_sample(path);
  const haddr_t addr = data_offset(path, "config");
  auto bytes = io_test::read_bytes(path);
  bytes[addr + 2] = 'X';
  io_test::write_bytes(path, bytes);
  EXPECT_NE(io_error_of([&] { ArchiveReader r(path); }).find("checksum mismatch in dataset 'config'"),
            std::string::npos);
}

TEST(Archive, EveryFlippedByteIsRefusedOrHarmless) {
  // Flip every third byte of a small archive: the reader either refuses the file with an IoError
  // naming it or returns exactly the original values (the byte was padding). Never wrong data.
  // The loop runs in a child process: HDF5 1.10 keeps internal state after some metadata-checksum
  // failures (plain H5Fopen/H5Aopen do it too) and would print "infinite loop closing library"
  // when this process exits; the child leaves with _exit and takes that state with it.
  TempDir dir;
  const std::string path = dir.file("c.h5");
  {
    ArchiveWriter w(path);
    w.put("v", std::span<const double>(kDoubles));
    w.put_scalar("step", std::int64_t{7});
    w.commit();
  }
  const auto original = io_test::read_bytes(path);
  int pipe_fds[2];
  ASSERT_EQ(pipe(pipe_fds), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    int counts[4] = {0, 0, 0, 0};  // tried, refused, wrong data, message without the path
    for (std::size_t k = 0; k < original.size(); k += 3) {
      ++counts[0];
      auto bytes = original;
      bytes[k] = static_cast<char>(bytes[k] ^ 0x5A);
      const std::string bad = dir.file("bad.h5");
      io_test::write_bytes(bad, bytes);
      try {
        ArchiveReader r(bad);
        const auto v = r.doubles("v");
        if (v.size() != kDoubles.size() || std::memcmp(v.data(), kDoubles.data(), v.size() * sizeof(double)) != 0 ||
            r.scalar_int64("step") != 7)
          ++counts[2];
      } catch (const IoError& e) {
        ++counts[1];
        if (std::string(e.what()).find(bad) == std::string::npos) ++counts[3];
      } catch (...) {
        ++counts[3];
      }
    }
    (void)!write(pipe_fds[1], counts, sizeof counts);
    _exit(0);
  }
  close(pipe_fds[1]);
  int counts[4] = {-1, -1, -1, -1};
  const auto got = read(pipe_fds[0], counts, sizeof counts);
  close(pipe_fds[0]);
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_EQ(got, static_cast<ssize_t>(sizeof counts));
  EXPECT_EQ(counts[2], 0) << "flipped bytes that gave wrong data";
  EXPECT_EQ(counts[3], 0) << "refusals whose message does not name the file";
  EXPECT_GT(counts[1], counts[0] / 4) << counts[1] << " of " << counts[0] << " refused";
}

TEST(Archive, MissingTruncatedForeignAndWrongTypeAreClearErrors) {
  TempDir dir;
  const std::string missing = dir.file("none.h5");
  EXPECT_NE(io_error_of([&] { ArchiveReader r(missing); }).find(missing + ": no such file"), std::string::npos);

  const std::string path = dir.file("c.h5");
  write_sample(path);
  const auto bytes = io_test::read_bytes(path);
  const std::string cut = dir.file("cut.h5");
  io_test::write_bytes(cut, std::vector<char>(bytes.begin(), bytes.begin() + static_cast<long>(bytes.size() / 2)));
  EXPECT_NE(io_error_of([&] { ArchiveReader r(cut); }).find(cut), std::string::npos);

  const std::string snapshot = dir.file("snap.h5");
  write_snapshot_file(snapshot, Snapshot{}, {});
  EXPECT_NE(io_error_of([&] { ArchiveReader r(snapshot); }).find("not an hourglass archive"), std::string::npos);

  ArchiveReader r(path);
  std::string msg = io_error_of([&] { r.doubles("particles/id"); });
  EXPECT_NE(msg.find("'particles/id' holds int64 array, not float64 array"), std::string::npos) << msg;
  msg = io_error_of([&] { r.scalar_double("particles/position"); });
  EXPECT_NE(msg.find("not float64 scalar"), std::string::npos) << msg;
  msg = io_error_of([&] { r.int64s("velocity"); });
  EXPECT_NE(msg.find("no dataset 'velocity'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("particles/position"), std::string::npos) << msg;  // lists what is there
}

TEST(Archive, WriterRefusesMisuse) {
  TempDir dir;
  EXPECT_NE(io_error_of([&] { ArchiveWriter w(dir.file("no/such/dir/c.h5")); }).find("does not exist"),
            std::string::npos);
  ArchiveWriter w(dir.file("c.h5"));
  EXPECT_NE(io_error_of([&] { w.put_scalar("", 1.0); }).find("invalid dataset name"), std::string::npos);
  w.commit();
  EXPECT_NE(io_error_of([&] { w.put_scalar("late", 1.0); }).find("already committed"), std::string::npos);
  EXPECT_NE(io_error_of([&] { w.commit(); }).find("committed twice"), std::string::npos);
}

TEST(Archive, ManyDatasetsStayUnderHdf5ChecksumsSoDamageNeverCrashes) {
  // Found by fuzz/fuzz_checkpoint (docs/reliability.md): a damaged checkpoint could crash
  // HDF5 itself (a free of a wild pointer inside H5Lvisit): with more than 8 datasets the root
  // group's links went to HDF5's dense storage, part of which carries no checksum, so a damaged
  // link was decoded. The writer keeps every link in the group's object header, which is
  // checksummed; then each flipped byte is refused or harmless, and the reader never crashes.
  TempDir dir;
  const std::string path = dir.file("c.h5");
  {
    ArchiveWriter w(path);
    for (int k = 0; k < 40; ++k) w.put_scalar("value_" + std::to_string(k), static_cast<std::int64_t>(k));
    w.commit();
  }
  {
    hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    H5G_info_t info{};
    ASSERT_GE(H5Gget_info(f, &info), 0);
    H5Fclose(f);
    EXPECT_EQ(info.storage_type, H5G_STORAGE_TYPE_COMPACT);
    EXPECT_EQ(info.nlinks, 40u);
  }
  const auto original = io_test::read_bytes(path);
  int pipe_fds[2];
  ASSERT_EQ(pipe(pipe_fds), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {  // in a child, as in EveryFlippedByteIsRefusedOrHarmless, and so a crash is seen
    int counts[2] = {0, 0};  // tried, wrong data
    // Every 16th byte: before the fix any such subset of a 40-dataset archive hit the crash.
    for (std::size_t k = 0; k < original.size(); k += 16) {
      ++counts[0];
      auto bytes = original;
      bytes[k] = static_cast<char>(bytes[k] ^ 0x21);
      const std::string bad = dir.file("bad.h5");
      io_test::write_bytes(bad, bytes);
      try {
        ArchiveReader r(bad);
        for (int v = 0; v < 40; ++v)
          if (r.scalar_int64("value_" + std::to_string(v)) != v) ++counts[1];
      } catch (const IoError&) {
      }
    }
    (void)!write(pipe_fds[1], counts, sizeof counts);
    _exit(0);
  }
  close(pipe_fds[1]);
  int counts[2] = {-1, -1};
  const auto got = read(pipe_fds[0], counts, sizeof counts);
  close(pipe_fds[0]);
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFEXITED(status)) << "the reader crashed on a damaged archive (signal "
                                 << (WIFSIGNALED(status) ? WTERMSIG(status) : 0) << ")";
  ASSERT_EQ(got, static_cast<ssize_t>(sizeof counts));
  EXPECT_EQ(counts[1], 0) << "flipped bytes that gave wrong data";
}
