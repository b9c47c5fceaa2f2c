#include "proto/vertex_packet.hpp"

#include "proto/byte_io.hpp"
#include "proto/datagram.hpp"
#include "proto/stream_file.hpp"
#include "proto/vertex_block.hpp"

namespace meshcast::proto {

namespace {
std::size_t body_bytes(std::size_t count, int quant_bits) { return vertex_block_bytes(count, quant_bits); }
}  // namespace

std::vector<std::uint8_t> encode_vertex_packet(const VertexPacket& p) {
  std::vector<std::uint8_t> out;
  out.reserve(kVertexPacketHeaderSize + body_bytes(p.vertices.size(), p.quant_bits));
  ByteWriter w(out);
  w.u32(p.packet_index);
  w.u32(p.chunk_index);
  w.u32(p.first_rank);
  w.u16(static_cast<std::uint16_t>(p.vertices.size()));
  w.u8(p.quant_bits);
  w.u8(0);  // reserved
  write_vertex_block(out, p.vertices, p.quant_bits);
  return out;
}

Result<VertexPacket> decode_vertex_packet(std::span<const std::uint8_t> payload) {
  ByteReader r(payload);
  VertexPacket p;
  p.packet_index = r.u32();
  p.chunk_index = r.u32();
  p.first_rank = r.u32();
  const std::size_t count = r.u16();
  p.quant_bits = r.u8();
  const std::uint8_t reserved = r.u8();
  if (r.failed()) return Error::truncated;
  if (reserved != 0) return Error::bad_reserved;
  if (p.quant_bits < kMinQuantBits || p.quant_bits > kMaxQuantBits) return Error::bad_quant_bits;
  if (count == 0) return Error::count_out_of_range;
  if (std::uint64_t{p.first_rank} + count > kMaxStreamVertices) return Error::index_out_of_range;
  const std::size_t need = kVertexPacketHeaderSize + body_bytes(count, p.quant_bits);
  if (payload.size() < need) return Error::truncated;
  if (payload.size() != need) return Error::bad_length;

  p.vertices = read_vertex_block(payload.subspan(kVertexPacketHeaderSize), count, p.quant_bits);
  return p;
}

std::size_t vertices_per_packet(std::size_t packet_size, int quant_bits) {
  const std::size_t capacity = payload_capacity(packet_size) - kVertexPacketHeaderSize;
  std::size_t n = std::min<std::size_t>(capacity * 8 / (3 * quant_bits + 1), 0xFFFF);
  while (n > 0 && body_bytes(n, quant_bits) > capacity) --n;
  return n;
}

}  // namespace meshcast::proto
