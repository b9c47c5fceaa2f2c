#include "common/flip_criterion.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace meshcast::geometry {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = 180.0 / kPi;

double angle_deg(const Point& u, const Point& v) {
  const double s = (u % v).norm(), c = u | v;
  if (s == 0 && c == 0) return 0;
  return std::atan2(s, c) * kDeg;
}

// Largest cosine of the three interior angles of the triangle whose unit side directions
// are ab, bc, ca (in order around it): the smallest angle has the largest cosine.
double max_corner_cos(const Point& ab, const Point& bc, const Point& ca) {
  return std::max({-(ab | ca), -(bc | ab), -(ca | bc)});
}

// The quad's six side directions, each normalised once (the four triangles share them; a
// reversed side is the exact negation, so the cosines are bit for bit those of normalising
// each triangle's sides on its own).
struct QuadSides {
  Point ab, bc, ca, ad, db, dc;
  double now() const { return std::max(max_corner_cos(ab, bc, ca), max_corner_cos(-ab, ad, db)); }
  double flipped() const { return std::max(max_corner_cos(ad, dc, ca), max_corner_cos(db, bc, -dc)); }
};

// v / |v| from v and its precomputed |v|² (bit for bit unit(v): norm() is sqrt(sqrnorm())).
Point unit_of(const Point& v, double sqrnorm) {
  const double n = std::sqrt(sqrnorm);
  return n > 0 ? v / n : Point(0, 0, 0);
}

// The area of the triangle with cross product of length a1 over that of the other (a2).
double ratio_of_lengths(double a1, double a2) {
  const double hi = std::max(a1, a2);
  return hi > 0 ? std::min(a1, a2) / hi : 1.0;
}

// θ ≤ K · |u - v| for unit normals u, v with |u - v| ≤ 1 (θ ≤ 60°): 2 asin(c/2) / c is
// increasing in c and π/3 at c = 1; K is π/3 rounded up.
constexpr double kChordToAngle = 1.0473;

// Everything the rules look at, computed once per quad: the six sides with their squared
// lengths, the four cross products with their lengths. Each value is computed by the same
// expression as before it was shared, so every rule sees the same bits. Angles are compared
// through their cosines (monotonic on [0°, 180°]), so the hot path needs no trigonometry.
struct QuadGeometry {
  const FlipQuad& q;
  Point ab, bc, ca, ad, db, dc;                // b - a, c - b, a - c, d - a, b - d, c - d
  double ab2, bc2, ca2, ad2, db2, dc2;         // their squared lengths
  Point abc, bad, adc, dbc;                    // cross products: current (a,b,c), (b,a,d); flipped (a,d,c), (d,b,c)
  double abc_len, bad_len, adc_len, dbc_len;   // their lengths (twice the areas)
  Point n_abc, n_bad, n_adc, n_dbc;            // their unit normals

  explicit QuadGeometry(const FlipQuad& quad)
      : q(quad),
        ab(q.b - q.a),
        bc(q.c - q.b),
        ca(q.a - q.c),
        ad(q.d - q.a),
        db(q.b - q.d),
        dc(q.c - q.d),
        ab2(ab.sqrnorm()),
        bc2(bc.sqrnorm()),
        ca2(ca.sqrnorm()),
        ad2(ad.sqrnorm()),
        db2(db.sqrnorm()),
        dc2(dc.sqrnorm()),
        abc((q.b - q.a) % (q.c - q.a)),
        bad((q.a - q.b) % (q.d - q.b)),
        adc((q.d - q.a) % (q.c - q.a)),
        dbc((q.b - q.d) % (q.c - q.d)),
        abc_len(abc.norm()),
        bad_len(bad.norm()),
        adc_len(adc.norm()),
        dbc_len(dbc.norm()),
        n_abc(abc_len > 0 ? abc / abc_len : Point(0, 0, 0)),
        n_bad(bad_len > 0 ? bad / bad_len : Point(0, 0, 0)),
        n_adc(adc_len > 0 ? adc / adc_len : Point(0, 0, 0)),
        n_dbc(dbc_len > 0 ? dbc / dbc_len : Point(0, 0, 0)) {}

