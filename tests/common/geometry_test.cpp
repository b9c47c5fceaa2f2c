// Guards the exact geometry primitives: the triangle–box SAT test and point–triangle / point–segment distances, against
// brute force.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include "common/point_distance.hpp"
#include "common/triangle_box.hpp"

using meshcast::geometry::closest_point_on_segment;
using meshcast::geometry::closest_point_on_triangle;
using meshcast::geometry::Point;
using meshcast::geometry::triangle_box_overlap;

namespace {

// Sutherland–Hodgman: clip the triangle by the six slabs; it overlaps iff something is left.
bool clip_overlap(const Point& center, const Point& half, const Point& a, const Point& b, const Point& c) {
  std::vector<Point> poly{a, b, c}, next;
  for (int axis = 0; axis < 3; ++axis)
    for (int side : {-1, 1}) {
      const double bound = center[axis] + side * half[axis];
      auto inside = [&](const Point& p) { return side * (p[axis] - bound) <= 0; };
      next.clear();
      for (std::size_t i = 0; i < poly.size(); ++i) {
        const Point& p = poly[i];
        const Point& q = poly[(i + 1) % poly.size()];
        const bool pin = inside(p), qin = inside(q);
        if (pin) next.push_back(p);
        if (pin != qin) {
          const double t = (bound - p[axis]) / (q[axis] - p[axis]);
          next.push_back(p + (q - p) * t);
        }
      }
      poly.swap(next);
      if (poly.empty()) return false;
    }
  return true;
}

Point random_point(std::mt19937& rng, double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  return Point(u(rng), u(rng), u(rng));
}

}  // namespace

TEST(TriangleBox, AgreesWithClippingOnRandomTriangles) {
  std::mt19937 rng(7);
  int overlaps = 0, misses = 0;
  for (int i = 0; i < 200000; ++i) {
    const Point center = random_point(rng, -1, 1);
    const Point half = random_point(rng, 0.05, 0.6);
    const Point a = random_point(rng, -1.5, 1.5), b = random_point(rng, -1.5, 1.5), c = random_point(rng, -1.5, 1.5);
    const bool sat = triangle_box_overlap(center, half, a, b, c);
    ASSERT_EQ(sat, clip_overlap(center, half, a, b, c)) << "case " << i;
    (sat ? overlaps : misses)++;
  }
  // Both answers must be well represented, or the comparison proves little.
  EXPECT_GT(overlaps, 20000);
  EXPECT_GT(misses, 20000);
}

TEST(TriangleBox, SmallTrianglesNearTheBoxAndDegenerateOnes) {
  std::mt19937 rng(11);
  const Point center(0, 0, 0), half(0.5, 0.5, 0.5);
  int overlaps = 0;
  for (int i = 0; i < 100000; ++i) {
    // Small triangles straddling the box's faces, edges and corners: where the nine edge axes matter.
    const Point base = random_point(rng, -0.7, 0.7);
    const Point a = base + random_point(rng, -0.2, 0.2), b = base + random_point(rng, -0.2, 0.2);
    Point c = base + random_point(rng, -0.2, 0.2);
    if (i % 5 == 0) c = a + (b - a) * 0.3;  // collinear: a segment
    if (i % 7 == 0) c = a;                  // two corners coincide
    const bool sat = triangle_box_overlap(center, half, a, b, c);
    ASSERT_EQ(sat, clip_overlap(center, half, a, b, c)) << "case " << i;
    overlaps += sat;
  }
  EXPECT_GT(overlaps, 10000);
}

TEST(TriangleBox, EdgeAxesSeparateWhatTheBoxAxesCannot) {
  // A triangle cutting past a box corner: its bounding box and plane both meet the box, only an edge axis separates.
  const Point center(0, 0, 0), half(1, 1, 1);
  const Point a(1.8, 1.8, -3), b(1.8, 1.8, 3), c(3, 0.6, 0);
  EXPECT_FALSE(clip_overlap(center, half, a, b, c));
  EXPECT_FALSE(triangle_box_overlap(center, half, a, b, c));
  // Touching counts.
  EXPECT_TRUE(triangle_box_overlap(center, half, Point(1, -5, -5), Point(1, 5, -5), Point(1, 0, 5)));
}

