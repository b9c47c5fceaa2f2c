// Decomposition (§3.4): quantize, tag features, decimate to a base mesh under the paper's two
// rules, and lay the removed vertices out as the broadcast's vertex stream.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/mesh.hpp"
#include "proto/types.hpp"
#include "server/decompose/features.hpp"

namespace meshcast::server {

// The fewest faces a base mesh is decimated to, a tetrahedron's: --base-faces' least value in
// meshcast-prep, meshcast-server and meshcast-sim.
constexpr std::size_t kFewestBaseFaces = 4;

struct DecomposeOptions {
  std::size_t base_faces = 1000;
  double feature_angle_deg = kDefaultFeatureAngleDeg;
  int quant_bits = proto::kDefaultQuantBits;
  std::size_t chunk_size = 0;          // 0: m = base vertex count (the paper)
  std::string model_name;
  proto::FlipParams flip{};
  // Input vertices to keep in the base mesh, by their quantized positions (in the stream's box,
  // which depends on the input only): decompose_checked names them (checked_decomposition.hpp).
  std::vector<proto::QuantizedPoint> keep;
  // Once *stop is true, decompose throws DecomposeStopped at its next check (every few
  // thousand collapses): a daemon asked to exit does not wait for a long decimation.
  const std::atomic<bool>* stop = nullptr;
};

struct DecomposeStopped : std::runtime_error {
  DecomposeStopped() : std::runtime_error("stopped before the decomposition was done") {}
};

struct DecomposeSummary {
  std::size_t input_vertices = 0, input_faces = 0, base_vertices = 0, base_faces = 0, stream_vertices = 0,
              feature_edges = 0, locked_vertices = 0, kept_vertices = 0;
  bool stopped_early = false;
  double seconds = 0;
  // Set by decompose_checked: the decompositions it ran, and the chosen one's lossless rebuild.
  int decompositions = 1;
  std::optional<double> lossless_hausdorff, lossless_rms;  // relative to the diagonal
};

struct Decomposition {
  proto::Stream stream;
  DecomposeSummary summary;
};

// What happened inside, for tests that check the rules independently of the modules.
struct DecomposeTrace {
  geometry::Mesh snapped;      // the quantized input with its feature tags and locks, before decimation
  std::vector<std::array<std::uint32_t, 2>> removals;  // {removed, kept} input vertex indices, removal order
  std::vector<std::uint32_t> base_to_input;             // base vertex i was input vertex base_to_input[i]
  FeatureStats features;
};

// Throws std::invalid_argument for options out of range (quant_bits, an empty input).
// Deterministic: the same input and options give the same Stream.
Decomposition decompose(const geometry::Mesh& input, const DecomposeOptions& options);
Decomposition decompose(const geometry::Mesh& input, const DecomposeOptions& options, DecomposeTrace* trace);

}  // namespace meshcast::server
