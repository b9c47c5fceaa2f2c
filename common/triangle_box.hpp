// Exact triangle / axis-aligned box overlap by the separating axis theorem
// (the 13 axes of Akenine-Möller's test); touching counts as overlapping.
#pragma once

#include "common/mesh.hpp"

namespace meshcast::geometry {

// True if triangle (a, b, c) and the box center ± half intersect. Degenerate triangles
// (segments, points) are handled: the axes that remain are still a complete set for them;
// the plane axis is skipped for slivers whose normal is rounding noise (conservative).
bool triangle_box_overlap(const Point& center, const Point& half, const Point& a, const Point& b, const Point& c);

// The same test for one triangle against many boxes of one size (a voxel grid's cells):
// the triangle's projections on the 13 axes are computed once, each box costs a few products.
class TriangleBoxTester {
 public:
  TriangleBoxTester(const Point& half, const Point& a, const Point& b, const Point& c);
  bool overlaps(const Point& center) const;
  // For a box already known to meet the triangle's bounding box (a voxel in its cell range):
  // the three box-normal axes cannot separate it, so only the plane and edge axes are tested.
  bool overlaps_within_bounds(const Point& center) const;

 private:
  int axes_ = 0;
  Point axis_[13];
  double lo_[13], hi_[13], radius_[13];
};

}  // namespace meshcast::geometry