TEST(PointDistance, TriangleClosestPointIsOnTheTriangleAndBeatsDenseSamples) {
  std::mt19937 rng(3);
  for (int i = 0; i < 3000; ++i) {
    const Point a = random_point(rng, -1, 1), b = random_point(rng, -1, 1), c = random_point(rng, -1, 1);
    const Point p = random_point(rng, -2, 2);
    const auto r = closest_point_on_triangle(p, a, b, c);
    const auto& w = r.barycentric;
    ASSERT_GE(w[0], -1e-12);
    ASSERT_GE(w[1], -1e-12);
    ASSERT_GE(w[2], -1e-12);
    ASSERT_NEAR(w[0] + w[1] + w[2], 1.0, 1e-12);
    ASSERT_LT((a * w[0] + b * w[1] + c * w[2] - r.point).norm(), 1e-12);
    ASSERT_NEAR(r.squared_distance, (p - r.point).sqrnorm(), 1e-12);
    // No sample of the triangle is closer; the finest samples come close to it.
    double best = std::numeric_limits<double>::infinity();
    const int n = 60;
    for (int s = 0; s <= n; ++s)
      for (int t = 0; s + t <= n; ++t) {
        const Point q = a + (b - a) * (double(s) / n) + (c - a) * (double(t) / n);
        best = std::min(best, (p - q).sqrnorm());
      }
    ASSERT_LE(r.squared_distance, best + 1e-12);
    const double longest = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
    ASSERT_GE(std::sqrt(r.squared_distance), std::sqrt(best) - longest / n);
  }
}

TEST(PointDistance, RegionsAreReportedByZeroWeights) {
  const Point a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  auto r = closest_point_on_triangle(Point(0.2, 0.2, 1), a, b, c);
  EXPECT_DOUBLE_EQ(r.squared_distance, 1.0);
  EXPECT_GT(r.barycentric[0], 0);
  r = closest_point_on_triangle(Point(0.5, -1, 0), a, b, c);  // edge a-b
  EXPECT_EQ(r.barycentric[2], 0);
  EXPECT_DOUBLE_EQ(r.squared_distance, 1.0);
  r = closest_point_on_triangle(Point(-1, -1, 0), a, b, c);  // corner a
  EXPECT_EQ(r.barycentric[0], 1);
  EXPECT_DOUBLE_EQ(r.squared_distance, 2.0);
  r = closest_point_on_triangle(Point(1, 1, 0), a, b, c);  // edge b-c
  EXPECT_EQ(r.barycentric[0], 0);
  EXPECT_NEAR(r.squared_distance, 0.5, 1e-15);
}

TEST(PointDistance, DegenerateTrianglesGiveFiniteSegmentDistances) {
  const Point a(0, 0, 0), b(2, 0, 0);
  for (const Point& c : {Point(1, 0, 0), Point(0, 0, 0), Point(2, 0, 0), Point(4, 0, 0)}) {
    const auto r = closest_point_on_triangle(Point(1, 1, 0), a, b, c);
    EXPECT_TRUE(std::isfinite(r.squared_distance));
    EXPECT_DOUBLE_EQ(r.squared_distance, 1.0);
  }
  const auto all = closest_point_on_triangle(Point(0, 3, 4), a, a, a);
  EXPECT_DOUBLE_EQ(all.squared_distance, 25.0);
}

// Slivers along the diagonal, down to 1e-9 wide: a point above one, inside its outline, is as
// far as its height (or, thinner than 1e-8 of the edge, as far as the nearest edge). Ericson's
// sub-areas in dot products put such points up to 0.13 away.
TEST(PointDistance, SliversAreMeasuredAccurately) {
  const Point a(0, 0, 0), b(1, 1, 1), across = Point(1, -1, 0) / std::sqrt(2.0), up = Point(1, 1, -2) / std::sqrt(6.0);
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> u(0, 1);
  for (const double width : {1e-3, 1e-5, 1e-7, 1e-9}) {
    const Point c = b + across * width;
    for (int i = 0; i < 2000; ++i) {
      double s = u(rng), t = u(rng);
      if (s + t > 1) s = 1 - s, t = 1 - t;
      const double h = 1e-3 * u(rng);
      const Point p = a + (b - a) * s + (c - a) * t + up * h;
      const auto r = closest_point_on_triangle(p, a, b, c);
      const double tolerance = width < 1e-8 ? width : 1e-12;  // the edges are within the width
      ASSERT_NEAR(std::sqrt(r.squared_distance), h, tolerance) << width << " " << s << " " << t;
    }
  }
}

