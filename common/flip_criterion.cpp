#include "common/flip_criterion.hpp"

#include <algorithm>
#include <cmath>

namespace meshcast::geometry {

namespace {

constexpr double kDeg = 180.0 / 3.14159265358979323846;

// The four triangles' cross products: current (a,b,c), (b,a,d); flipped (a,d,c), (d,b,c).
struct Crosses {
  Point abc, bad, adc, dbc;
};

Crosses crosses(const FlipQuad& q) {
  return {(q.b - q.a) % (q.c - q.a), (q.a - q.b) % (q.d - q.b), (q.d - q.a) % (q.c - q.a), (q.b - q.d) % (q.c - q.d)};
}

double angle_deg(const Point& u, const Point& v) {
  const double s = (u % v).norm(), c = u | v;
  if (s == 0 && c == 0) return 0;
  return std::atan2(s, c) * kDeg;
}

// Threshold rule on a value where larger is worse.
FlipDecision larger_is_worse(double now, double after, double threshold) {
  const bool bad_now = now > threshold, bad_after = after > threshold;
  if (bad_now && !bad_after) return FlipDecision::flip;
  if (!bad_now && bad_after) return FlipDecision::keep;
  if (bad_now && bad_after) return after < now ? FlipDecision::flip : FlipDecision::keep;
  return FlipDecision::undecided;
}

}  // namespace

double area_ratio(const Point& cross1, const Point& cross2) {
  const double a1 = cross1.norm(), a2 = cross2.norm();
  const double hi = std::max(a1, a2);
  return hi > 0 ? std::min(a1, a2) / hi : 1.0;
}

double crease_angle_deg(const Point& n1, const Point& n2) { return angle_deg(n1, n2); }

double normal_variation_deg(const FlipQuad& q, bool flipped) {
  const Crosses x = crosses(q);
  // Sides c-a, b-c, a-d, d-b belong to these inner triangles before and after the flip.
  const Point* inner_now[4] = {&x.abc, &x.abc, &x.bad, &x.bad};
  const Point* inner_flipped[4] = {&x.adc, &x.dbc, &x.adc, &x.dbc};
  double sum = 0;
  for (int i = 0; i < 4; ++i) {
    if (q.outer[i].sqrnorm() == 0) continue;
    sum += angle_deg(flipped ? *inner_flipped[i] : *inner_now[i], q.outer[i]);
  }
  return sum;
}

double min_angle_deg(const FlipQuad& q, bool flipped) {
  auto tri_min = [](const Point& a, const Point& b, const Point& c) {
    return std::min({angle_deg(b - a, c - a), angle_deg(c - b, a - b), angle_deg(a - c, b - c)});
  };
  if (flipped) return std::min(tri_min(q.a, q.d, q.c), tri_min(q.d, q.b, q.c));
  return std::min(tri_min(q.a, q.b, q.c), tri_min(q.b, q.a, q.d));
}

bool flip_is_valid(const FlipQuad& q) {
  const Crosses x = crosses(q);
  const Point mean = x.abc + x.bad;
  const double scale = (x.abc.norm() + x.bad.norm()) * mean.norm();
  // Each new triangle must keep a positive share of the quad's projected area: this rules
  // out fold-overs (non-convex quads) and zero-area triangles at once.
  constexpr double kMinShare = 1e-8;
  if (!((x.adc | mean) > kMinShare * scale) || !((x.dbc | mean) > kMinShare * scale)) return false;
  // And a genuine area of its own, against its longest side (a sliver of zero height is not a triangle).
  auto solid = [](const Point& cross, const Point& u, const Point& v, const Point& w) {
    const double longest = std::max({(v - u).sqrnorm(), (w - v).sqrnorm(), (u - w).sqrnorm()});
    return cross.norm() > 1e-10 * longest;
  };
  return solid(x.adc, q.a, q.d, q.c) && solid(x.dbc, q.d, q.b, q.c);
}

FlipDecision area_ratio_rule(const FlipQuad& q, double min_ratio) {
  const Crosses x = crosses(q);
  // Larger ratio is better: negate so the shared rule applies.
  return larger_is_worse(-area_ratio(x.abc, x.bad), -area_ratio(x.adc, x.dbc), -min_ratio);
}

FlipDecision crease_rule(const FlipQuad& q, double max_crease_deg) {
  const Crosses x = crosses(q);
  return larger_is_worse(angle_deg(x.abc, x.bad), angle_deg(x.adc, x.dbc), max_crease_deg);
}

FlipDecision normal_variation_rule(const FlipQuad& q, double max_variation_deg) {
  return larger_is_worse(normal_variation_deg(q, false), normal_variation_deg(q, true), max_variation_deg);
}

FlipDecision min_angle_rule(const FlipQuad& q, double max_crease_deg) {
  const Crosses x = crosses(q);
  if (angle_deg(x.abc, x.bad) >= max_crease_deg || angle_deg(x.adc, x.dbc) >= max_crease_deg) return FlipDecision::keep;
  // A margin keeps co-circular quads from flipping back and forth.
  return min_angle_deg(q, true) > min_angle_deg(q, false) + 1e-9 ? FlipDecision::flip : FlipDecision::keep;
}

bool flip_criterion(const FlipQuad& q, const proto::FlipParams& params) {
  if (!flip_is_valid(q)) return false;
  for (auto decision : {area_ratio_rule(q, params.area_ratio), crease_rule(q, params.crease_deg),
                        normal_variation_rule(q, params.normal_variation_deg)}) {
    if (decision != FlipDecision::undecided) return decision == FlipDecision::flip;
  }
  return min_angle_rule(q, params.min_angle_max_crease_deg) == FlipDecision::flip;
}

}  // namespace meshcast::geometry
