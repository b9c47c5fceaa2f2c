// Guards surface_distance's grid levels: the fine grid takes the perimeter floor (slivers), a
// query is exact at every level its bound picks, and builds that level only.
#include "common/grid_levels.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "../support/diagonal_slivers.hpp"

namespace {

using meshcast::geometry::GridLevels;
using meshcast::geometry::Mesh;
using meshcast::geometry::Point;
using meshcast::geometry::VoxelGrid;

meshcast::proto::Box box(double lo, double hi) {
  meshcast::proto::Box b;
  b.min = {lo, lo, lo};
  b.max = {hi, hi, hi};
  return b;
}

TEST(GridLevels, SliversTakeThePerimeterFloor) {
  // By area alone (2e-9 in all) the voxel edge would be about 1e-4, and each sliver, 1.7 long,
  // listed in some 10^8 voxels; the perimeter (about 6.9) floors it at P / (4 · 8 · 2 faces).
  const Mesh slivers = meshcast::testing::diagonal_slivers();
  const auto size = meshcast::geometry::surface_size(slivers);
  const double floor = size.perimeter / (VoxelGrid::kSideVoxelsPerFace * GridLevels::kFiner * slivers.n_faces());
  // Checked before the grid is built: without the floor, building it would not end in any time.
  ASSERT_GE(GridLevels::fine_cell_size(box(0, 1), slivers), floor * (1 - 1e-12));
  const GridLevels levels(box(0, 1), slivers);
  EXPECT_EQ(levels.finest().cell_size(), GridLevels::fine_cell_size(box(0, 1), slivers));
  EXPECT_LT(levels.finest().entries(), 200u);
}

// A wavy 20 x 20 patch.
Mesh wavy_patch() {
  Mesh mesh;
  constexpr int n = 20;
  std::vector<Mesh::VertexHandle> v;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const double x = double(i) / n, y = double(j) / n;
      v.push_back(mesh.add_vertex(Point(x, y, 0.1 * std::sin(5 * x + 3 * y))));
    }
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i;
      mesh.add_face(v[a], v[a + 1], v[a + n + 2]);
      mesh.add_face(v[a], v[a + n + 2], v[a + n + 1]);
    }
  return mesh;
}

TEST(GridLevels, EveryLevelGivesTheExactNearestFace) {
  // In a box five times its size: far points pick coarse levels.
  const Mesh mesh = wavy_patch();
  GridLevels levels(box(-2, 3), mesh);
  ASSERT_GT(levels.levels(), 3);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-2, 3);
  for (int i = 0; i < 300; ++i) {
    const Point p(u(rng), u(rng), u(rng));
    const auto finest = levels.nearest(p, 0);  // a bound of 0 keeps the finest grid
    ASSERT_TRUE(finest);
    const double d = std::sqrt(finest->squared_distance);
    for (const double bound : {d, 2 * d + 0.1, 10 * d + 1, std::numeric_limits<double>::infinity()}) {
      const auto hit = levels.nearest(p, bound);
      ASSERT_TRUE(hit);
      EXPECT_EQ(hit->squared_distance, finest->squared_distance) << "point " << i << " bound " << bound;
      EXPECT_EQ(hit->face, finest->face);
    }
  }
}

// Each level lists every face: a query with no bound builds the coarsest, not those between.
TEST(GridLevels, AQueryBuildsOnlyTheLevelItUses) {
  const Mesh mesh = wavy_patch();
  GridLevels levels(box(-2, 3), mesh);
  ASSERT_GT(levels.levels(), 3);
  EXPECT_EQ(levels.levels_built(), 1);
  ASSERT_TRUE(levels.nearest(Point(0.5, 0.5, 2), std::numeric_limits<double>::infinity()));
  EXPECT_EQ(levels.levels_built(), 2);
  ASSERT_TRUE(levels.nearest(Point(0.5, 0.5, 0.2), 0));
  EXPECT_EQ(levels.levels_built(), 2);
}

}  // namespace
