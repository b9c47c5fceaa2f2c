#include "proto/quantizer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace meshcast::proto {

Quantizer::Quantizer(const Box& box, int bits)
    : box_(box), max_level_(static_cast<std::uint32_t>((std::uint64_t{1} << bits) - 1)) {
  for (int a = 0; a < 3; ++a) step_[a] = (box.max[a] - box.min[a]) / max_level_;
}

QuantizedPoint Quantizer::quantize(const std::array<double, 3>& p) const {
  std::uint32_t q[3];
  for (int a = 0; a < 3; ++a) {
    const double t = step_[a] > 0 ? (p[a] - box_.min[a]) / step_[a] : 0.0;
    // NaN compares false both ways and lands on 0; out-of-box values clamp.
    const double clamped = std::clamp(std::isnan(t) ? 0.0 : t, 0.0, static_cast<double>(max_level_));
    q[a] = static_cast<std::uint32_t>(std::lround(clamped));
  }
  return {q[0], q[1], q[2]};
}

std::array<double, 3> Quantizer::dequantize(const QuantizedPoint& q) const {
  const std::uint32_t c[3] = {std::min(q.x, max_level_), std::min(q.y, max_level_), std::min(q.z, max_level_)};
  std::array<double, 3> p;
  for (int a = 0; a < 3; ++a) p[a] = box_.min[a] + c[a] * step_[a];
  return p;
}

Box bounding_box(const std::vector<std::array<double, 3>>& points) {
  Box box;
  if (points.empty()) {
    box.max = {1, 1, 1};
    return box;
  }
  box.min = box.max = points.front();
  for (const auto& p : points)
    for (int a = 0; a < 3; ++a) {
      box.min[a] = std::min(box.min[a], p[a]);
      box.max[a] = std::max(box.max[a], p[a]);
    }
  // Pad by a small fraction of the diagonal so no axis is flat and boundary points stay inside.
  double diag = 0;
  for (int a = 0; a < 3; ++a) diag = std::max(diag, box.max[a] - box.min[a]);
  const double pad = diag > 0 ? diag * 1e-3 : 1.0;
  for (int a = 0; a < 3; ++a) {
    box.min[a] -= pad;
    box.max[a] += pad;
  }
  return box;
}

}  // namespace meshcast::proto
