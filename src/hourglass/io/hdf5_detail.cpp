#include "hourglass/io/hdf5_detail.hpp"
#include "hourglass/io/hdf5_runtime.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>

#include <fmt/format.h>

#include "hourglass/core/error.hpp"

namespace hourglass::io_detail {

namespace fs = std::filesystem;

namespace {
// Links a group keeps in its object header before HDF5 would move them to dense storage.
constexpr unsigned kMaxCompactLinks = 65535;
}  // namespace

void Handle::reset() { (void)close(); }

bool Handle::close() {
  if (id_ < 0) return true;
  herr_t status = 0;
  switch (H5Iget_type(id_)) {
    case H5I_FILE: status = H5Fclose(id_); break;
    case H5I_GROUP: status = H5Gclose(id_); break;
    case H5I_DATASET: status = H5Dclose(id_); break;
    case H5I_DATASPACE: status = H5Sclose(id_); break;
    case H5I_DATATYPE: status = H5Tclose(id_); break;
    case H5I_ATTR: status = H5Aclose(id_); break;
    case H5I_GENPROP_LST: status = H5Pclose(id_); break;
    default: status = -1; break;
  }
  id_ = H5I_INVALID_HID;
  return status >= 0;
}

SilenceHdf5::SilenceHdf5() {
  H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}

SilenceHdf5::~SilenceHdf5() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }

namespace {

herr_t innermost_error(unsigned n, const H5E_error2_t* err, void* client) {
  auto* out = static_cast<std::string*>(client);
  // The upward walk starts at the deepest frame: the most specific description.
  if (n == 0 && err->desc != nullptr) *out = err->desc;
  return 0;
}

std::atomic<int> g_fail_after{0};
std::atomic<unsigned> g_tmp_counter{0};

void count_write(const std::string& path, const std::string& name) {
  int left = g_fail_after.load();
  if (left <= 0) return;
  if (--left == 0) {
    g_fail_after.store(0);
    throw IoError(fmt::format("{}: cannot write dataset '{}': No space left on device (injected)", path, name));
  }
  g_fail_after.store(left);
}

Handle make_fixed_string_type(std::size_t length) {
  Handle type(H5Tcopy(H5T_C_S1));
  H5Tset_size(type.get(), std::max<std::size_t>(length + 1, 1));
  H5Tset_strpad(type.get(), H5T_STR_NULLTERM);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  return type;
}

Handle make_variable_string_type() {
  Handle type(H5Tcopy(H5T_C_S1));
  H5Tset_size(type.get(), H5T_VARIABLE);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  return type;
}

// Reads n strings of `file_type` through `reader(mem_type, buffer)`.
template <class Reader>
std::vector<std::string> read_strings(hid_t file_type, std::size_t n, Reader&& reader) {
  std::vector<std::string> out(n);
  if (H5Tget_class(file_type) != H5T_STRING) throw std::runtime_error("is not a string");
  // HDF5 converts no character sets: the memory type takes the file's.
  const H5T_cset_t cset = H5Tget_cset(file_type);
  if (H5Tis_variable_str(file_type) > 0) {
    Handle mem = make_variable_string_type();
    H5Tset_cset(mem.get(), cset);
    std::vector<char*> ptrs(n, nullptr);
    if (n > 0 && reader(mem.get(), ptrs.data()) < 0) throw std::runtime_error("cannot be read");
    for (std::size_t k = 0; k < n; ++k) {
      if (ptrs[k] != nullptr) out[k] = ptrs[k];
      H5free_memory(ptrs[k]);
    }
    return out;
  }
  const std::size_t size = H5Tget_size(file_type);
  Handle mem(H5Tcopy(H5T_C_S1));
  H5Tset_size(mem.get(), size);
  H5Tset_strpad(mem.get(), H5T_STR_NULLPAD);
  H5Tset_cset(mem.get(), cset);
  std::vector<char> buffer(size * n + 1, '\0');
  if (n > 0 && reader(mem.get(), buffer.data()) < 0) throw std::runtime_error("cannot be read");
  for (std::size_t k = 0; k < n; ++k) {
    const char* s = buffer.data() + k * size;
    out[k].assign(s, strnlen(s, size));
  }
  return out;
}

}  // namespace

