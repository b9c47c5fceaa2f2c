// Every datagram: a 24-byte header, the payload, and a CRC32C trailer over both.
// frame() builds one; unframe() checks magic, version, type, length and CRC first.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "proto/result.hpp"

namespace meshcast::proto {

constexpr std::uint32_t kMagic = 0x5453434D;  // "MCST" on the wire (little-endian)
constexpr std::uint8_t kVersion = 1;
constexpr std::size_t kHeaderSize = 24;
constexpr std::size_t kTrailerSize = 4;
constexpr std::size_t kMinPacketSize = 512;
constexpr std::size_t kMaxPacketSize = 65000;
constexpr std::size_t kDefaultPacketSize = 1200;

enum class PacketType : std::uint8_t { announce = 1, base = 2, vertices = 3 };

namespace flags {
constexpr std::uint16_t signed_packet = 1u << 0;  // reserved for signatures (a later version)
constexpr std::uint16_t known = 0;                // flags v1 decoders accept
}  // namespace flags

struct Header {
  PacketType type = PacketType::announce;
  std::uint16_t flags = 0;
  std::uint64_t session_id = 0;
  std::uint32_t sequence = 0;  // position of this datagram in the cycle
};

struct Frame {
  Header header;
  std::span<const std::uint8_t> payload;
};

// header + payload + CRC; payload.size() + 28 must not exceed kMaxPacketSize.
std::vector<std::uint8_t> frame(const Header& header, std::span<const std::uint8_t> payload);
Result<Frame> unframe(std::span<const std::uint8_t> datagram);

// The payload bytes a datagram of `packet_size` bytes can carry.
constexpr std::size_t payload_capacity(std::size_t packet_size) { return packet_size - kHeaderSize - kTrailerSize; }

}  // namespace meshcast::proto
