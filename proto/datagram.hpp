// Every datagram: a 24-byte header, the payload, a CRC32C over both, and (signed flag)
// a 64-byte signature trailer. frame() builds one; unframe() checks it; proto never signs.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "proto/result.hpp"

namespace meshcast::proto {

constexpr std::uint32_t kMagic = 0x5453434D;  // "MCST" on the wire (little-endian)
constexpr std::uint8_t kVersion = 1;
constexpr std::size_t kHeaderSize = 24;
constexpr std::size_t kTrailerSize = 4;       // the CRC32C
constexpr std::size_t kSignatureSize = 64;    // Ed25519, after the CRC when flags::signed_packet is set
constexpr std::size_t kMinPacketSize = 512;
constexpr std::size_t kMaxPacketSize = 65000;
constexpr std::size_t kDefaultPacketSize = 1200;

enum class PacketType : std::uint8_t { announce = 1, base = 2, vertices = 3 };

namespace flags {
constexpr std::uint16_t signed_packet = 1u << 0;  // a kSignatureSize trailer follows the CRC
constexpr std::uint16_t known = signed_packet;    // flags this decoder accepts
}  // namespace flags

struct Header {
  PacketType type = PacketType::announce;
  std::uint16_t flags = 0;
  std::uint64_t session_id = 0;
  std::uint32_t sequence = 0;  // position of this datagram in the cycle
};

// A session id as the logs, status files and metrics show it: 16 hex digits.
std::string session_hex(std::uint64_t session_id);

struct Frame {
  Header header;
  std::span<const std::uint8_t> payload;
  std::span<const std::uint8_t> signed_bytes;  // what the signature covers: all before it (empty if unsigned)
  std::span<const std::uint8_t> signature;     // kSignatureSize bytes, or empty if unsigned
  bool is_signed() const { return !signature.empty(); }
};

// header + payload + CRC, and kSignatureSize zero bytes for the signer to fill when
// header.flags has signed_packet; the whole must not exceed kMaxPacketSize.
std::vector<std::uint8_t> frame(const Header& header, std::span<const std::uint8_t> payload);
Result<Frame> unframe(std::span<const std::uint8_t> datagram);

// The payload bytes a datagram of `packet_size` bytes can carry (unsigned: a signed
// datagram of at most packet_size bytes carries payload_capacity(packet_size - kSignatureSize)).
constexpr std::size_t payload_capacity(std::size_t packet_size) { return packet_size - kHeaderSize - kTrailerSize; }

}  // namespace meshcast::proto
