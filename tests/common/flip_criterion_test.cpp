// Guards the §3.3.2 flip criterion: each rule on hand-made quads, the order in which they combine, and the no-fold-over
// guard.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "common/flip_criterion.hpp"

using namespace meshcast::geometry;

namespace {

FlipQuad quad(Point a, Point b, Point c, Point d) {
  FlipQuad q;
  q.a = a;
  q.b = b;
  q.c = c;
  q.d = d;
  return q;
}

meshcast::proto::FlipParams params() { return meshcast::proto::FlipParams{}; }

}  // namespace

TEST(FlipCriterion, MinimumAngleFlipsTheLongDiagonalOfAFlatQuad) {
  // A flat rhombus whose current diagonal a-b is the long one: flipping to c-d raises the minimum angle.
  const auto q = quad(Point(-2, 0, 0), Point(2, 0, 0), Point(0, 1, 0), Point(0, -1, 0));
  EXPECT_TRUE(flip_is_valid(q));
  EXPECT_GT(min_angle_deg(q, true), min_angle_deg(q, false));
  EXPECT_EQ(min_angle_rule(q, 10), FlipDecision::flip);
  EXPECT_TRUE(flip_criterion(q, params()));
  // The flipped configuration, seen from the other side, must stay put: no flip-flop.
  const auto back = quad(Point(0, 1, 0), Point(0, -1, 0), Point(2, 0, 0), Point(-2, 0, 0));
  EXPECT_FALSE(flip_criterion(back, params()));
}

TEST(FlipCriterion, NonConvexQuadIsNeverFlipped) {
  // d lies inside triangle a-b-c's reflex corner region: the new triangles would overlap.
  const auto q = quad(Point(0, 0, 0), Point(4, 0, 0), Point(1, 1, 0), Point(0.5, -0.2, 0));
  const auto folded = quad(Point(0, 0, 0), Point(1, 0, 0), Point(3, 1, 0), Point(3, -1, 0));
  EXPECT_FALSE(flip_is_valid(folded));
  EXPECT_FALSE(flip_criterion(folded, params()));
  // Degenerate: c, d collinear with a so a new triangle has zero area.
  const auto flat = quad(Point(0, 0, 0), Point(2, 0, 0), Point(-1, 1, 0), Point(1, -1, 0));
  EXPECT_FALSE(flip_is_valid(flat));
  (void)q;
}

TEST(FlipCriterion, CreaseRuleFlipsAcrossARidge) {
  // A roof ridge along c-d (x = 0, z = 1); the current edge a-b cuts across the ridge, making a deep crease.
  const auto q = quad(Point(-3, 0, 0), Point(3, 0, 0), Point(0, 1, 1), Point(0, -1, 1));
  EXPECT_GT(crease_angle_deg((q.b - q.a) % (q.c - q.a), (q.a - q.b) % (q.d - q.b)), 45);
  EXPECT_EQ(crease_rule(q, 45), FlipDecision::flip);
  EXPECT_TRUE(flip_criterion(q, params()));
  // The ridge itself is kept: flipping it would make the deep crease.
  const auto ridge = quad(Point(0, 1, 1), Point(0, -1, 1), Point(3, 0, 0), Point(-3, 0, 0));
  EXPECT_EQ(crease_rule(ridge, 45), FlipDecision::keep);
  EXPECT_FALSE(flip_criterion(ridge, params()));
}

TEST(FlipCriterion, AreaRatioRuleRemovesSlivers) {
  // c almost on a-b: triangle (a, b, c) is a sliver beside a big (b, a, d).
  const auto q = quad(Point(0, 0, 0), Point(2, 0, 0), Point(1, 0.01, 0), Point(1, -2, 0));
  EXPECT_LT(area_ratio((q.b - q.a) % (q.c - q.a), (q.a - q.b) % (q.d - q.b)), 0.05);
  EXPECT_EQ(area_ratio_rule(q, 0.05), FlipDecision::flip);
  EXPECT_TRUE(flip_criterion(q, params()));
  EXPECT_DOUBLE_EQ(area_ratio(Point(0, 0, 2), Point(0, 0, 1)), 0.5);
}