std::string last_hdf5_error() {
  std::string desc;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, innermost_error, &desc);
  // A failed write(2) is described with a dump of its arguments; the system's message is the part
  // a user needs ("file write failed: No space left on device").
  const std::string key = "error message = '";
  const auto at = desc.find(key);
  if (desc.rfind("file write failed", 0) == 0 && at != std::string::npos) {
    const auto end = desc.find('\'', at + key.size());
    if (end != std::string::npos) return "file write failed: " + desc.substr(at + key.size(), end - at - key.size());
  }
  return desc;
}

void fail(const std::string& path, const std::string& what) {
  const std::string detail = last_hdf5_error();
  if (detail.empty()) throw IoError(fmt::format("{}: {}", path, what));
  throw IoError(fmt::format("{}: {} (HDF5: {})", path, what, detail));
}

void inject_write_failure_after(int n) { g_fail_after.store(n); }

// ---- writing ----------------------------------------------------------------------------------

void write_dataset(const std::string& path, hid_t parent, const std::string& name, hid_t mem_type,
                   const std::vector<hsize_t>& dims, const void* data, const WriteOptions& opt, hid_t lcpl) {
  count_write(path, name);
  Handle space(dims.empty() ? H5Screate(H5S_SCALAR)
                            : H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr));
  if (!space.valid()) fail(path, fmt::format("cannot create the dataspace of '{}'", name));
  hsize_t count = 1;
  for (hsize_t d : dims) count *= d;
  Handle dcpl(H5Pcreate(H5P_DATASET_CREATE));
  H5Pset_fill_time(dcpl.get(), H5D_FILL_TIME_NEVER);
  // No creation/modification times: the same data gives byte-identical files.
  H5Pset_obj_track_times(dcpl.get(), false);
  Handle dset(H5Dcreate2(parent, name.c_str(), mem_type, space.get(), lcpl, dcpl.get(), H5P_DEFAULT));
  if (!dset.valid()) fail(path, fmt::format("cannot create dataset '{}'", name));
  if (count > 0 && H5Dwrite(dset.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
    fail(path, fmt::format("cannot write dataset '{}'", name));
  if (opt.checksum) {
    const std::size_t bytes = static_cast<std::size_t>(count) * H5Tget_size(mem_type);
    write_uint32_attribute(path, dset.get(), kChecksumAttribute, crc32c(count > 0 ? data : nullptr, bytes));
  }
  if (!dset.close()) fail(path, fmt::format("cannot close dataset '{}'", name));
}

// Strings are stored fixed-length: variable-length ones live in a global heap whose unused
// bytes HDF5 leaves uninitialised, so the same data would not give the same file.
void write_string_dataset(const std::string& path, hid_t parent, const std::string& name,
                          const std::string& value) {
  write_string_list_dataset(path, parent, name, {value}, true);
}

void write_string_list_dataset(const std::string& path, hid_t parent, const std::string& name,
                               const std::vector<std::string>& values, bool scalar) {
  count_write(path, name);
  std::size_t longest = 0;
  for (const auto& v : values) longest = std::max(longest, v.size());
  Handle type = make_fixed_string_type(longest);
  const std::size_t size = longest + 1;
  const hsize_t n = values.size();
  Handle space(scalar ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr));
  Handle dcpl(H5Pcreate(H5P_DATASET_CREATE));
  H5Pset_obj_track_times(dcpl.get(), false);
  Handle dset(H5Dcreate2(parent, name.c_str(), type.get(), space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT));
  if (!dset.valid()) fail(path, fmt::format("cannot create dataset '{}'", name));
  std::vector<char> buffer(size * values.size() + 1, '\0');
  for (std::size_t k = 0; k < values.size(); ++k) std::memcpy(buffer.data() + k * size, values[k].data(), values[k].size());
  if (n > 0 && H5Dwrite(dset.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buffer.data()) < 0)
    fail(path, fmt::format("cannot write dataset '{}'", name));
}

namespace {
void write_attribute(const std::string& path, hid_t object, const std::string& name, hid_t type, hid_t space,
                     const void* data) {
  Handle attr(H5Acreate2(object, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT));
  if (!attr.valid()) fail(path, fmt::format("cannot create attribute '{}'", name));
  if (H5Awrite(attr.get(), type, data) < 0) fail(path, fmt::format("cannot write attribute '{}'", name));
}
}  // namespace

