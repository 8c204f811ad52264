#pragma once
// Process-wide HDF5 settings for programs (not libraries) that write HDF5 files.
namespace hourglass {

// Call first in main(), before any other HDF5 use: HDF5 then does not run its own clean-up at
// exit. That clean-up closes every file still registered, and a file whose close failed (a full
// disk during a checkpoint write) stays registered and crashes it (HDF5 1.10, SIGSEGV in
// H5F__close_cb). Every file hourglass opens is closed by its owner before exit anyway.
void skip_hdf5_exit_cleanup();

}  // namespace hourglass
