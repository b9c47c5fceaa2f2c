#include "client/region_of_interest.hpp"

namespace meshcast::client {

RegionOfInterest RegionOfInterest::sphere(const geometry::Point& center, double radius) {
  RegionOfInterest r;
  r.shape = Shape::sphere;
  r.center = center;
  r.radius = radius;
  return r;
}

RegionOfInterest RegionOfInterest::box(const geometry::Point& min, const geometry::Point& max) {
  RegionOfInterest r;
  r.shape = Shape::box;
  r.min = min;
  r.max = max;
  return r;
}

bool RegionOfInterest::contains(const geometry::Point& p) const {
  if (shape == Shape::sphere) return (p - center).sqrnorm() <= radius * radius;
  for (int a = 0; a < 3; ++a)
    if (!(p[a] >= min[a] && p[a] <= max[a])) return false;
  return true;
}

}  // namespace meshcast::client
