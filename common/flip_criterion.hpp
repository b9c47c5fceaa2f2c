// The edge flipping criterion of §3.3.2: one function per criterion (area ratio, crease
// angle, normal variation, minimum angle) and flip_criterion, which combines them in order.
#pragma once

#include <array>

#include "common/mesh.hpp"
#include "proto/types.hpp"

namespace meshcast::geometry {

// The two triangles around edge a-b: (a, b, c) and (b, a, d). A flip makes them (a, d, c)
// and (d, b, c). `outer` holds the unit normals of the triangles across the quad's sides
// c-a, b-c, a-d, d-b (in that order), or a zero vector where the side is a boundary or a
// feature edge: normal variation is not measured across those.
struct FlipQuad {
  Point a, b, c, d;
  // OpenMesh vectors do not zero themselves.
  std::array<Point, 4> outer{Point(0, 0, 0), Point(0, 0, 0), Point(0, 0, 0), Point(0, 0, 0)};
};

enum class FlipDecision { flip, keep, undecided };

// Smaller over larger area of two triangles given by their (unnormalised) cross products; 1 if both vanish.
double area_ratio(const Point& cross1, const Point& cross2);
// Angle between two (not necessarily unit) normals, degrees; 0 if either vanishes.
double crease_angle_deg(const Point& n1, const Point& n2);
// Sum of the crease angles between the quad's triangles and the outer triangles, degrees,
// for the current configuration (flipped = false) or the flipped one.
double normal_variation_deg(const FlipQuad& q, bool flipped);
// Smallest interior angle of the two triangles, degrees, current or flipped.
double min_angle_deg(const FlipQuad& q, bool flipped);
// False if the flip would fold a triangle over (a new triangle facing away from the quad's
// mean normal) or create one of (nearly) zero area: such flips are never made.
bool flip_is_valid(const FlipQuad& q);

// One rule per criterion: `bad` means the threshold is exceeded. Bad now and fine after:
// flip; fine now and bad after: keep; bad both ways: flip if the flip improves the value;
// fine both ways: undecided (the next criterion decides).
FlipDecision area_ratio_rule(const FlipQuad& q, double min_ratio);
// Bad both ways, the crease rule weighs the crease plus 0.35 × the normal variation, so a
// flip that eases the crease but bends the quad's sides (toward a fold) is not made.
FlipDecision crease_rule(const FlipQuad& q, double max_crease_deg);
FlipDecision normal_variation_rule(const FlipQuad& q, double max_variation_deg);
// Flip if it raises the smaller minimum angle, but only where the configuration is flat:
// the crease across the edge below max_crease_deg both before and after the flip.
FlipDecision min_angle_rule(const FlipQuad& q, double max_crease_deg);

// §3.3.2 in order: area ratio, crease angle, normal variation, then the minimum-angle rule;
// true means flip. Validity (flip_is_valid) is checked first, and no rule flips an edge that
// the crease rule would keep.
bool flip_criterion(const FlipQuad& q, const proto::FlipParams& params);

}  // namespace meshcast::geometry