void write_string_attribute(const std::string& path, hid_t object, const std::string& name,
                            const std::string& value) {
  Handle type = make_fixed_string_type(value.size());
  Handle space(H5Screate(H5S_SCALAR));
  std::vector<char> buffer(value.size() + 1, '\0');
  std::memcpy(buffer.data(), value.data(), value.size());
  write_attribute(path, object, name, type.get(), space.get(), buffer.data());
}

void write_string_list_attribute(const std::string& path, hid_t object, const std::string& name,
                                 const std::vector<std::string>& values) {
  std::size_t longest = 0;
  for (const auto& v : values) longest = std::max(longest, v.size());
  Handle type = make_fixed_string_type(longest);
  const std::size_t size = longest + 1;
  const hsize_t n = values.size();
  Handle space(H5Screate_simple(1, &n, nullptr));
  std::vector<char> buffer(size * values.size() + 1, '\0');
  for (std::size_t k = 0; k < values.size(); ++k) std::memcpy(buffer.data() + k * size, values[k].data(), values[k].size());
  write_attribute(path, object, name, type.get(), space.get(), buffer.data());
}

void write_int_attribute(const std::string& path, hid_t object, const std::string& name,
                         const std::vector<std::int32_t>& values, bool scalar) {
  const hsize_t n = values.size();
  Handle space(scalar ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr));
  write_attribute(path, object, name, H5T_NATIVE_INT32, space.get(), values.data());
}

void write_uint64_attribute(const std::string& path, hid_t object, const std::string& name, std::uint64_t value) {
  Handle space(H5Screate(H5S_SCALAR));
  write_attribute(path, object, name, H5T_NATIVE_UINT64, space.get(), &value);
}

void write_uint32_attribute(const std::string& path, hid_t object, const std::string& name, std::uint32_t value) {
  Handle space(H5Screate(H5S_SCALAR));
  write_attribute(path, object, name, H5T_NATIVE_UINT32, space.get(), &value);
}

void write_int64_attribute(const std::string& path, hid_t object, const std::string& name, std::int64_t value) {
  Handle space(H5Screate(H5S_SCALAR));
  write_attribute(path, object, name, H5T_NATIVE_INT64, space.get(), &value);
}

void write_double_attribute(const std::string& path, hid_t object, const std::string& name, double value) {
  Handle space(H5Screate(H5S_SCALAR));
  write_attribute(path, object, name, H5T_NATIVE_DOUBLE, space.get(), &value);
}

void write_double_list_attribute(const std::string& path, hid_t object, const std::string& name,
                                 const std::vector<double>& values) {
  const hsize_t n = values.size();
  Handle space(H5Screate_simple(1, &n, nullptr));
  write_attribute(path, object, name, H5T_NATIVE_DOUBLE, space.get(), values.data());
}

Handle create_group(const std::string& path, hid_t parent, const std::string& name) {
  Handle gcpl(H5Pcreate(H5P_GROUP_CREATE));
  H5Pset_obj_track_times(gcpl.get(), false);
  H5Pset_link_phase_change(gcpl.get(), kMaxCompactLinks, kMaxCompactLinks);  // as in create_file
  Handle g(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, gcpl.get(), H5P_DEFAULT));
  if (!g.valid()) fail(path, fmt::format("cannot create group '{}'", name));
  return g;
}

// ---- reading ----------------------------------------------------------------------------------

