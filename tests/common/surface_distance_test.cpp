// Guards the surface distance metric: zero on identical meshes, the exact offset of parallel planes (near and far),
// one-sidedness, determinism, the sampling budget, a reference of slivers, the faces beyond a limit.
#include "common/surface_distance.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/support/diagonal_slivers.hpp"

using meshcast::geometry::Mesh;
using meshcast::geometry::Point;
using meshcast::geometry::surface_distance;

namespace {

// The square [0,1]² at height z, n×n quads, or only its left half (x ≤ 0.5).
Mesh square(int n, double z, bool left_half = false) {
  Mesh mesh;
  std::vector<Mesh::VertexHandle> v;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) v.push_back(mesh.add_vertex(Point(double(i) / n, double(j) / n, z)));
  auto at = [&](int i, int j) { return v[j * (n + 1) + i]; };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < (left_half ? n / 2 : n); ++i) {
      mesh.add_face(at(i, j), at(i + 1, j), at(i + 1, j + 1));
      mesh.add_face(at(i, j), at(i + 1, j + 1), at(i, j + 1));
    }
  return mesh;
}

}  // namespace

TEST(SurfaceDistance, IdenticalMeshesAreAtZero) {
  const Mesh a = square(10, 0);
  const auto d = surface_distance(a, a);
  EXPECT_LT(d.hausdorff, 1e-15);  // rounding of the sample positions only
  EXPECT_LT(d.rms, 1e-15);
  EXPECT_GT(d.samples, 100000u);
  EXPECT_DOUBLE_EQ(d.diagonal, std::sqrt(2.0));
}

TEST(SurfaceDistance, ParallelPlanesDifferByTheOffset) {
  const Mesh a = square(7, 0.01), ref = square(13, 0);
  const auto d = surface_distance(a, ref, 20000);
  const double expected = 0.01 / std::sqrt(2.0);
  EXPECT_NEAR(d.hausdorff, expected, 1e-12);
  EXPECT_NEAR(d.rms, expected, 1e-12);
  EXPECT_NEAR(d.rms_from_reference, expected, 1e-12);
}

TEST(SurfaceDistance, OneSidedDistancesSeeAMissingHalf) {
  const Mesh half = square(10, 0, true), full = square(10, 0);
  const auto d = surface_distance(half, full, 50000);
  EXPECT_NEAR(d.hausdorff_to_reference, 0, 1e-12);  // every point of the half lies on the full square
  EXPECT_NEAR(d.hausdorff_from_reference, 0.5 / std::sqrt(2.0), 1e-9);  // the far edge of the missing half
  // RMS of the distance to the line x = 0.5 over the missing half, sqrt(∫ t² dt / 0.5 over [0,0.5]) weighted by half
  // the area.
  const double rms_abs = std::sqrt(0.5 * (0.5 * 0.5 / 3));
  EXPECT_NEAR(d.rms_from_reference, rms_abs / std::sqrt(2.0), 2e-3);
  EXPECT_DOUBLE_EQ(d.rms, d.rms_from_reference);
  // Deterministic.
  const auto again = surface_distance(half, full, 50000);
  EXPECT_EQ(d.rms, again.rms);
  EXPECT_EQ(d.hausdorff, again.hausdorff);
}

