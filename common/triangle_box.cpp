#include "common/triangle_box.hpp"

#include <algorithm>
#include <cmath>

namespace meshcast::geometry {

namespace {

// Separated on axis `axis` if the triangle's projection interval misses [-r, r].
inline bool separated(const Point& axis, const Point& v0, const Point& v1, const Point& v2, const Point& half) {
  const double p0 = axis | v0, p1 = axis | v1, p2 = axis | v2;
  const double r = half[0] * std::abs(axis[0]) + half[1] * std::abs(axis[1]) + half[2] * std::abs(axis[2]);
  return std::min({p0, p1, p2}) > r || std::max({p0, p1, p2}) < -r;
}

}  // namespace

bool triangle_box_overlap(const Point& center, const Point& half, const Point& a, const Point& b, const Point& c) {
  const Point v0 = a - center, v1 = b - center, v2 = c - center;
  // The box's own face normals: the triangle's bounding box against the box.
  for (int i = 0; i < 3; ++i) {
    if (std::min({v0[i], v1[i], v2[i]}) > half[i] || std::max({v0[i], v1[i], v2[i]}) < -half[i]) return false;
  }
  // The triangle's plane.
  const Point e0 = v1 - v0, e1 = v2 - v1, e2 = v0 - v2;
  const Point n = e0 % e1;
  // For a (nearly) collinear triangle the computed normal is rounding noise and its plane
  // would separate wrongly; the remaining axes are a complete set for a segment, so skip it
  // (conservative for slivers with sin(angle) below 1e-12, which only costs a list entry).
  if (n.sqrnorm() > 1e-24 * e0.sqrnorm() * e1.sqrnorm()) {
    const double r = half[0] * std::abs(n[0]) + half[1] * std::abs(n[1]) + half[2] * std::abs(n[2]);
    if (std::abs(n | v0) > r) return false;
  }
  // The nine cross products of box axes and triangle edges.
  const Point* edges[3] = {&e0, &e1, &e2};
  for (const Point* e : edges) {
    const Point& d = *e;
    if (separated(Point(0, -d[2], d[1]), v0, v1, v2, half)) return false;
    if (separated(Point(d[2], 0, -d[0]), v0, v1, v2, half)) return false;
    if (separated(Point(-d[1], d[0], 0), v0, v1, v2, half)) return false;
  }
  return true;
}

TriangleBoxTester::TriangleBoxTester(const Point& half, const Point& a, const Point& b, const Point& c) {
  auto add = [&](const Point& axis) {
    const double p0 = axis | a, p1 = axis | b, p2 = axis | c;
    axis_[axes_] = axis;
    lo_[axes_] = std::min({p0, p1, p2});
    hi_[axes_] = std::max({p0, p1, p2});
    radius_[axes_] = half[0] * std::abs(axis[0]) + half[1] * std::abs(axis[1]) + half[2] * std::abs(axis[2]);
    ++axes_;
  };
  add(Point(1, 0, 0));
  add(Point(0, 1, 0));
  add(Point(0, 0, 1));
  const Point e0 = b - a, e1 = c - b, e2 = a - c;
  const Point n = e0 % e1;
  if (n.sqrnorm() > 1e-24 * e0.sqrnorm() * e1.sqrnorm()) add(n);  // as above: skip a noise normal
  for (const Point* e : {&e0, &e1, &e2}) {
    const Point& d = *e;
    add(Point(0, -d[2], d[1]));
    add(Point(d[2], 0, -d[0]));
    add(Point(-d[1], d[0], 0));
  }
}

bool TriangleBoxTester::overlaps_within_bounds(const Point& center) const {
  for (int i = 3; i < axes_; ++i) {
    const double pc = axis_[i] | center;
    if (lo_[i] - pc > radius_[i] || hi_[i] - pc < -radius_[i]) return false;
  }
  return true;
}

bool TriangleBoxTester::overlaps(const Point& center) const {
  for (int i = 0; i < axes_; ++i) {
    const double pc = axis_[i] | center;
    if (lo_[i] - pc > radius_[i] || hi_[i] - pc < -radius_[i]) return false;
  }
  return true;
}

}  // namespace meshcast::geometry
