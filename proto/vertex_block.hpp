// A run of stream vertices as VERTICES packets and .mcs files store it:
// a feature bitmap, then x, y, z of each vertex bit-packed at the quantization width.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "proto/types.hpp"

namespace meshcast::proto {

std::size_t vertex_block_bytes(std::uint64_t count, int quant_bits);
void write_vertex_block(std::vector<std::uint8_t>& out, std::span<const StreamVertex> vertices, int quant_bits);
// `bytes` must hold exactly vertex_block_bytes(count, quant_bits): the caller checks, then allocates.
std::vector<StreamVertex> read_vertex_block(std::span<const std::uint8_t> bytes, std::size_t count, int quant_bits);

}  // namespace meshcast::proto
