// Exact closest points and squared distances from a point to a triangle and to a segment.
// Degenerate triangles (collinear or coincident corners, or thinner than 1e-8 of their sides) are
// measured as their edges, so no NaN escapes.
#pragma once

#include <array>

#include "common/mesh.hpp"

namespace meshcast::geometry {

// Closest point on triangle (a, b, c) with its barycentric coordinates (weights of a, b, c).
// A weight of exactly 0 means the closest point lies on the opposite edge (or a corner).
struct TriangleClosest {
  Point point;
  double squared_distance = 0;
  std::array<double, 3> barycentric{1, 0, 0};
};

// Closest point on segment (a, b): point = a + t (b - a), t in [0, 1].
struct SegmentClosest {
  Point point;
  double squared_distance = 0;
  double t = 0;
};

TriangleClosest closest_point_on_triangle(const Point& p, const Point& a, const Point& b, const Point& c);
SegmentClosest closest_point_on_segment(const Point& p, const Point& a, const Point& b);

}  // namespace meshcast::geometry
