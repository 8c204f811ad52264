#pragma once
// Internals shared by insitu.cpp (sampling) and insitu_files.cpp (storage and reading back).
#include <cstddef>
#include <string>
#include <vector>

#include "hourglass/analysis/acceleration.hpp"
#include "hourglass/cg/accumulator.hpp"
#include "hourglass/cg/settings.hpp"

namespace hourglass {
class ArchiveWriter;
class ArchiveReader;
}  // namespace hourglass

namespace hourglass::analysis::insitu_detail {

inline constexpr const char* kFolder = "insitu";  // in the run directory
inline constexpr const char* kStateFormat = "hourglass-insitu-state-1";
inline constexpr const char* kAccelerationFormat = "hourglass-insitu-acceleration-1";

// Block b of n snapshots split into nb: [b n / nb, (b + 1) n / nb), the split of `hourglass
// analyze`; block_of gives the block holding snapshot k.
inline std::size_t block_begin(std::size_t b, std::size_t n, std::size_t nb) { return b * n / nb; }
std::size_t block_of(std::size_t k, std::size_t n, std::size_t nb);

// Everything that makes two CG samplings add up the same (for the resume check).
std::string describe(const cg::Settings& s, std::size_t blocks);

void put_state(ArchiveWriter& w, const std::string& prefix, const cg::Accumulator::State& s);
cg::Accumulator::State get_state(const ArchiveReader& r, const std::string& prefix);
void put_sums(ArchiveWriter& w, const std::string& prefix, const AxialAccelerationAccumulator::Sums& s);
AxialAccelerationAccumulator::Sums get_sums(const ArchiveReader& r, const std::string& prefix);
void put_kept(ArchiveWriter& w, const std::string& prefix, const SnapshotPairing::Kept& k);
SnapshotPairing::Kept get_kept(const ArchiveReader& r, const std::string& prefix);

// insitu/acceleration.h5 (docs/file_formats.md).
void write_acceleration_file(const std::string& path, const AxialBinning& binning, double dt, std::size_t snapshots,
                             const AxialAccelerationAccumulator& all,
                             const std::vector<AxialAccelerationAccumulator>& blocks);

}  // namespace hourglass::analysis::insitu_detail