  QuadSides sides() const {
    return {unit_of(ab, ab2), unit_of(bc, bc2), unit_of(ca, ca2), unit_of(ad, ad2), unit_of(db, db2), unit_of(dc, dc2)};
  }
  double crease_cos(bool flipped) const { return flipped ? (n_adc | n_dbc) : (n_abc | n_bad); }
  double ratio(bool flipped) const {
    return flipped ? ratio_of_lengths(adc_len, dbc_len) : ratio_of_lengths(abc_len, bad_len);
  }
  double min_angle_cos(bool flipped) const {
    const QuadSides s = sides();
    return flipped ? s.flipped() : s.now();
  }
  // Sides c-a, b-c, a-d, d-b belong to these inner triangles before and after the flip.
  const Point& inner(int side, bool flipped) const {
    static constexpr bool first_now[4] = {true, true, false, false};
    static constexpr bool first_flipped[4] = {true, false, true, false};
    if (flipped) return first_flipped[side] ? n_adc : n_dbc;
    return first_now[side] ? n_abc : n_bad;
  }
  // Chord |u - v| of two unit normals: the angle θ satisfies chord ≤ θ ≤ (π/2) chord.
  double chord_sum(bool flipped) const {
    double sum = 0;
    for (int i = 0; i < 4; ++i)
      if (q.outer[i].sqrnorm() > 0) sum += (inner(i, flipped) - q.outer[i]).norm();
    return sum;
  }
  // True only if variation_deg(flipped) is at most `limit` (radians) for certain, from the
  // chords without a square root: with every chord ≤ 1, Σθ ≤ K Σc ≤ K sqrt(n Σc²). The
  // margin covers the rounding of acos near 0 (|Δθ| ≤ sqrt(2 ε) ≈ 3e-8 per side) and of the sums.
  bool surely_within(bool flipped, double limit) const {
    double sum2 = 0;
    int n = 0;
    for (int i = 0; i < 4; ++i) {
      if (!(q.outer[i].sqrnorm() > 0)) continue;
      const double c2 = (inner(i, flipped) - q.outer[i]).sqrnorm();
      if (!(c2 <= 1)) return false;
      sum2 += c2;
      ++n;
    }
    const double room = limit * (1 - 1e-6) - 1e-6;
    return room > 0 && n * sum2 * (kChordToAngle * kChordToAngle) <= room * room;
  }
  double variation_deg(bool flipped) const {
    double sum = 0;
    for (int i = 0; i < 4; ++i)
      if (q.outer[i].sqrnorm() > 0) sum += std::acos(std::clamp(inner(i, flipped) | q.outer[i], -1.0, 1.0));
    return sum * kDeg;
  }
};

// cos(deg) of an announced threshold: the parameters rarely change, so each rule keeps the
// last one it saw (per thread) and the hot path does no trigonometry.
struct CosOfThreshold {
  double deg = std::numeric_limits<double>::quiet_NaN(), value = 1;
  double of(double d) {
    if (d != deg) {
      deg = d;
      value = std::cos(d / kDeg);
    }
    return value;
  }
};

// Threshold rule on a value where larger is worse.
FlipDecision larger_is_worse(double now, double after, double threshold) {
  const bool bad_now = now > threshold, bad_after = after > threshold;
  if (bad_now && !bad_after) return FlipDecision::flip;
  if (!bad_now && bad_after) return FlipDecision::keep;
  if (bad_now && bad_after) return after < now ? FlipDecision::flip : FlipDecision::keep;
  return FlipDecision::undecided;
}

FlipDecision area_rule(const QuadGeometry& g, double min_ratio) {
  // A larger ratio is better: negate so the shared rule applies.
  return larger_is_worse(-g.ratio(false), -g.ratio(true), -min_ratio);
}

// Where both diagonals crease past the threshold, a flip must lower the crease plus this share
// of the normal variation. Lowering the crease alone (by 1-4° at times) made folds beside the
// quad: in random order, elephant kept 28 non-feature edges creasing past 120° (the input has
// none) and its RMS swung 0.030-0.073% with the order. Measured on lossless rebuilds, weight 0
// (the crease alone) / 0.25 / 0.35 / 0.5 / 1: elephant RMS 0.024 / 0.019 / 0.021 / 0.023 / 0.034%,
// random order (seeds 99-105) up to 0.073 / 0.038 / 0.028 / 0.035 / 0.035%; fandisk Loop² RMS
// 0.94 / 0.093 / 0.021 / 0.099 / 0.098%; elephant Loop² 0.015 / 0.0006 / 0.011 / 0.021 / 0.021%;
// fandisk and bunny00 unchanged.
constexpr double kVariationWeight = 0.35;

FlipDecision crease_rule_of(const QuadGeometry& g, double max_crease_deg) {
  // The angle grows as its cosine falls.
  thread_local CosOfThreshold threshold;
  const double limit = threshold.of(max_crease_deg), now = g.crease_cos(false), after = g.crease_cos(true);
  const FlipDecision d = larger_is_worse(-now, -after, -limit);
  if (d != FlipDecision::flip || after > limit) return d;  // bad now, fine after: flip
  auto roughness = [&](double cos, bool flipped) {
    return std::acos(std::clamp(cos, -1.0, 1.0)) * kDeg + kVariationWeight * g.variation_deg(flipped);
  };
  return roughness(after, true) < roughness(now, false) ? FlipDecision::flip : FlipDecision::keep;
}

