// The paper's local refinement (§5): an optional sphere or box; the rebuild engine
// discards stream vertices outside it, so only that region is refined.
#pragma once

#include "common/mesh.hpp"

namespace meshcast::client {

struct RegionOfInterest {
  enum class Shape { sphere, box };
  Shape shape = Shape::sphere;
  geometry::Point center{0, 0, 0};  // sphere
  double radius = 0;
  geometry::Point min{0, 0, 0};     // box, inclusive
  geometry::Point max{0, 0, 0};

  static RegionOfInterest sphere(const geometry::Point& center, double radius);
  static RegionOfInterest box(const geometry::Point& min, const geometry::Point& max);
  // Closed region; a NaN point is never inside.
  bool contains(const geometry::Point& p) const;
};

}  // namespace meshcast::client
