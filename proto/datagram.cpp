#include "proto/datagram.hpp"

#include <cassert>
#include <cstdio>

#include "proto/byte_io.hpp"
#include "proto/crc32c.hpp"

namespace meshcast::proto {

std::string session_hex(std::uint64_t session_id) {
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(session_id));
  return text;
}

std::vector<std::uint8_t> frame(const Header& header, std::span<const std::uint8_t> payload) {
  const std::size_t signature = (header.flags & flags::signed_packet) ? kSignatureSize : 0;
  assert(payload.size() + kHeaderSize + kTrailerSize + signature <= kMaxPacketSize);
  std::vector<std::uint8_t> out;
  out.reserve(kHeaderSize + payload.size() + kTrailerSize + signature);
  ByteWriter w(out);
  w.u32(kMagic);
  w.u8(kVersion);
  w.u8(static_cast<std::uint8_t>(header.type));
  w.u16(header.flags);
  w.u64(header.session_id);
  w.u32(header.sequence);
  w.u16(static_cast<std::uint16_t>(payload.size()));
  w.u16(0);  // reserved
  w.bytes(payload);
  w.u32(crc32c(out));
  out.resize(out.size() + signature, 0);  // the signer (common/signing) fills it
  return out;
}

Result<Frame> unframe(std::span<const std::uint8_t> datagram) {
  if (datagram.size() < kHeaderSize + kTrailerSize) return Error::truncated;
  ByteReader r(datagram);
  if (r.u32() != kMagic) return Error::bad_magic;
  if (r.u8() != kVersion) return Error::bad_version;
  const std::uint8_t type = r.u8();
  Frame f;
  f.header.flags = r.u16();
  f.header.session_id = r.u64();
  f.header.sequence = r.u32();
  const std::size_t length = r.u16();
  const std::uint16_t reserved = r.u16();
  // The signed flag is read before the length check: it says where the CRC ends the frame.
  const std::size_t signature = (f.header.flags & flags::signed_packet) ? kSignatureSize : 0;
  if (kHeaderSize + length + kTrailerSize + signature != datagram.size()) return Error::bad_length;
  const auto covered = datagram.first(kHeaderSize + length);
  ByteReader trailer(datagram.subspan(kHeaderSize + length, kTrailerSize));
  if (trailer.u32() != crc32c(covered)) return Error::bad_crc;
  if (type < 1 || type > 3) return Error::bad_type;
  if (reserved != 0 || (f.header.flags & ~flags::known) != 0) return Error::bad_reserved;
  f.header.type = static_cast<PacketType>(type);
  f.payload = datagram.subspan(kHeaderSize, length);
  if (signature) {
    f.signed_bytes = datagram.first(kHeaderSize + length + kTrailerSize);
    f.signature = datagram.subspan(kHeaderSize + length + kTrailerSize);
  }
  return f;
}

}  // namespace meshcast::proto
