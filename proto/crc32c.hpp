// CRC32C (Castagnoli) through ISA-L's crc32_iscsi, in the standard convention
// (init and final xor 0xFFFFFFFF; "123456789" -> 0xE3069283).
#pragma once

#include <cstdint>
#include <span>

namespace meshcast::proto {

std::uint32_t crc32c(std::span<const std::uint8_t> bytes);

}  // namespace meshcast::proto