TEST(FlipCriterion, MinimumAngleIsOnlyUsedWhereFlat) {
  // The rhombus of the first test, with c and d lifted so the crease is about 20°: the min-angle rule abstains.
  const double lift = std::tan(10 * M_PI / 180);  // each half tilts by ~10° about a-b
  const auto q = quad(Point(-2, 0, 0), Point(2, 0, 0), Point(0, 1, lift), Point(0, -1, lift));
  EXPECT_EQ(min_angle_rule(q, 10), FlipDecision::keep);
  EXPECT_EQ(min_angle_rule(q, 45), FlipDecision::flip);
  auto p = params();
  p.min_angle_max_crease_deg = 10;
  p.crease_deg = 90;
  p.normal_variation_deg = 360;
  EXPECT_FALSE(flip_criterion(q, p));
  p.min_angle_max_crease_deg = 45;
  EXPECT_TRUE(flip_criterion(q, p));
}

TEST(FlipCriterion, NormalVariationCountsOuterNeighboursButNotFeatures) {
  auto q = quad(Point(-1, 0, 0), Point(1, 0, 0), Point(0, 1, 0), Point(0, -1, 0));
  EXPECT_DOUBLE_EQ(normal_variation_deg(q, false), 0);  // no neighbours: nothing to measure
  q.outer = {Point(0, 0, 1), Point(0, 0, 1), Point(0, 0, 1), Point(0, 0, 1)};
  EXPECT_NEAR(normal_variation_deg(q, false), 0, 1e-9);
  q.outer[0] = Point(1, 0, 0);  // a neighbour at a right angle across side c-a
  EXPECT_NEAR(normal_variation_deg(q, false), 90, 1e-9);
  // A ripple: the surrounding surface continues the flipped pair's planes, so only the current
  // diagonal makes the surface wave.
  auto ripple = quad(Point(-1, 0, 0), Point(1, 0, 0), Point(0, 1, 0.25), Point(0, -1, 0.25));
  const Point adc = ((ripple.d - ripple.a) % (ripple.c - ripple.a)).normalized();
  const Point dbc = ((ripple.b - ripple.d) % (ripple.c - ripple.d)).normalized();
  ripple.outer = {adc, dbc, adc, dbc};
  EXPECT_NEAR(normal_variation_deg(ripple, true), 0, 1e-9);
  EXPECT_EQ(crease_rule(ripple, 45), FlipDecision::undecided);
  EXPECT_GT(normal_variation_deg(ripple, false), normal_variation_deg(ripple, true));
  EXPECT_EQ(normal_variation_rule(ripple, 30), FlipDecision::flip);
}

// The rule's shortcuts (chord bounds that skip acos) decide exactly as the plain rule on the
// exact sums would, also for quads whose variation lies near the threshold.
TEST(FlipCriterion, NormalVariationShortcutsMatchTheExactRule) {
  std::mt19937 rng(11);
  std::normal_distribution<double> jitter(0, 1);
  auto reference = [](const FlipQuad& q, double limit) {
    const double now = normal_variation_deg(q, false), after = normal_variation_deg(q, true);
    const bool bad_now = now > limit, bad_after = after > limit;
    if (bad_now != bad_after) return bad_now ? FlipDecision::flip : FlipDecision::keep;
    if (bad_now) return after < now ? FlipDecision::flip : FlipDecision::keep;
    return FlipDecision::undecided;
  };
  int near = 0;
  for (int i = 0; i < 20000; ++i) {
    auto q = quad(Point(-1, 0, 0), Point(1, 0, 0), Point(0.3 * jitter(rng), 1, 0.2 * jitter(rng)),
                  Point(0.3 * jitter(rng), -1, 0.2 * jitter(rng)));
    const double spread = 0.05 + 0.5 * std::abs(jitter(rng));
    for (auto& n : q.outer) n = (Point(0, 0, 1) + spread * Point(jitter(rng), jitter(rng), jitter(rng))).normalized();
    if (i % 5 == 0) q.outer[i / 5 % 4] = Point(0, 0, 0);  // a feature or boundary side
    // Thresholds at and around this quad's own variation, and the default.
    const double v = normal_variation_deg(q, i % 2 == 0);
    for (double limit : {90.0, v, v * (1 + 1e-7), v * (1 - 1e-7), v * 1.5, v * 0.7}) {
      ASSERT_EQ(normal_variation_rule(q, limit), reference(q, limit)) << i << " " << limit;
      near += std::abs(limit - v) < 1e-5 * v;
    }
  }
  EXPECT_GT(near, 0);
}