bool link_exists(hid_t parent, const std::string& name) {
  std::size_t pos = 0;
  while (true) {
    const std::size_t slash = name.find('/', pos);
    const std::string prefix = name.substr(0, slash);
    if (!prefix.empty() && H5Lexists(parent, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
    if (slash == std::string::npos) return true;
    pos = slash + 1;
  }
}

Handle open_group(const std::string& path, hid_t parent, const std::string& name) {
  // fail() adds HDF5's reason when the lookup itself failed (a damaged file), not just found nothing.
  if (!link_exists(parent, name)) fail(path, fmt::format("missing group '{}'", name));
  Handle g(H5Gopen2(parent, name.c_str(), H5P_DEFAULT));
  if (!g.valid()) fail(path, fmt::format("cannot open group '{}'", name));
  return g;
}

Handle open_dataset(const std::string& path, hid_t parent, const std::string& name) {
  if (!link_exists(parent, name)) fail(path, fmt::format("missing dataset '{}'", name));  // as in open_group
  Handle d(H5Dopen2(parent, name.c_str(), H5P_DEFAULT));
  if (!d.valid()) fail(path, fmt::format("cannot open dataset '{}' (corrupt file?)", name));
  return d;
}

std::vector<hsize_t> dataset_dims(const std::string& path, hid_t dset, const std::string& name) {
  Handle space(H5Dget_space(dset));
  const int rank = space.valid() ? H5Sget_simple_extent_ndims(space.get()) : -1;
  if (rank < 0) fail(path, fmt::format("cannot read the shape of dataset '{}'", name));
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  if (rank > 0) H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  return dims;
}

H5T_class_t dataset_class(hid_t dset) {
  Handle type(H5Dget_type(dset));
  return type.valid() ? H5Tget_class(type.get()) : H5T_NO_CLASS;
}

void read_dataset(const std::string& path, hid_t dset, const std::string& name, hid_t mem_type, void* out) {
  Handle space(H5Dget_space(dset));
  const hssize_t count = H5Sget_simple_extent_npoints(space.get());
  if (count > 0 && H5Dread(dset, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out) < 0)
    fail(path, fmt::format("cannot read dataset '{}' (corrupt data?)", name));
  if (!attribute_exists(dset, kChecksumAttribute)) return;  // a file from another writer
  // The checksum is over the bytes as written (native types); a converted read cannot be checked.
  Handle file_type(H5Dget_type(dset));
  if (H5Tequal(file_type.get(), mem_type) <= 0) return;
  const std::uint32_t want = static_cast<std::uint32_t>(read_uint64_attribute(path, dset, name, kChecksumAttribute));
  const std::size_t bytes = static_cast<std::size_t>(count) * H5Tget_size(mem_type);
  const std::uint32_t got = crc32c(count > 0 ? out : nullptr, bytes);
  if (want != got)
    throw IoError(fmt::format("{}: checksum mismatch in dataset '{}' (stored crc32c {:08x}, computed {:08x}): the file is corrupt",
                              path, name, want, got));
}

std::string read_string_dataset(const std::string& path, hid_t parent, const std::string& name) {
  Handle dset = open_dataset(path, parent, name);
  Handle type(H5Dget_type(dset.get()));
  try {
    auto v = read_strings(type.get(), 1, [&](hid_t mem, void* buf) {
      return H5Dread(dset.get(), mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf);
    });
    return v[0];
  } catch (const std::runtime_error& e) {
    fail(path, fmt::format("dataset '{}' {}", name, e.what()));
  }
}

std::vector<std::string> read_string_list_dataset(const std::string& path, hid_t parent, const std::string& name) {
  Handle dset = open_dataset(path, parent, name);
  const auto dims = dataset_dims(path, dset.get(), name);
  if (dims.size() != 1) throw IoError(fmt::format("{}: dataset '{}' must be a 1-D list of strings", path, name));
  Handle type(H5Dget_type(dset.get()));
  try {
    return read_strings(type.get(), dims[0], [&](hid_t mem, void* buf) {
      return H5Dread(dset.get(), mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf);
    });
  } catch (const std::runtime_error& e) {
    fail(path, fmt::format("dataset '{}' {}", name, e.what()));
  }
}

bool attribute_exists(hid_t object, const std::string& name) { return H5Aexists(object, name.c_str()) > 0; }

namespace {
Handle open_attribute(const std::string& path, hid_t object, const std::string& where, const std::string& name) {
  if (!attribute_exists(object, name))
    throw IoError(fmt::format("{}: missing attribute '{}' of '{}'", path, name, where));
  Handle attr(H5Aopen(object, name.c_str(), H5P_DEFAULT));
  if (!attr.valid()) fail(path, fmt::format("cannot open attribute '{}' of '{}'", name, where));
  return attr;
}
hsize_t attribute_count(hid_t attr) {
  Handle space(H5Aget_space(attr));
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  return n < 0 ? 0 : static_cast<hsize_t>(n);
}
}  // namespace

std::string read_string_attribute(const std::string& path, hid_t object, const std::string& where,
                                  const std::string& name) {
  Handle attr = open_attribute(path, object, where, name);
  Handle type(H5Aget_type(attr.get()));
  try {
    auto v = read_strings(type.get(), 1, [&](hid_t mem, void* buf) { return H5Aread(attr.get(), mem, buf); });
    return v[0];
  } catch (const std::runtime_error& e) {
    throw IoError(fmt::format("{}: attribute '{}' of '{}' {}", path, name, where, e.what()));
  }
}

std::vector<std::int64_t> read_int_attribute(const std::string& path, hid_t object, const std::string& where,
                                             const std::string& name) {
  Handle attr = open_attribute(path, object, where, name);
  Handle type(H5Aget_type(attr.get()));
  if (H5Tget_class(type.get()) != H5T_INTEGER)
    throw IoError(fmt::format("{}: attribute '{}' of '{}' is not an integer", path, name, where));
  std::vector<std::int64_t> out(attribute_count(attr.get()));
  if (!out.empty() && H5Aread(attr.get(), H5T_NATIVE_INT64, out.data()) < 0)
    fail(path, fmt::format("cannot read attribute '{}' of '{}'", name, where));
  return out;
}

std::vector<double> read_double_attribute(const std::string& path, hid_t object, const std::string& where,
                                          const std::string& name) {
  Handle attr = open_attribute(path, object, where, name);
  Handle type(H5Aget_type(attr.get()));
  const H5T_class_t cls = H5Tget_class(type.get());
  if (cls != H5T_FLOAT && cls != H5T_INTEGER)
    throw IoError(fmt::format("{}: attribute '{}' of '{}' is not numeric", path, name, where));
  std::vector<double> out(attribute_count(attr.get()));
  if (!out.empty() && H5Aread(attr.get(), H5T_NATIVE_DOUBLE, out.data()) < 0)
    fail(path, fmt::format("cannot read attribute '{}' of '{}'", name, where));
  return out;
}

std::vector<std::string> read_string_list_attribute(const std::string& path, hid_t object, const std::string& where,
                                                    const std::string& name) {
  Handle attr = open_attribute(path, object, where, name);
  Handle type(H5Aget_type(attr.get()));
  try {
    return read_strings(type.get(), attribute_count(attr.get()),
                        [&](hid_t mem, void* buf) { return H5Aread(attr.get(), mem, buf); });
  } catch (const std::runtime_error& e) {
    throw IoError(fmt::format("{}: attribute '{}' of '{}' {}", path, name, where, e.what()));
  }
}

std::uint64_t read_uint64_attribute(const std::string& path, hid_t object, const std::string& where,
                                    const std::string& name) {
  Handle attr = open_attribute(path, object, where, name);
  Handle type(H5Aget_type(attr.get()));
  if (H5Tget_class(type.get()) != H5T_INTEGER || attribute_count(attr.get()) != 1)
    throw IoError(fmt::format("{}: attribute '{}' of '{}' is not an integer scalar", path, name, where));
  std::uint64_t v = 0;
  if (H5Aread(attr.get(), H5T_NATIVE_UINT64, &v) < 0)
    fail(path, fmt::format("cannot read attribute '{}' of '{}'", name, where));
  return v;
}

Handle open_file_readonly(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw IoError(fmt::format("{}: no such file", path));
  if (!fs::is_regular_file(path, ec)) throw IoError(fmt::format("{}: not a regular file", path));
  if (H5Fis_hdf5(path.c_str()) <= 0)
    fail(path, "not an HDF5 file (missing or corrupt HDF5 header)");
  Handle fapl(H5Pcreate(H5P_FILE_ACCESS));
  H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG);
  Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl.get()));
  if (!file.valid()) fail(path, "cannot open the HDF5 file (truncated or corrupt)");
  return file;
}

