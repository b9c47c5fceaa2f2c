// Two triangles 1e-9 wide along the unit box's diagonal, from (0, 0, 0) to (1, 1, 1): a base or
// a reference with next to no area, for the tests that guard the grid's perimeter floor and the
// closest point on a sliver.
#pragma once

#include "common/mesh.hpp"

namespace meshcast::testing {

inline geometry::Mesh diagonal_slivers() {
  using geometry::Point;
  geometry::Mesh slivers;
  const auto a = slivers.add_vertex(Point(0, 0, 0)), b = slivers.add_vertex(Point(1, 1, 1)),
             c = slivers.add_vertex(Point(1, 1, 1 - 1e-9)), d = slivers.add_vertex(Point(1e-9, 0, 0));
  slivers.add_face(a, b, c);
  slivers.add_face(b, a, d);
  return slivers;
}

}  // namespace meshcast::testing
