// Fuzz target: the snapshot file reader (io/snapshot_file, HDF5/H5MD). The input is the file.
// Expected: a snapshot or an IoError; anything else is a finding.
#include <hdf5.h>

#include "fuzz_util.hpp"
#include "hourglass/core/error.hpp"
#include "hourglass/io/snapshot_file.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // HDF5's error stacks would flood the log
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = fuzz::write_input("snap.h5", fuzz::as_text(data, size));
  try {
    hourglass::SnapshotMetadata meta;
    (void)hourglass::read_snapshot_file(path, &meta);
  } catch (const hourglass::Error& e) {
    fuzz::rejected(e);
  }
  return 0;
}
