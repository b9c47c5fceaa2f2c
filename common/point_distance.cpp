#include "common/point_distance.hpp"

#include <algorithm>

namespace meshcast::geometry {

SegmentClosest closest_point_on_segment(const Point& p, const Point& a, const Point& b) {
  const Point ab = b - a;
  const double len2 = ab.sqrnorm();
  double t = 0;
  // A zero-length segment is its end point; the guard also keeps 0/0 out.
  if (len2 > 0) t = std::clamp(((p - a) | ab) / len2, 0.0, 1.0);
  SegmentClosest out;
  out.t = t;
  out.point = t == 1.0 ? b : a + ab * t;
  out.squared_distance = (p - out.point).sqrnorm();
  return out;
}

namespace {

TriangleClosest corner(const Point& p, const Point& q, int i) {
  TriangleClosest out;
  out.point = q;
  out.squared_distance = (p - q).sqrnorm();
  out.barycentric = {0, 0, 0};
  out.barycentric[i] = 1;
  return out;
}

// Closest point on edge (i, j) with parameter t from corner i toward corner j.
TriangleClosest on_edge(const Point& p, const Point& from, const Point& to, int i, int j, double t) {
  TriangleClosest out;
  out.point = from + (to - from) * t;
  out.squared_distance = (p - out.point).sqrnorm();
  out.barycentric = {0, 0, 0};
  out.barycentric[i] = 1 - t;
  out.barycentric[j] = t;
  return out;
}

// Degenerate triangle: it is the union of its edges.
TriangleClosest degenerate(const Point& p, const Point& a, const Point& b, const Point& c) {
  const Point* corners[3] = {&a, &b, &c};
  TriangleClosest best;
  best.squared_distance = -1;
  for (int i = 0; i < 3; ++i) {
    const int j = (i + 1) % 3;
    const auto s = closest_point_on_segment(p, *corners[i], *corners[j]);
    if (best.squared_distance < 0 || s.squared_distance < best.squared_distance) {
      best.point = s.point;
      best.squared_distance = s.squared_distance;
      best.barycentric = {0, 0, 0};
      best.barycentric[i] = 1 - s.t;
      best.barycentric[j] = s.t;
    }
  }
  return best;
}

}  // namespace

// Voronoi regions of the triangle in turn (corners, edges, interior), as in Ericson's
// "Real-Time Collision Detection" §5.1.5; every division is guarded by its region test.
// Ericson writes the sub-areas va, vb, vc with dot products, n·(bc × bp) = d3 d6 - d5 d4 and
// so on (Lagrange's identity), which cancel: their error, relative to the area, is about
// ε / sin² of the angle at a, so on a sliver they pick the wrong region (a point on it came out
// 0.13 away). Below sin² = 1e-6 they are taken as the cross products, which err by ε / sin;
// below sin² = 1e-16 even that exceeds the triangle's width, and its edges are nearer the truth.
TriangleClosest closest_point_on_triangle(const Point& p, const Point& a, const Point& b, const Point& c) {
  const Point ab = b - a, ac = c - a;
  const Point n = ab % ac;
  const double area2 = n.sqrnorm();
  const double scale = ab.sqrnorm() * ac.sqrnorm();
  if (!(area2 > 1e-16 * scale)) return degenerate(p, a, b, c);
  const bool thin = area2 < 1e-6 * scale;

  const Point ap = p - a;
  const double d1 = ab | ap, d2 = ac | ap;
  if (d1 <= 0 && d2 <= 0) return corner(p, a, 0);

  const Point bp = p - b;
  const double d3 = ab | bp, d4 = ac | bp;
  if (d3 >= 0 && d4 <= d3) return corner(p, b, 1);

  const double vc = thin ? n | (ab % ap) : d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return on_edge(p, a, b, 0, 1, d1 / (d1 - d3));

  const Point cp = p - c;
  const double d5 = ab | cp, d6 = ac | cp;
  if (d6 >= 0 && d5 <= d6) return corner(p, c, 2);

  const double vb = thin ? n | (ap % ac) : d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return on_edge(p, a, c, 0, 2, d2 / (d2 - d6));

  const double va = thin ? n | ((c - b) % bp) : d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return on_edge(p, b, c, 1, 2, (d4 - d3) / ((d4 - d3) + (d5 - d6)));

  const double denom = 1.0 / (va + vb + vc);
  const double v = vb * denom, w = vc * denom;
  TriangleClosest out;
  out.point = a + ab * v + ac * w;
  out.squared_distance = (p - out.point).sqrnorm();
  out.barycentric = {1 - v - w, v, w};
  return out;
}

}  // namespace meshcast::geometry
