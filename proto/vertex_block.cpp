#include "proto/vertex_block.hpp"

#include <algorithm>

#include "proto/bit_packer.hpp"

namespace meshcast::proto {

std::size_t vertex_block_bytes(std::uint64_t count, int quant_bits) {
  return packed_bytes(count, 1) + packed_bytes(count * 3, quant_bits);
}

void write_vertex_block(std::vector<std::uint8_t>& out, std::span<const StreamVertex> vertices, int quant_bits) {
  {
    BitWriter flags(out);
    for (const auto& v : vertices) flags.put(v.feature, 1);
  }
  BitWriter positions(out);
  for (const auto& v : vertices) {
    positions.put(v.position.x, quant_bits);
    positions.put(v.position.y, quant_bits);
    positions.put(v.position.z, quant_bits);
  }
}

std::vector<StreamVertex> read_vertex_block(std::span<const std::uint8_t> bytes, std::size_t count, int quant_bits) {
  const std::size_t flag_bytes = packed_bytes(count, 1);
  BitReader flags(bytes.first(std::min(flag_bytes, bytes.size())));
  BitReader positions(bytes.subspan(std::min(flag_bytes, bytes.size())));
  std::vector<StreamVertex> vertices(count);
  for (auto& v : vertices) v.feature = flags.get(1) != 0;
  for (auto& v : vertices) {
    v.position.x = positions.get(quant_bits);
    v.position.y = positions.get(quant_bits);
    v.position.z = positions.get(quant_bits);
  }
  return vertices;
}

}  // namespace meshcast::proto
