#pragma once
// The checksum of every numeric dataset in our HDF5 files (attribute "crc32c", docs/file_formats.md),
// for readers outside io/ (the Python layer verifies snapshots with it).
#include <cstddef>
#include <cstdint>

namespace hourglass {

// CRC-32C (Castagnoli, reflected polynomial 0x82F63B78, as in iSCSI and ext4) of raw bytes.
std::uint32_t crc32c(const void* data, std::size_t bytes);

}  // namespace hourglass
