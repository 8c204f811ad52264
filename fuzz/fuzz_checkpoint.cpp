// Fuzz target: the checkpoint reader (io/archive, HDF5, and the restore of dem/simulation that
// reads a checkpoint's datasets). The input is the file; it is restored into a simulation of
// fuzz/small_silo.toml, the deck the seed checkpoints were written with. Expected: a restored
// state or an IoError/ConfigError; anything else is a finding.
#include <hdf5.h>

#include <memory>

#include "fuzz_util.hpp"
#include "hourglass/core/error.hpp"
#include "hourglass/dem/silo_config.hpp"
#include "hourglass/dem/simulation.hpp"
#include "hourglass/io/archive.hpp"
#include "hourglass/io/config.hpp"

namespace {
std::unique_ptr<hourglass::dem::SiloSimulation> g_sim;
}

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // HDF5's error stacks would flood the log
  const hourglass::ConfigFile deck = hourglass::ConfigFile::load(HOURGLASS_FUZZ_DECK);
  g_sim = std::make_unique<hourglass::dem::SiloSimulation>(hourglass::dem::parse_silo_config(deck), 1);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = fuzz::write_input("checkpoint.h5", fuzz::as_text(data, size));
  try {
    const hourglass::ArchiveReader archive(path);  // every dataset verified
    (void)archive.contains("format");
  } catch (const hourglass::Error& e) {
    fuzz::rejected(e);
    return 0;
  }
  try {
    g_sim->restore_checkpoint(path);
  } catch (const hourglass::Error& e) {
    fuzz::rejected(e);
  }
  return 0;
}
