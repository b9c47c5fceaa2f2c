// The base-mesh blob that BASE fragments carry and .mcs files embed:
// counts, bit-packed positions, bit-packed faces and feature edges, feature-vertex bitmap.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "proto/result.hpp"
#include "proto/types.hpp"

namespace meshcast::proto {

constexpr std::uint32_t kMaxBaseVertices = 1u << 20;
constexpr std::uint32_t kMaxBaseFaces = 1u << 21;

std::vector<std::uint8_t> encode_base_blob(const BaseMesh& base, int quant_bits);
Result<BaseMesh> decode_base_blob(std::span<const std::uint8_t> blob, int quant_bits);

}  // namespace meshcast::proto
