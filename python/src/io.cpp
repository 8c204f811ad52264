// File bindings: the checksum that guards every numeric dataset of our HDF5 files (the Python
// reader verifies snapshots with it) and a snapshot writer for particle data from anywhere.
#include <pybind11/pybind11.h>

#include <string>

#include "bindings.hpp"
#include "hourglass/core/error.hpp"
#include "hourglass/io/checksum.hpp"
#include "hourglass/io/snapshot_file.hpp"

namespace py = pybind11;
using namespace pybind11::literals;

namespace hourglass::python {

void bind_io(py::module_& m) {
  m.def(
      "crc32c",
      [](const py::buffer& data) {
        const py::buffer_info info = data.request();
        // Only C-contiguous bytes have one meaning (np.ascontiguousarray makes any array so).
        py::ssize_t expected = info.itemsize;
        for (py::ssize_t d = info.ndim - 1; d >= 0; --d) {
          if (info.shape[static_cast<std::size_t>(d)] > 1 && info.strides[static_cast<std::size_t>(d)] != expected)
            throw Error("crc32c: the buffer is not C-contiguous (pass np.ascontiguousarray(a))");
          expected *= info.shape[static_cast<std::size_t>(d)];
        }
        return crc32c(info.ptr, static_cast<std::size_t>(info.size * info.itemsize));
      },
      "data"_a, "CRC-32C (Castagnoli) of a buffer's bytes: the 'crc32c' attribute of our HDF5 datasets.");

  m.def(
      "write_snapshot",
      [](const std::string& path, const py::dict& snapshot) {
        write_snapshot_file(path, snapshot_of(snapshot), SnapshotMetadata{});
      },
      "path"_a, "snapshot"_a,
      "Writes a snapshot dict (as read_snapshot returns: position, velocity (N, 3), radius, mass (N,), "
      "optional id, time, step, dim, contacts) as an hourglass snapshot file with checksums, atomically.");
}

}  // namespace hourglass::python
