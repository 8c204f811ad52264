#include "hourglass/io/checksum.hpp"

#include "hourglass/io/hdf5_detail.hpp"

namespace hourglass {

std::uint32_t crc32c(const void* data, std::size_t bytes) { return io_detail::crc32c(data, bytes); }

}  // namespace hourglass