namespace {

// The distance from p to triangle a, b, c in long double, the plain way: the plane's foot if
// it falls inside, else the nearest of the three edges.
long double reference_distance(const Point& p, const Point& a, const Point& b, const Point& c) {
  using L = long double;
  auto sub = [](const Point& u, const Point& v) {
    return std::array<L, 3>{L(u[0]) - v[0], L(u[1]) - v[1], L(u[2]) - v[2]};
  };
  auto dot = [](const std::array<L, 3>& u, const std::array<L, 3>& v) {
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
  };
  auto cross = [](const std::array<L, 3>& u, const std::array<L, 3>& v) {
    return std::array<L, 3>{u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
  };
  const auto ab = sub(b, a), ac = sub(c, a), ap = sub(p, a), n = cross(ab, ac);
  const L n2 = dot(n, n);
  // Barycentric weights of p's foot, from the signed areas of the sub-triangles.
  const L wb = dot(cross(ap, ac), n) / n2, wc = dot(cross(ab, ap), n) / n2;
  if (wb >= 0 && wc >= 0 && wb + wc <= 1) return std::fabs(dot(ap, n)) / std::sqrt(n2);
  auto segment = [&](const Point& u, const Point& v) {
    const auto uv = sub(v, u), up = sub(p, u);
    const L t = std::clamp(dot(up, uv) / dot(uv, uv), L(0), L(1));
    const std::array<L, 3> d{up[0] - t * uv[0], up[1] - t * uv[1], up[2] - t * uv[2]};
    return std::sqrt(dot(d, d));
  };
  return std::min({segment(a, b), segment(b, c), segment(c, a)});
}

}  // namespace

// Far from a triangle Ericson's region tests multiply coordinates of size D, so a region can
// be misjudged by about ε (D / edge)² of the edge. The distance stays right: a misjudged
// region's closest point lies next to the true one, which changes the distance to second order.
// Measured here: at most 2.5e-16 relative error at D = 1e2, 1e4 and 1e6 edges (2.6e-15 allowed).
TEST(PointDistance, FarPointsKeepTheirRelativeAccuracy) {
  std::mt19937 rng(8);
  std::normal_distribution<double> g(0, 1);
  for (const double far : {1e2, 1e4, 1e6}) {
    double worst = 0;
    for (int i = 0; i < 20000; ++i) {
      const Point a = random_point(rng, -1, 1), b = random_point(rng, -1, 1), c = random_point(rng, -1, 1);
      Point dir(g(rng), g(rng), g(rng));
      dir /= dir.norm();
      const Point p = (a + b + c) / 3.0 + dir * far;
      const double got = std::sqrt(closest_point_on_triangle(p, a, b, c).squared_distance);
      const long double want = reference_distance(p, a, b, c);
      worst = std::max(worst, double(std::fabs(got - want) / want));
    }
    std::printf("far %.0e: worst relative distance error %.2g\n", far, worst);
    EXPECT_LT(worst, 2.6e-15) << "at " << far;
  }
}

TEST(PointDistance, SegmentAgainstDenseSamples) {
  std::mt19937 rng(5);
  for (int i = 0; i < 5000; ++i) {
    const Point a = random_point(rng, -1, 1), b = random_point(rng, -1, 1), p = random_point(rng, -2, 2);
    const auto r = closest_point_on_segment(p, a, b);
    ASSERT_GE(r.t, 0);
    ASSERT_LE(r.t, 1);
    double best = std::numeric_limits<double>::infinity();
    for (int s = 0; s <= 1000; ++s) best = std::min(best, (p - (a + (b - a) * (s / 1000.0))).sqrnorm());
    ASSERT_LE(r.squared_distance, best + 1e-12);
    ASSERT_GE(std::sqrt(r.squared_distance), std::sqrt(best) - (b - a).norm() / 1000);
  }
  const auto zero = closest_point_on_segment(Point(1, 0, 0), Point(0, 0, 0), Point(0, 0, 0));
  EXPECT_DOUBLE_EQ(zero.squared_distance, 1.0);
  EXPECT_EQ(zero.t, 0);
}

TEST(TriangleBox, TesterAgreesWithTheFunction) {
  std::mt19937 rng(13);
  const Point half(0.25, 0.25, 0.25);
  for (int i = 0; i < 2000; ++i) {
    const Point a = random_point(rng, -1, 1), b = random_point(rng, -1, 1);
    const Point c = i % 4 == 0 ? a + (b - a) * 0.5 : random_point(rng, -1, 1);
    const meshcast::geometry::TriangleBoxTester tester(half, a, b, c);
    for (int k = 0; k < 50; ++k) {
      const Point center = random_point(rng, -1.2, 1.2);
      ASSERT_EQ(tester.overlaps(center), triangle_box_overlap(center, half, a, b, c));
    }
  }
}
