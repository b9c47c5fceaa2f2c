// A small synthetic proto::Stream for the server tests: a tetrahedron base mesh and
// n seeded random stream vertices (no mesh library, no files).
#pragma once

#include <random>

#include "proto/types.hpp"

namespace meshcast::server::testing {

inline proto::Stream synthetic_stream(std::size_t n, std::uint32_t chunk_size, std::uint32_t seed = 7,
                                      const std::string& name = "synthetic") {
  proto::Stream s;
  s.model_name = name;
  s.box = {{-1, -1, -1}, {1, 1, 1}};
  s.quant_bits = 16;
  s.chunk_size = chunk_size;
  const std::uint32_t top = (1u << 16) - 1;
  s.base.positions = {{0, 0, 0}, {top, 0, 0}, {0, top, 0}, {0, 0, top}};
  s.base.faces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  s.base.feature_edges = {{0, 1}};
  s.base.feature_vertex = {true, true, false, false};
  std::mt19937 rng(seed);
  std::uniform_int_distribution<std::uint32_t> coord(0, top);
  for (std::size_t i = 0; i < n; ++i) s.vertices.push_back({{coord(rng), coord(rng), coord(rng)}, i % 5 == 0});
  return s;
}

}  // namespace meshcast::server::testing