// ---- atomic files -----------------------------------------------------------------------------

std::string temporary_sibling(const std::string& path) {
  const fs::path p(path);
  const std::string name = fmt::format(".{}.tmp.{}.{}", p.filename().string(), static_cast<long>(getpid()),
                                       g_tmp_counter.fetch_add(1));
  return (p.parent_path() / name).string();
}

Handle create_file(const std::string& path, const std::string& reported_path) {
  Handle fapl(H5Pcreate(H5P_FILE_ACCESS));
  // The 1.8 format has checksummed metadata (superblock v2, object header v2), so a damaged
  // header is detected, and every HDF5 reader from 1.8 on (ParaView, h5py) opens it.
  H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_V18, H5F_LIBVER_V18);
  // The root group too carries no times, so that the same data gives byte-identical files.
  Handle fcpl(H5Pcreate(H5P_FILE_CREATE));
  H5Pset_obj_track_times(fcpl.get(), false);
  // Every link of the root group stays in its (checksummed) object header. Past 8 links HDF5
  // would move them to dense storage, whose heap blocks carry no checksum: a damaged byte there
  // is decoded, and HDF5 1.10 can then crash (found by fuzz/fuzz_checkpoint).
  if (H5Pset_link_phase_change(fcpl.get(), kMaxCompactLinks, kMaxCompactLinks) < 0)
    fail(reported_path, "cannot set the link storage of the file");
  Handle file(H5Fcreate(path.c_str(), H5F_ACC_EXCL, fcpl.get(), fapl.get()));
  if (!file.valid()) {
    const fs::path dir = fs::path(reported_path).parent_path();
    std::error_code ec;
    if (!dir.empty() && !fs::is_directory(dir, ec))
      throw IoError(fmt::format("{}: cannot create file: directory '{}' does not exist", reported_path, dir.string()));
    fail(reported_path, "cannot create file");
  }
  return file;
}

