#include "hourglass/io/archive.hpp"

#include <algorithm>
#include <cstring>
#include <set>

#include <fmt/format.h>

#include "hourglass/core/error.hpp"
#include "hourglass/io/hdf5_detail.hpp"

namespace hourglass {

using io_detail::Handle;

namespace {

constexpr const char* kFormatName = "hourglass archive";
constexpr std::int64_t kFormatVersion = 1;

// What a dataset holds, as the accessors check it.
enum class Kind { Float64, Int64, UInt64, Int32, String, Other };

struct Stored {
  Kind kind = Kind::Other;
  int rank = 0;
  hsize_t count = 0;
};

const char* kind_name(Kind k) {
  switch (k) {
    case Kind::Float64: return "float64";
    case Kind::Int64: return "int64";
    case Kind::UInt64: return "uint64";
    case Kind::Int32: return "int32";
    case Kind::String: return "string";
    default: return "an unsupported type";
  }
}

hid_t memory_type(Kind k) {
  switch (k) {
    case Kind::Float64: return H5T_NATIVE_DOUBLE;
    case Kind::Int64: return H5T_NATIVE_INT64;
    case Kind::UInt64: return H5T_NATIVE_UINT64;
    case Kind::Int32: return H5T_NATIVE_INT32;
    default: return H5I_INVALID_HID;
  }
}

std::size_t element_size(Kind k) { return k == Kind::Int32 ? 4 : 8; }

Stored inspect(hid_t dset) {
  Stored s;
  Handle type(H5Dget_type(dset));
  const H5T_class_t cls = H5Tget_class(type.get());
  const std::size_t size = H5Tget_size(type.get());
  if (cls == H5T_FLOAT && size == 8) s.kind = Kind::Float64;
  if (cls == H5T_INTEGER) {
    const bool is_signed = H5Tget_sign(type.get()) == H5T_SGN_2;
    if (size == 8) s.kind = is_signed ? Kind::Int64 : Kind::UInt64;
    if (size == 4 && is_signed) s.kind = Kind::Int32;
  }
  if (cls == H5T_STRING && H5Tis_variable_str(type.get()) <= 0) s.kind = Kind::String;
  Handle space(H5Dget_space(dset));
  s.rank = H5Sget_simple_extent_ndims(space.get());
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  s.count = n < 0 ? 0 : static_cast<hsize_t>(n);
  if (s.kind == Kind::String) s.count = size;
  return s;
}

// The exact bytes a dataset holds (strings: their characters, trailing padding cut to the
// length recorded at write time), checked against the stored checksum.
std::vector<unsigned char> read_verified(const std::string& path, hid_t file, const std::string& name,
                                         Stored* shape = nullptr) {
  Handle dset(H5Dopen2(file, name.c_str(), H5P_DEFAULT));
  if (!dset.valid()) io_detail::fail(path, fmt::format("cannot open dataset '{}' (corrupt archive?)", name));
  const Stored s = inspect(dset.get());
  if (shape != nullptr) *shape = s;
  std::vector<unsigned char> bytes;
  if (s.kind == Kind::Other)
    throw IoError(fmt::format("{}: dataset '{}' has a type this program never writes (corrupt archive?)", path, name));
  if (s.kind == Kind::String) {
    Handle type(H5Dget_type(dset.get()));
    bytes.resize(s.count);
    if (H5Dread(dset.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data()) < 0)
      io_detail::fail(path, fmt::format("cannot read dataset '{}'", name));
    const std::uint64_t length = io_detail::read_uint64_attribute(path, dset.get(), name, "length");
    if (length > bytes.size())
      throw IoError(fmt::format("{}: dataset '{}' records a length longer than its data (corrupt archive)", path, name));
    bytes.resize(length);
  } else {
    bytes.resize(s.count * element_size(s.kind));
    if (s.count > 0 &&
        H5Dread(dset.get(), memory_type(s.kind), H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data()) < 0)
      io_detail::fail(path, fmt::format("cannot read dataset '{}'", name));
  }
  const std::uint64_t want = io_detail::read_uint64_attribute(path, dset.get(), name, io_detail::kChecksumAttribute);
  const std::uint32_t got = io_detail::crc32c(bytes.data(), bytes.size());
  if (want != got)
    throw IoError(fmt::format("{}: checksum mismatch in dataset '{}' (stored crc32c {:08x}, computed {:08x}): the file is corrupt",
                              path, name, want, got));
  return bytes;
}

herr_t collect_datasets(hid_t group, const char* name, const H5L_info_t*, void* data) {
  Handle obj(H5Oopen(group, name, H5P_DEFAULT));
  if (obj.valid() && H5Iget_type(obj.get()) == H5I_DATASET) static_cast<std::vector<std::string>*>(data)->push_back(name);
  return 0;
}

}  // namespace

// ---- writer -----------------------------------------------------------------------------------

struct ArchiveWriter::Impl {
  std::string path;
  std::string tmp;
  Handle file;
  Handle lcpl;
  std::set<std::string> names;
  bool committed = false;

