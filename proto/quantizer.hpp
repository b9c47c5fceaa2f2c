// Maps positions to B-bit integers per axis over a box and back.
// Out-of-box positions clamp to the box; the box is what the server announces.
#pragma once

#include <array>

#include "proto/types.hpp"

namespace meshcast::proto {

class Quantizer {
 public:
  Quantizer(const Box& box, int bits);

  QuantizedPoint quantize(const std::array<double, 3>& p) const;
  std::array<double, 3> dequantize(const QuantizedPoint& q) const;
  std::uint32_t max_level() const { return max_level_; }
  // Largest distance between a point and its dequantized image, per axis.
  std::array<double, 3> step() const { return step_; }

 private:
  Box box_;
  std::uint32_t max_level_;
  std::array<double, 3> step_;
};

// A box that holds every point, padded so no axis is degenerate.
Box bounding_box(const std::vector<std::array<double, 3>>& points);

}  // namespace meshcast::proto