TEST(FlipCriterion, RulesApplyInOrder) {
  // A sliver on a ridge: the area-ratio rule decides before the crease rule is consulted.
  const auto q = quad(Point(0, 0, 0), Point(2, 0, 0), Point(1, 0.01, 0), Point(1, -2, 0));
  auto p = params();
  p.area_ratio = 0;  // disable: the quad is flat, so nothing else objects, and min angle flips too
  EXPECT_TRUE(flip_criterion(q, p));
  p.min_angle_max_crease_deg = 0;  // and with min angle disabled nothing flips
  EXPECT_FALSE(flip_criterion(q, p));
  p.area_ratio = 0.05f;
  EXPECT_TRUE(flip_criterion(q, p));
}

TEST(FlipCriterion, SliverRemovalNeverDeepensACrease) {
  // c stands just off a-b near b, on a crease: (a, b, c) is a sliver beside a big (b, a, d),
  // but the flipped pair would meet at a sharper crease still.
  const auto q = quad(Point(0, 0, 0), Point(2, 0, 0), Point(2, 0.04, -0.11), Point(-0.1, -3, -0.5));
  ASSERT_TRUE(flip_is_valid(q));
  EXPECT_EQ(area_ratio_rule(q, 0.05), FlipDecision::flip);
  EXPECT_EQ(crease_rule(q, 25), FlipDecision::keep);
  EXPECT_FALSE(flip_criterion(q, params()));
  auto p = params();
  p.crease_deg = 90;  // a crease this deep is allowed: the sliver goes
  EXPECT_TRUE(flip_criterion(q, p));
}

TEST(FlipCriterion, CreaseFlipMustNotRoughenTheSurface) {
  // The ridge quad above inside a surface that continues its current two planes: the flip would
  // lower the crease from 90° to 37° but bend each of the four sides by 48°.
  auto q = quad(Point(-3, 0, 0), Point(3, 0, 0), Point(0, 1, 1), Point(0, -1, 1));
  const Point abc = ((q.b - q.a) % (q.c - q.a)).normalized(), bad = ((q.a - q.b) % (q.d - q.b)).normalized();
  EXPECT_NEAR(crease_angle_deg(abc, bad), 90, 1e-9);
  EXPECT_NEAR(crease_angle_deg((q.d - q.a) % (q.c - q.a), (q.b - q.d) % (q.c - q.d)), 36.87, 0.01);
  q.outer = {abc, abc, bad, bad};
  EXPECT_NEAR(normal_variation_deg(q, false), 0, 1e-6);
  EXPECT_NEAR(normal_variation_deg(q, true), 4 * 47.87, 0.05);
  EXPECT_EQ(crease_rule(q, 25), FlipDecision::keep);
  EXPECT_FALSE(flip_criterion(q, params()));
  // Alone, or where the flip is what makes the crease fine, the crease rule flips.
  q.outer = {Point(0, 0, 0), Point(0, 0, 0), Point(0, 0, 0), Point(0, 0, 0)};
  EXPECT_EQ(crease_rule(q, 25), FlipDecision::flip);
  q.outer = {abc, abc, bad, bad};
  EXPECT_EQ(crease_rule(q, 40), FlipDecision::flip);
}