  void check_name(const std::string& name) {
    if (committed) throw IoError(fmt::format("{}: cannot add '{}': the archive is already committed", path, name));
    if (name.empty() || name.front() == '/' || name.back() == '/' || name.find("//") != std::string::npos)
      throw IoError(fmt::format("{}: invalid dataset name '{}'", path, name));
    if (!names.insert(name).second) throw IoError(fmt::format("{}: dataset '{}' added twice", path, name));
  }

  // The groups above a dataset are made here, not by HDF5's intermediate groups, so that they
  // keep their links compact (checksummed) as create_group does.
  void make_parents(const std::string& name) {
    for (auto slash = name.find('/'); slash != std::string::npos; slash = name.find('/', slash + 1)) {
      const std::string parent = name.substr(0, slash);
      if (!io_detail::link_exists(file.get(), parent)) (void)io_detail::create_group(path, file.get(), parent);
    }
  }

  void put_array(const std::string& name, hid_t type, std::vector<hsize_t> dims, const void* data) {
    check_name(name);
    io_detail::SilenceHdf5 quiet;
    make_parents(name);
    io_detail::write_dataset(path, file.get(), name, type, dims, data, io_detail::WriteOptions{true}, lcpl.get());
  }
};

ArchiveWriter::ArchiveWriter(std::string path) : impl_(std::make_unique<Impl>()) {
  impl_->path = std::move(path);
  impl_->tmp = io_detail::temporary_sibling(impl_->path);
  io_detail::SilenceHdf5 quiet;
  impl_->file = io_detail::create_file(impl_->tmp, impl_->path);
  impl_->lcpl = Handle(H5Pcreate(H5P_LINK_CREATE));
  H5Pset_create_intermediate_group(impl_->lcpl.get(), 1);
  try {
    io_detail::write_string_attribute(impl_->path, impl_->file.get(), "format", kFormatName);
    io_detail::write_int64_attribute(impl_->path, impl_->file.get(), "format_version", kFormatVersion);
  } catch (...) {
    impl_->file.reset();
    io_detail::remove_quietly(impl_->tmp);
    throw;
  }
}

ArchiveWriter::~ArchiveWriter() {
  if (impl_ && !impl_->committed) {
    io_detail::SilenceHdf5 quiet;
    impl_->lcpl.reset();
    impl_->file.reset();
    io_detail::remove_quietly(impl_->tmp);
  }
}

void ArchiveWriter::put(const std::string& name, std::span<const double> values) {
  impl_->put_array(name, H5T_NATIVE_DOUBLE, {values.size()}, values.data());
}
void ArchiveWriter::put(const std::string& name, std::span<const std::int64_t> values) {
  impl_->put_array(name, H5T_NATIVE_INT64, {values.size()}, values.data());
}
void ArchiveWriter::put(const std::string& name, std::span<const std::uint64_t> values) {
  impl_->put_array(name, H5T_NATIVE_UINT64, {values.size()}, values.data());
}
void ArchiveWriter::put(const std::string& name, std::span<const std::int32_t> values) {
  impl_->put_array(name, H5T_NATIVE_INT32, {values.size()}, values.data());
}
void ArchiveWriter::put_scalar(const std::string& name, double value) {
  impl_->put_array(name, H5T_NATIVE_DOUBLE, {}, &value);
}
void ArchiveWriter::put_scalar(const std::string& name, std::int64_t value) {
  impl_->put_array(name, H5T_NATIVE_INT64, {}, &value);
}

void ArchiveWriter::put_string(const std::string& name, const std::string& value) {
  impl_->check_name(name);
  io_detail::SilenceHdf5 quiet;
  impl_->make_parents(name);
  // Fixed-length, null-padded: h5py reads it as bytes; the recorded length keeps trailing NULs.
  Handle type(H5Tcopy(H5T_C_S1));
  H5Tset_size(type.get(), std::max<std::size_t>(value.size(), 1));
  H5Tset_strpad(type.get(), H5T_STR_NULLPAD);
  std::string padded = value;
  if (padded.empty()) padded.push_back('\0');
  io_detail::write_dataset(impl_->path, impl_->file.get(), name, type.get(), {}, padded.data(),
                           io_detail::WriteOptions{false}, impl_->lcpl.get());
  Handle dset(H5Dopen2(impl_->file.get(), name.c_str(), H5P_DEFAULT));
  io_detail::write_uint64_attribute(impl_->path, dset.get(), "length", value.size());
  io_detail::write_uint32_attribute(impl_->path, dset.get(), io_detail::kChecksumAttribute,
                                    io_detail::crc32c(value.data(), value.size()));
}

void ArchiveWriter::commit() {
  if (impl_->committed) throw IoError(fmt::format("{}: archive committed twice", impl_->path));
  io_detail::SilenceHdf5 quiet;
  try {
    impl_->lcpl.reset();
    if (H5Fflush(impl_->file.get(), H5F_SCOPE_GLOBAL) < 0 || !impl_->file.close())
      io_detail::fail(impl_->path, "cannot flush the archive");
    io_detail::publish(impl_->tmp, impl_->path);
  } catch (...) {
    impl_->file.reset();
    io_detail::remove_quietly(impl_->tmp);
    impl_->committed = true;  // nothing left to clean up
    throw;
  }
  impl_->committed = true;
}

// ---- reader -----------------------------------------------------------------------------------

struct ArchiveReader::Impl {
  std::string path;
  Handle file;
  std::vector<std::string> names;

