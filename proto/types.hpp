// The broadcast's data model in protocol terms: quantized points, the base mesh,
// the ordered vertex stream, and the flip-criterion parameters every client shares.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace meshcast::proto {

constexpr int kMinQuantBits = 8;
constexpr int kMaxQuantBits = 24;
constexpr int kDefaultQuantBits = 16;
constexpr std::size_t kMaxModelName = 64;

// Axis-aligned box over which positions are quantized.
struct Box {
  std::array<double, 3> min{0, 0, 0};
  std::array<double, 3> max{0, 0, 0};
  bool operator==(const Box&) const = default;
};

// A position as B-bit integers per axis over the announced box.
struct QuantizedPoint {
  std::uint32_t x = 0, y = 0, z = 0;
  bool operator==(const QuantizedPoint&) const = default;
};

// Thresholds of the combined flip criterion (§3.3.2). The server announces them
// so that every client rebuilds the same normal form. Defaults: common/flip_criterion.
struct FlipParams {
  float area_ratio = 0.05f;          // flip at once if the smaller/larger area ratio is below this
  float crease_deg = 45.0f;          // flip at once if the crease angle exceeds this (degrees)
  float normal_variation_deg = 60.0f;  // flip at once if the normal variation exceeds this (degrees)
  float min_angle_max_crease_deg = 10.0f;  // min-angle flips only where both creases are below this
  std::uint32_t flip_budget = 64;    // flips per insertion, guarantees termination
  bool operator==(const FlipParams&) const = default;
};

using Face = std::array<std::uint32_t, 3>;
using Edge = std::array<std::uint32_t, 2>;

// The coarse mesh sent first and often (§4): positions, faces, feature tags.
struct BaseMesh {
  std::vector<QuantizedPoint> positions;
  std::vector<Face> faces;
  std::vector<Edge> feature_edges;      // vertex index pairs
  std::vector<bool> feature_vertex;     // one flag per position
  bool operator==(const BaseMesh&) const = default;
};

// One removed vertex, in transmission order (reverse removal order).
struct StreamVertex {
  QuantizedPoint position;
  bool feature = false;
  bool operator==(const StreamVertex&) const = default;
};

// Everything the server broadcasts about one model: the content of a .mcs file.
struct Stream {
  std::string model_name;
  Box box;
  std::uint8_t quant_bits = kDefaultQuantBits;
  FlipParams flip;
  std::uint32_t chunk_size = 0;         // m: vertices per chunk
  BaseMesh base;
  std::vector<StreamVertex> vertices;   // transmission order
  bool operator==(const Stream&) const = default;
};

}  // namespace meshcast::proto
