// The broadcast's data model in protocol terms: quantized points, the base mesh,
// the ordered vertex stream, and the flip-criterion parameters every client shares.
#pragma once

#include <array>
#include <compare>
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
  auto operator<=>(const QuantizedPoint&) const = default;  // x, then y, then z: for sorted lists
};

// Thresholds of the combined flip criterion (§3.3.2). The server announces them
// so that every client rebuilds the same normal form. Defaults were measured by lossless
// rebuilds of fandisk, elephant and bunny00 (common/flip_criterion, bench/rebuild).
struct FlipParams {
  // Flip at once if the smaller/larger area ratio is below this: removes slivers beside big
  // triangles. 0.05 beat 0.02 and 0.1 (0.1 doubled bunny00's RMS by flipping good pairs).
  float area_ratio = 0.05f;
  // Flip at once if the crease angle (degrees) exceeds this and the flip lowers it: the
  // crease-driven flips that put edges along ridges, essential as the prototype found.
  // Lossless elephant: 45° gave Hausdorff 1.43% / RMS 0.068%, 30° 1.49% / 0.049%, 25°
  // 0.86% / 0.024%; fandisk RMS 0.0049% at 45°, 0.00054% at 25-30°; 20° is no better.
  // Where both diagonals are past it, a flip must also lower the crease plus 0.35 × the normal
  // variation (common/flip_criterion.cpp says why), and no sliver flip may deepen a crease.
  float crease_deg = 25.0f;
  // Flip at once if the normal variation (sum of creases to the 4 outer triangles, degrees)
  // exceeds this: removes ripples. 60° fights the crease rule on curved parts (elephant RMS
  // +15% against 90°). At 90°, fandisk Loop³ and Loop⁴ (creases rounded by subdivision) broke
  // in some insertion orders: packets of 150 or 175 vertices left a fan of slivers across a
  // rounded edge (Hausdorff 3.7% and 5.3%; 100° and 110° as well, by the points they reject).
  // At 120°, Loop⁴ in packets of 125, 150, 175 and 188 gives 0.004%, Loop³ rejects at most 1
  // point at each of ten sizes from 120 to 230 (the broken runs reject 17-25), and lossless
  // fandisk, bunny00 and elephant give Hausdorff 0.027% / 0.028% / 0.94% and RMS 0.00041% /
  // 0.00030% / 0.023% (at 90°: 0.031 / 0.030 / 0.58%, 0.00047 / 0.00035 / 0.021%). Elephant's
  // Hausdorff is the price.
  float normal_variation_deg = 120.0f;
  // Min-angle flips only where the crease is below this both before and after the flip, so
  // they never cross a crease (the prototype's main error). With the crease rule above
  // deciding every configuration past 25°, a stricter gate (10°) only left skinny triangles
  // on gently curved parts: fandisk RMS 8× and elephant RMS +20% worse. So the gate sits at
  // the crease threshold: every flat-enough configuration is the min-angle rule's.
  float min_angle_max_crease_deg = 25.0f;
  // Flips per insertion: guarantees termination; lossless rebuilds reach 64 on < 0.01% of insertions.
  std::uint32_t flip_budget = 64;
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
