// Exact squared distances from a point to a segment and to a triangle (degenerate ones too),
// the measure of the reinsertion rule (§3.4).
#pragma once

#include "common/mesh.hpp"

namespace meshcast::server {

double sq_distance_to_segment(const geometry::Point& p, const geometry::Point& a, const geometry::Point& b);

// Closest point by Voronoi regions of the triangle; a triangle without area falls back to its edges.
double sq_distance_to_triangle(const geometry::Point& p, const geometry::Point& a, const geometry::Point& b,
                               const geometry::Point& c);

}  // namespace meshcast::server
