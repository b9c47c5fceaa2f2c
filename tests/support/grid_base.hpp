// A flat grid base mesh for the tests, fuzzers and benchmarks that need a valid proto::BaseMesh
// without a model file: side × side quantized vertices at height z, two triangles per cell.
#pragma once

#include <cstdint>

#include "proto/types.hpp"

namespace meshcast::testing {

// Vertex (x, y) has index y · side + x. Nothing is tagged as a feature: callers tag their own.
inline proto::BaseMesh grid_base(std::uint32_t side, std::uint32_t z = 0) {
  proto::BaseMesh b;
  const std::uint32_t step = 65535 / (side - 1);
  for (std::uint32_t y = 0; y < side; ++y)
    for (std::uint32_t x = 0; x < side; ++x) b.positions.push_back({x * step, y * step, z});
  b.feature_vertex.assign(b.positions.size(), false);
  for (std::uint32_t y = 0; y + 1 < side; ++y)
    for (std::uint32_t x = 0; x + 1 < side; ++x) {
      const std::uint32_t v = y * side + x;
      b.faces.push_back({v, v + 1, v + side});
      b.faces.push_back({v + 1, v + side + 1, v + side});
    }
  return b;
}

}  // namespace meshcast::testing