FlipDecision variation_rule(const QuadGeometry& g, double max_variation_deg) {
  const double limit = max_variation_deg / kDeg;
  // Both configurations surely below the threshold: the common, smooth case needs no acos.
  // The square-root-free bound first: where it holds, the tests below would decide the same.
  if (g.surely_within(false, limit) && g.surely_within(true, limit)) return FlipDecision::undecided;
  if (kPi / 2 * g.chord_sum(false) <= limit && kPi / 2 * g.chord_sum(true) <= limit) return FlipDecision::undecided;
  return larger_is_worse(g.variation_deg(false), g.variation_deg(true), max_variation_deg);
}

FlipDecision min_angle_rule_of(const QuadGeometry& g, double max_crease_deg) {
  thread_local CosOfThreshold threshold;
  const double flat = threshold.of(max_crease_deg);
  if (!(g.crease_cos(false) > flat) || !(g.crease_cos(true) > flat)) return FlipDecision::keep;
  // A margin keeps co-circular quads from flipping back and forth.
  const QuadSides sides = g.sides();
  return sides.flipped() < sides.now() - 1e-12 ? FlipDecision::flip : FlipDecision::keep;
}

bool valid(const QuadGeometry& g) {
  const Point mean = g.abc + g.bad;
  const double scale = (g.abc_len + g.bad_len) * mean.norm();
  // Each new triangle must keep a positive share of the quad's projected area: this rules
  // out fold-overs (non-convex quads) and zero-area triangles at once.
  constexpr double kMinShare = 1e-8;
  if (!((g.adc | mean) > kMinShare * scale) || !((g.dbc | mean) > kMinShare * scale)) return false;
  // And a genuine area of its own, against its longest side (a sliver of zero height is not a triangle).
  // Sides of (a, d, c): d - a, c - d, a - c; of (d, b, c): b - d, c - b, d - c (squared
  // lengths of a side and of its negation are the same bits).
  return has_real_area(g.adc_len, std::max({g.ad2, g.dc2, g.ca2})) &&
         has_real_area(g.dbc_len, std::max({g.db2, g.bc2, g.dc2}));
}

}  // namespace

double area_ratio(const Point& cross1, const Point& cross2) { return ratio_of_lengths(cross1.norm(), cross2.norm()); }

double crease_angle_deg(const Point& n1, const Point& n2) { return angle_deg(n1, n2); }

double normal_variation_deg(const FlipQuad& q, bool flipped) { return QuadGeometry(q).variation_deg(flipped); }

double min_angle_deg(const FlipQuad& q, bool flipped) {
  return std::acos(std::clamp(QuadGeometry(q).min_angle_cos(flipped), -1.0, 1.0)) * kDeg;
}

bool flip_is_valid(const FlipQuad& q) { return valid(QuadGeometry(q)); }

FlipDecision area_ratio_rule(const FlipQuad& q, double min_ratio) { return area_rule(QuadGeometry(q), min_ratio); }

FlipDecision crease_rule(const FlipQuad& q, double max_crease_deg) {
  return crease_rule_of(QuadGeometry(q), max_crease_deg);
}

FlipDecision normal_variation_rule(const FlipQuad& q, double max_variation_deg) {
  return variation_rule(QuadGeometry(q), max_variation_deg);
}

FlipDecision min_angle_rule(const FlipQuad& q, double max_crease_deg) {
  return min_angle_rule_of(QuadGeometry(q), max_crease_deg);
}

bool flip_criterion(const FlipQuad& q, const proto::FlipParams& params) {
  const QuadGeometry g(q);
  if (!valid(g)) return false;
  FlipDecision d = area_rule(g, params.area_ratio);
  if (d == FlipDecision::keep) return false;
  const FlipDecision crease = crease_rule_of(g, params.crease_deg);
  // "An edge should not be flipped if the resulting crease angle exceeds some threshold": a
  // sliver is removed only if the crease rule does not object. A sliver that stands on a
  // rounded edge, removed, cuts the edge deeper (fandisk Loop²: RMS 2.3% → 0.83%).
  if (d == FlipDecision::flip) return crease != FlipDecision::keep;
  d = crease;
  if (d == FlipDecision::undecided) d = variation_rule(g, params.normal_variation_deg);
  if (d == FlipDecision::undecided) d = min_angle_rule_of(g, params.min_angle_max_crease_deg);
  return d == FlipDecision::flip;
}

}  // namespace meshcast::geometry
