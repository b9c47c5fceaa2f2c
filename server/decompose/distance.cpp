#include "server/decompose/distance.hpp"

#include <algorithm>

namespace meshcast::server {

using geometry::Point;

double sq_distance_to_segment(const Point& p, const Point& a, const Point& b) {
  const Point ab = b - a;
  const double len2 = ab.sqrnorm();
  double t = len2 > 0 ? OpenMesh::dot(p - a, ab) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  return (a + ab * t - p).sqrnorm();
}

double sq_distance_to_triangle(const Point& p, const Point& a, const Point& b, const Point& c) {
  const Point ab = b - a, ac = c - a, ap = p - a;
  const double d1 = OpenMesh::dot(ab, ap), d2 = OpenMesh::dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return ap.sqrnorm();
  const Point bp = p - b;
  const double d3 = OpenMesh::dot(ab, bp), d4 = OpenMesh::dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return bp.sqrnorm();
  const Point cp = p - c;
  const double d5 = OpenMesh::dot(ab, cp), d6 = OpenMesh::dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return cp.sqrnorm();
  const double vc = d1 * d4 - d3 * d2;
  const double vb = d5 * d2 - d1 * d6;
  const double va = d3 * d6 - d5 * d4;
  const double sum = va + vb + vc;
  // Outside an edge (or no area): the closest point lies on the boundary, so the nearest edge
  // is exact; only a point above the interior needs the projection.
  if (!(va > 0 && vb > 0 && vc > 0 && sum > 0))
    return std::min(
        {sq_distance_to_segment(p, a, b), sq_distance_to_segment(p, b, c), sq_distance_to_segment(p, a, c)});
  const double v = vb / sum, w = vc / sum;
  return (a + ab * v + ac * w - p).sqrnorm();
}

}  // namespace meshcast::server