  [[noreturn]] void missing(const std::string& name) const {
    std::string held;
    for (std::size_t k = 0; k < names.size() && k < 20; ++k) held += (k ? ", " : "") + names[k];
    if (names.size() > 20) held += ", ...";
    throw IoError(fmt::format("{}: no dataset '{}' in the archive (it holds: {})", path, name, held));
  }

  std::vector<unsigned char> bytes(const std::string& name, Kind kind, bool scalar) const {
    if (!io_detail::link_exists(file.get(), name)) missing(name);
    io_detail::SilenceHdf5 quiet;
    Stored s;
    auto data = read_verified(path, file.get(), name, &s);
    const bool is_scalar = s.rank == 0;
    if (s.kind != kind || (kind != Kind::String && is_scalar != scalar))
      throw IoError(fmt::format("{}: dataset '{}' holds {} {}, not {} {}", path, name, kind_name(s.kind),
                                is_scalar ? "scalar" : "array", kind_name(kind), scalar ? "scalar" : "array"));
    return data;
  }

  template <class T>
  std::vector<T> array(const std::string& name, Kind kind) const {
    const auto raw = bytes(name, kind, false);
    std::vector<T> out(raw.size() / sizeof(T));
    if (!raw.empty()) std::memcpy(out.data(), raw.data(), raw.size());
    return out;
  }
  template <class T>
  T scalar(const std::string& name, Kind kind) const {
    const auto raw = bytes(name, kind, true);
    T out{};
    if (raw.size() != sizeof(T)) throw IoError(fmt::format("{}: dataset '{}' has the wrong size", path, name));
    std::memcpy(&out, raw.data(), sizeof(T));
    return out;
  }
};

ArchiveReader::ArchiveReader(const std::string& path) : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  io_detail::SilenceHdf5 quiet;
  impl_->file = io_detail::open_file_readonly(path);
  const hid_t f = impl_->file.get();
  if (!io_detail::attribute_exists(f, "format") ||
      io_detail::read_string_attribute(path, f, "/", "format") != kFormatName)
    throw IoError(fmt::format("{}: not an hourglass archive (no 'format' attribute '{}')", path, kFormatName));
  const auto version = io_detail::read_int_attribute(path, f, "/", "format_version");
  if (version.size() != 1 || version[0] != kFormatVersion)
    throw IoError(fmt::format("{}: unsupported archive format version (this program reads version {})", path,
                              kFormatVersion));
  if (H5Lvisit(f, H5_INDEX_NAME, H5_ITER_INC, collect_datasets, &impl_->names) < 0)
    io_detail::fail(path, "cannot list the archive's datasets (corrupt archive?)");
  // Every dataset is verified up front, so a damaged checkpoint is refused before any of it is used.
  for (const auto& name : impl_->names) (void)read_verified(path, f, name);
}

ArchiveReader::~ArchiveReader() = default;

bool ArchiveReader::contains(const std::string& name) const {
  for (const auto& n : impl_->names)
    if (n == name) return true;
  return false;
}
std::vector<double> ArchiveReader::doubles(const std::string& name) const {
  return impl_->array<double>(name, Kind::Float64);
}
std::vector<std::int64_t> ArchiveReader::int64s(const std::string& name) const {
  return impl_->array<std::int64_t>(name, Kind::Int64);
}
std::vector<std::uint64_t> ArchiveReader::uint64s(const std::string& name) const {
  return impl_->array<std::uint64_t>(name, Kind::UInt64);
}
std::vector<std::int32_t> ArchiveReader::int32s(const std::string& name) const {
  return impl_->array<std::int32_t>(name, Kind::Int32);
}
double ArchiveReader::scalar_double(const std::string& name) const { return impl_->scalar<double>(name, Kind::Float64); }
std::int64_t ArchiveReader::scalar_int64(const std::string& name) const {
  return impl_->scalar<std::int64_t>(name, Kind::Int64);
}
std::string ArchiveReader::string(const std::string& name) const {
  const auto raw = impl_->bytes(name, Kind::String, true);
  return std::string(raw.begin(), raw.end());
}

}  // namespace hourglass
