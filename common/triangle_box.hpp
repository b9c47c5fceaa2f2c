// Exact triangle / axis-aligned box overlap by the separating axis theorem
// (the 13 axes of Akenine-Möller's test); touching counts as overlapping.
#pragma once

#include "common/mesh.hpp"

namespace meshcast::geometry {

// True if triangle (a, b, c) and the box center ± half intersect. Degenerate triangles
// (segments, points) are handled: the axes that remain are still a complete set for them;
// the plane axis is skipped for slivers whose normal is rounding noise (conservative).
bool triangle_box_overlap(const Point& center, const Point& half, const Point& a, const Point& b, const Point& c);

}  // namespace meshcast::geometry
