// Small synthetic streams for the protocol tests (no mesh library needed).
#pragma once

#include <random>

#include "proto/types.hpp"

namespace meshcast::proto::testing {

// A tetrahedron base mesh and `n` random stream vertices with every 7th a feature vertex.
inline Stream make_stream(std::size_t n, int bits = kDefaultQuantBits, std::uint32_t chunk_size = 4) {
  Stream s;
  s.model_name = "tetra";
  s.box = {{-1, -2, -3}, {1, 2, 3}};
  s.quant_bits = static_cast<std::uint8_t>(bits);
  s.chunk_size = chunk_size;
  const std::uint32_t top = (1u << bits) - 1;
  s.base.positions = {{0, 0, 0}, {top, 0, 0}, {0, top, 0}, {0, 0, top}};
  s.base.faces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  s.base.feature_edges = {{0, 1}, {1, 2}};
  s.base.feature_vertex = {true, true, true, false};
  std::mt19937 rng(42);
  std::uniform_int_distribution<std::uint32_t> coord(0, top);
  for (std::size_t i = 0; i < n; ++i) s.vertices.push_back({{coord(rng), coord(rng), coord(rng)}, i % 7 == 0});
  return s;
}

}  // namespace meshcast::proto::testing
