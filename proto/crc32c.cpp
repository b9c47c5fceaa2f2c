#include "proto/crc32c.hpp"

#include <isa-l/crc.h>

#include <limits>

namespace meshcast::proto {

std::uint32_t crc32c(std::span<const std::uint8_t> bytes) {
  // ISA-L takes an int length and a non-const pointer; feed large inputs in pieces.
  std::uint32_t crc = 0xFFFFFFFFu;
  auto* data = const_cast<unsigned char*>(bytes.data());
  std::size_t left = bytes.size();
  constexpr std::size_t kPiece = std::size_t{1} << 30;
  while (left > 0) {
    const std::size_t n = left < kPiece ? left : kPiece;
    crc = crc32_iscsi(data, static_cast<int>(n), crc);
    data += n;
    left -= n;
  }
  return crc ^ 0xFFFFFFFFu;
}

}  // namespace meshcast::proto
