#include "proto/stream_file.hpp"

#include <cstring>

#include "proto/base_blob.hpp"
#include "proto/byte_io.hpp"
#include "proto/crc32c.hpp"
#include "proto/fields.hpp"
#include "proto/vertex_block.hpp"

namespace meshcast::proto {

namespace {
constexpr char kFileMagic[8] = {'M', 'E', 'S', 'H', 'C', 'A', 'S', 'T'};
constexpr std::size_t kPreambleSize = 8 + 4 + 4 + 8;  // magic, version, reserved, body size
constexpr std::uint64_t kMaxBodySize = std::uint64_t{1} << 34;
}  // namespace

std::vector<std::uint8_t> encode_stream_file(const Stream& s) {
  std::vector<std::uint8_t> body;
  ByteWriter b(body);
  write_name(b, s.model_name);
  write_box(b, s.box);
  b.u8(s.quant_bits);
  write_flip(b, s.flip);
  b.u32(s.chunk_size);
  const auto blob = encode_base_blob(s.base, s.quant_bits);
  b.u32(static_cast<std::uint32_t>(blob.size()));
  b.bytes(blob);
  b.u32(static_cast<std::uint32_t>(s.vertices.size()));
  write_vertex_block(body, s.vertices, s.quant_bits);

  std::vector<std::uint8_t> out;
  out.reserve(kPreambleSize + body.size() + 4);
  ByteWriter w(out);
  for (char c : kFileMagic) w.u8(static_cast<std::uint8_t>(c));
  w.u32(kStreamFileVersion);
  w.u32(0);
  w.u64(body.size());
  w.bytes(body);
  w.u32(crc32c(out));
  return out;
}

Result<Stream> decode_stream_file(std::span<const std::uint8_t> bytes) {
  if (bytes.size() < kPreambleSize + 4) return Error::truncated;
  if (std::memcmp(bytes.data(), kFileMagic, sizeof kFileMagic) != 0) return Error::bad_magic;
  ByteReader r(bytes.subspan(sizeof kFileMagic));
  if (r.u32() != kStreamFileVersion) return Error::bad_version;
  if (r.u32() != 0) return Error::bad_reserved;
  const std::uint64_t body_size = r.u64();
  if (body_size > kMaxBodySize) return Error::too_large;
  if (kPreambleSize + body_size + 4 > bytes.size()) return Error::truncated;
  if (kPreambleSize + body_size + 4 != bytes.size()) return Error::bad_length;
  const auto covered = bytes.first(kPreambleSize + body_size);
  ByteReader trailer(bytes.subspan(covered.size()));
  if (trailer.u32() != crc32c(covered)) return Error::bad_crc;

  ByteReader b(bytes.subspan(kPreambleSize, body_size));
  Stream s;
  if (auto e = read_name(b, s.model_name); e != Error::none) return e;
  if (auto e = read_box(b, s.box); e != Error::none) return e;
  if (auto e = read_quant_bits(b, s.quant_bits); e != Error::none) return e;
  if (auto e = read_flip(b, s.flip); e != Error::none) return e;
  s.chunk_size = b.u32();
  const std::uint32_t blob_size = b.u32();
  auto blob = b.bytes(blob_size);
  if (b.failed()) return Error::truncated;
  auto base = decode_base_blob(blob, s.quant_bits);
  if (!base) return base.error();
  s.base = std::move(base).value();
  const std::uint32_t n = b.u32();
  if (b.failed()) return Error::truncated;
  if (n > kMaxStreamVertices) return Error::too_large;
  if (n > 0 && s.chunk_size == 0) return Error::count_out_of_range;
  const std::size_t block_bytes = vertex_block_bytes(n, s.quant_bits);
  if (b.remaining() < block_bytes) return Error::truncated;
  if (b.remaining() != block_bytes) return Error::bad_length;
  s.vertices = read_vertex_block(b.bytes(block_bytes), n, s.quant_bits);
  return s;
}

}  // namespace meshcast::proto
