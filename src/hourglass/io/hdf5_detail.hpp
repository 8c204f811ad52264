#pragma once
// Internal to io/: thin RAII and error handling over the HDF5 C API, and the atomic-file helpers
// shared by the snapshot files and the archive. Not a public interface of the module.
#include <hdf5.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace hourglass::io_detail {

// Owns one HDF5 identifier and closes it with the matching H5*close.
class Handle {
 public:
  Handle() = default;
  explicit Handle(hid_t id) : id_(id) {}
  ~Handle() { reset(); }
  Handle(Handle&& o) noexcept : id_(o.id_) { o.id_ = H5I_INVALID_HID; }
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = o.id_;
      o.id_ = H5I_INVALID_HID;
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;

  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void reset();
  // Closes now and reports whether the close succeeded (a file close flushes; it can fail).
  bool close();

 private:
  hid_t id_ = H5I_INVALID_HID;
};

// While alive, HDF5 prints nothing to stderr; failures are turned into IoError by the callers,
// with the innermost message of HDF5's error stack appended by last_hdf5_error().
class SilenceHdf5 {
 public:
  SilenceHdf5();
  ~SilenceHdf5();
  SilenceHdf5(const SilenceHdf5&) = delete;
  SilenceHdf5& operator=(const SilenceHdf5&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

// The deepest description on HDF5's current error stack (e.g. "truncated file: eof = ..."),
// or an empty string.
std::string last_hdf5_error();

// Throws IoError "<path>: <what>[: <hdf5 detail>]".
[[noreturn]] void fail(const std::string& path, const std::string& what);

// ---- writing ----------------------------------------------------------------------------------

// Name of the per-dataset checksum attribute: CRC-32C of the dataset's bytes as written.
inline constexpr const char* kChecksumAttribute = "crc32c";

struct WriteOptions {
  bool checksum = false;  // attach kChecksumAttribute, verified by read_dataset
};

// One H5Dwrite for the whole array, contiguous layout. `dims` may be empty for a scalar dataset.
void write_dataset(const std::string& path, hid_t parent, const std::string& name, hid_t mem_type,
                   const std::vector<hsize_t>& dims, const void* data, const WriteOptions& opt,
                   hid_t lcpl = H5P_DEFAULT);
void write_string_dataset(const std::string& path, hid_t parent, const std::string& name,
                          const std::string& value);
void write_string_list_dataset(const std::string& path, hid_t parent, const std::string& name,
                               const std::vector<std::string>& values, bool scalar = false);
void write_string_attribute(const std::string& path, hid_t object, const std::string& name,
                            const std::string& value);
void write_string_list_attribute(const std::string& path, hid_t object, const std::string& name,
                                 const std::vector<std::string>& values);
void write_int_attribute(const std::string& path, hid_t object, const std::string& name,
                         const std::vector<std::int32_t>& values, bool scalar);
void write_uint32_attribute(const std::string& path, hid_t object, const std::string& name, std::uint32_t value);
void write_uint64_attribute(const std::string& path, hid_t object, const std::string& name, std::uint64_t value);
void write_int64_attribute(const std::string& path, hid_t object, const std::string& name, std::int64_t value);
void write_double_attribute(const std::string& path, hid_t object, const std::string& name, double value);
void write_double_list_attribute(const std::string& path, hid_t object, const std::string& name,
                                 const std::vector<double>& values);
Handle create_group(const std::string& path, hid_t parent, const std::string& name);

// ---- reading ----------------------------------------------------------------------------------

bool link_exists(hid_t parent, const std::string& name);  // handles nested "a/b/c"
Handle open_group(const std::string& path, hid_t parent, const std::string& name);
Handle open_dataset(const std::string& path, hid_t parent, const std::string& name);
std::vector<hsize_t> dataset_dims(const std::string& path, hid_t dset, const std::string& name);
H5T_class_t dataset_class(hid_t dset);
// Reads the whole dataset converted to `mem_type` into `out` (sized by the caller); when the
// dataset carries kChecksumAttribute and `mem_type` is its stored type, verifies it (IoError).
void read_dataset(const std::string& path, hid_t dset, const std::string& name, hid_t mem_type, void* out);
std::string read_string_dataset(const std::string& path, hid_t parent, const std::string& name);
std::vector<std::string> read_string_list_dataset(const std::string& path, hid_t parent, const std::string& name);
bool attribute_exists(hid_t object, const std::string& name);
std::string read_string_attribute(const std::string& path, hid_t object, const std::string& where,
                                  const std::string& name);
std::vector<std::int64_t> read_int_attribute(const std::string& path, hid_t object, const std::string& where,
                                             const std::string& name);
std::vector<double> read_double_attribute(const std::string& path, hid_t object, const std::string& where,
                                          const std::string& name);
std::vector<std::string> read_string_list_attribute(const std::string& path, hid_t object, const std::string& where,
                                                    const std::string& name);
std::uint64_t read_uint64_attribute(const std::string& path, hid_t object, const std::string& where,
                                    const std::string& name);

// Opens an existing HDF5 file read-only with clear messages for missing / not-HDF5 / truncated.
Handle open_file_readonly(const std::string& path);

// ---- atomic files -----------------------------------------------------------------------------

// A temporary sibling of `path` (same directory, so rename is atomic), hidden and not matching
// "*.h5", unique to this process and call.
std::string temporary_sibling(const std::string& path);
// Creates a new HDF5 file for writing (checksummed metadata format).
Handle create_file(const std::string& path, const std::string& reported_path);
// fsync(tmp); rename(tmp, path); fsync(directory) -- the fsyncs only when `durable`. Removes tmp
// and throws IoError on failure.
void publish(const std::string& tmp, const std::string& path, bool durable = true);
void remove_quietly(const std::string& path);

// CRC-32C of raw bytes (hardware instruction where the build targets SSE4.2).
std::uint32_t crc32c(const void* data, std::size_t bytes);

// Test hook: make the n-th subsequent dataset write (1-based) fail as a full disk would.
// 0 disables. Used only by the atomicity tests.
void inject_write_failure_after(int n);

}  // namespace hourglass::io_detail
