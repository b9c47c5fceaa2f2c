// VERTICES: `count` stream vertices of one chunk, starting at transmission rank
// `first_rank`, with a feature bitmap and positions packed at the quantization width.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "proto/result.hpp"
#include "proto/types.hpp"

namespace meshcast::proto {

struct VertexPacket {
  std::uint32_t packet_index = 0;  // unique within the session, 0 .. vertex_packets-1
  std::uint32_t chunk_index = 0;
  std::uint32_t first_rank = 0;
  std::uint8_t quant_bits = kDefaultQuantBits;
  std::vector<StreamVertex> vertices;
  bool operator==(const VertexPacket&) const = default;
};

constexpr std::size_t kVertexPacketHeaderSize = 16;

std::vector<std::uint8_t> encode_vertex_packet(const VertexPacket& packet);
Result<VertexPacket> decode_vertex_packet(std::span<const std::uint8_t> payload);

// How many vertices fit a datagram of `packet_size` at `quant_bits`.
std::size_t vertices_per_packet(std::size_t packet_size, int quant_bits);

}  // namespace meshcast::proto
