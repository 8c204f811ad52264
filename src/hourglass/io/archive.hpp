#pragma once
// A flat HDF5 container of named arrays and scalar attributes, written atomically and verified on
// read: the storage of checkpoints (dem/) and of other machine-readable outputs. A reader that
// finds a missing dataset, a wrong type or size, or a checksum mismatch throws IoError naming it.
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace hourglass {

class ArchiveWriter {
 public:
  // Nothing appears at `path` until commit(); then the file is complete or absent.
  explicit ArchiveWriter(std::string path);
  ~ArchiveWriter();
  ArchiveWriter(const ArchiveWriter&) = delete;
  ArchiveWriter& operator=(const ArchiveWriter&) = delete;

  void put(const std::string& name, std::span<const double> values);
  void put(const std::string& name, std::span<const std::int64_t> values);
  void put(const std::string& name, std::span<const std::uint64_t> values);
  void put(const std::string& name, std::span<const std::int32_t> values);
  void put_scalar(const std::string& name, double value);
  void put_scalar(const std::string& name, std::int64_t value);
  void put_string(const std::string& name, const std::string& value);
  // Writes to a temporary file in the same directory, flushes it, renames it over `path`.
  void commit();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class ArchiveReader {
 public:
  explicit ArchiveReader(const std::string& path);  // throws IoError if missing or corrupt
  ~ArchiveReader();
  ArchiveReader(const ArchiveReader&) = delete;
  ArchiveReader& operator=(const ArchiveReader&) = delete;

  bool contains(const std::string& name) const;
  std::vector<double> doubles(const std::string& name) const;
  std::vector<std::int64_t> int64s(const std::string& name) const;
  std::vector<std::uint64_t> uint64s(const std::string& name) const;
  std::vector<std::int32_t> int32s(const std::string& name) const;
  double scalar_double(const std::string& name) const;
  std::int64_t scalar_int64(const std::string& name) const;
  std::string string(const std::string& name) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hourglass
