// What a simulated lossless rebuild of a stream found: the client rebuilds and measures
// (client/lossless_check.hpp), the server acts on it (server/decompose/checked_decomposition.hpp).
#pragma once

#include <vector>

#include "common/surface_distance.hpp"
#include "proto/types.hpp"

namespace meshcast::geometry {

struct LosslessVerdict {
  SurfaceDistance distance;                 // the rebuilt mesh against the input
  std::vector<proto::QuantizedPoint> keep;  // input vertices around the errors, for the base mesh
  bool stopped = false;                     // asked to stop before it was done: the rest is empty
};

}  // namespace meshcast::geometry