void remove_quietly(const std::string& path) {
  std::error_code ec;
  fs::remove(path, ec);
}

void publish(const std::string& tmp, const std::string& path, bool durable) {
  if (durable) {
    const int fd = ::open(tmp.c_str(), O_RDONLY);
    if (fd < 0 || ::fsync(fd) != 0) {
      const int err = errno;
      if (fd >= 0) ::close(fd);
      remove_quietly(tmp);
      throw IoError(fmt::format("{}: cannot flush the temporary file '{}': {}", path, tmp, std::strerror(err)));
    }
    ::close(fd);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    remove_quietly(tmp);
    throw IoError(fmt::format("{}: cannot replace the file: {}", path, std::strerror(err)));
  }
  if (!durable) return;
  fs::path dir = fs::path(path).parent_path();
  if (dir.empty()) dir = ".";
  // The rename is durable only once the directory entry is on disk.
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (dfd >= 0) {
    (void)::fsync(dfd);
    ::close(dfd);
  }
}

namespace {
// CRC-32C (Castagnoli, reflected polynomial 0x82F63B78), the checksum of iSCSI and ext4.
constexpr std::array<std::uint32_t, 256> make_crc32c_table() {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t k = 0; k < 256; ++k) {
    std::uint32_t c = k;
    for (int b = 0; b < 8; ++b) c = (c & 1u) ? (c >> 1) ^ 0x82F63B78u : c >> 1;
    t[k] = c;
  }
  return t;
}
constexpr auto kCrc32cTable = make_crc32c_table();
}  // namespace

std::uint32_t crc32c(const void* data, std::size_t bytes) {
  const auto* p = static_cast<const unsigned char*>(data);
  std::uint32_t c = 0xFFFFFFFFu;
#if defined(__SSE4_2__) && defined(__x86_64__)
  // The SSE4.2 instruction computes the same polynomial 8 bytes at a time (~10x the table).
  std::uint64_t c64 = c;
  while (bytes >= 8) {
    std::uint64_t word;
    std::memcpy(&word, p, 8);
    c64 = __builtin_ia32_crc32di(c64, word);
    p += 8;
    bytes -= 8;
  }
  c = static_cast<std::uint32_t>(c64);
#endif
  while (bytes > 0) {
    c = kCrc32cTable[(c ^ *p++) & 0xFFu] ^ (c >> 8);
    --bytes;
  }
  return c ^ 0xFFFFFFFFu;
}

}  // namespace hourglass::io_detail

namespace hourglass {

void skip_hdf5_exit_cleanup() { (void)H5dont_atexit(); }

}  // namespace hourglass
