// CRC-32 (IEEE 802.3, the polynomial zlib and MCAP use), incremental:
// Crc32(Crc32(0, a), b) == Crc32(0, a + b).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace flotilla::monitor {

uint32_t Crc32(uint32_t crc, const void* data, size_t n);
inline uint32_t Crc32(uint32_t crc, std::string_view s) { return Crc32(crc, s.data(), s.size()); }

}  // namespace flotilla::monitor