TEST(SurfaceDistance, FarSurfacesAreMeasuredExactly) {
  // Half the box apart: the samples' known bounds send them to the coarse grids, which must give
  // the same exact nearest faces as the fine one.
  const Mesh a = square(20, 0.5), ref = square(17, 0);
  const auto d = surface_distance(a, ref);
  EXPECT_NEAR(d.hausdorff, 0.5 / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(d.rms, 0.5 / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(d.rms_from_reference, 0.5 / std::sqrt(2.0), 1e-12);
}

TEST(SurfaceDistance, BudgetSamplesAnAreaWeightedSubset) {
  // 10,000 and 20,000 faces against a target of 5,000 per direction: each direction samples its
  // vertices and about 5,000 face centroids instead of one per face.
  const Mesh half = square(100, 0, true), full = square(100, 0);
  const auto d = surface_distance(half, full, 5000);
  const std::size_t vertices = 101 * 101;
  EXPECT_GT(d.samples, 2 * vertices + 2 * 4990);
  EXPECT_LT(d.samples, 2 * vertices + 2 * 5010);
  EXPECT_NEAR(d.hausdorff_to_reference, 0, 1e-12);
  EXPECT_NEAR(d.hausdorff_from_reference, 0.5 / std::sqrt(2.0), 1e-9);  // a vertex on the far edge
  const double rms_abs = std::sqrt(0.5 * (0.5 * 0.5 / 3));
  EXPECT_NEAR(d.rms_from_reference, rms_abs / std::sqrt(2.0), 2e-3);
  const auto again = surface_distance(half, full, 5000);
  EXPECT_EQ(d.rms, again.rms);
  EXPECT_EQ(d.samples, again.samples);
}

TEST(SurfaceDistance, SliverReferenceIsMeasured) {
  // Two triangles 1e-9 wide along the box's diagonal: sized by area alone, the grid's voxels
  // would be so small that each sliver is listed in millions of them; their perimeter floors
  // the voxel edge (voxel_grid.hpp). A sliver also needs care in the closest point (a point on
  // one came out 0.13 away: point_distance.cpp).
  const Mesh slivers = meshcast::testing::diagonal_slivers();
  const auto d_self = surface_distance(slivers, slivers);
  EXPECT_NEAR(d_self.hausdorff, 0, 1e-9);
  // The square at height 0.5 is farthest from the diagonal at its corners (1, 0) and (0, 1):
  // sqrt(0.5) from (0.5, 0.5, 0.5), over the slivers' diagonal sqrt(3).
  const auto d_square = surface_distance(square(4, 0.5), slivers);
  EXPECT_NEAR(d_square.hausdorff_to_reference, std::sqrt(0.5) / std::sqrt(3.0), 1e-6);
}

TEST(SurfaceDistance, NamesTheFacesFartherThanALimit) {
  const Mesh half = square(10, 0, true), full = square(10, 0);
  meshcast::geometry::FarFaces far;
  // 0.25, as a share of the full square's diagonal: its faces beyond x = 0.75 lie that far from the half.
  far.limit = 0.25 / std::sqrt(2.0);
  const auto d = surface_distance(half, full, 50000, &far);
  EXPECT_GT(d.hausdorff_from_reference, far.limit);
  EXPECT_TRUE(far.of_mesh.empty());  // the half lies on the full square
  std::vector<int> seen(full.n_faces(), 0);
  for (const auto& f : far.of_reference) {
    ++seen[f.face.idx()];
    EXPECT_TRUE(f.nearest.is_valid() && std::size_t(f.nearest.idx()) < half.n_faces());
  }
  for (auto f : full.faces()) {
    double lo = 1, hi = 0;
    for (auto v : full.fv_range(f)) {
      lo = std::min(lo, full.point(v)[0]);
      hi = std::max(hi, full.point(v)[0]);
    }
    EXPECT_LE(seen[f.idx()], 1);  // each face once
    // Every sample beyond the limit: listed; none: not listed.
    if (lo >= 0.8) {
      EXPECT_EQ(seen[f.idx()], 1) << "x from " << lo;
    }
    if (hi <= 0.7) {
      EXPECT_EQ(seen[f.idx()], 0) << "x to " << hi;
    }
  }

  meshcast::geometry::FarFaces swapped;
  swapped.limit = 0.25 / meshcast::geometry::bounding_diagonal(half);  // the same distance, 0.25
  surface_distance(full, half, 50000, &swapped);
  EXPECT_EQ(swapped.of_mesh.size(), far.of_reference.size());
  EXPECT_TRUE(swapped.of_reference.empty());
}
