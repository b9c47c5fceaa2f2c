// Guards the voxel grid: exact nearest face and nearest feature edge against brute force, incremental add/remove, the
// resolution rule.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "common/point_distance.hpp"
#include "common/triangle_box.hpp"
#include "common/voxel_grid.hpp"

using meshcast::geometry::closest_point_on_segment;
using meshcast::geometry::closest_point_on_triangle;
using meshcast::geometry::face_corners;
using meshcast::geometry::Mesh;
using meshcast::geometry::Point;
using meshcast::geometry::VoxelGrid;

namespace {

// A wavy height field over [0,1]², n×n quads, with every few edges tagged as feature.
Mesh height_field(int n) {
  Mesh mesh;
  std::vector<Mesh::VertexHandle> v;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const double x = double(i) / n, y = double(j) / n;
      v.push_back(mesh.add_vertex(Point(x, y, 0.15 * std::sin(6 * x) * std::cos(4 * y))));
    }
  auto at = [&](int i, int j) { return v[j * (n + 1) + i]; };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      mesh.add_face(at(i, j), at(i + 1, j), at(i + 1, j + 1));
      mesh.add_face(at(i, j), at(i + 1, j + 1), at(i, j + 1));
    }
  int k = 0;
  for (auto e : mesh.edges()) mesh.status(e).set_feature(++k % 17 == 0);
  return mesh;
}

meshcast::proto::Box unit_box() {
  meshcast::proto::Box box;
  box.min = {-0.01, -0.01, -0.2};
  box.max = {1.01, 1.01, 0.2};
  return box;
}

double brute_face(const Mesh& mesh, const Point& p, const std::vector<bool>* present = nullptr) {
  double best = std::numeric_limits<double>::infinity();
  for (auto f : mesh.faces()) {
    if (present && !(*present)[f.idx()]) continue;
    const auto c = face_corners(mesh, f);
    best = std::min(
        best, closest_point_on_triangle(p, mesh.point(c[0]), mesh.point(c[1]), mesh.point(c[2])).squared_distance);
  }
  return best;
}

double brute_feature(const Mesh& mesh, const Point& p) {
  double best = std::numeric_limits<double>::infinity();
  for (auto e : mesh.edges()) {
    if (!mesh.status(e).feature()) continue;
    const auto h = mesh.halfedge_handle(e, 0);
    best = std::min(best, closest_point_on_segment(p, mesh.point(mesh.from_vertex_handle(h)),
                                                   mesh.point(mesh.to_vertex_handle(h))).squared_distance);
  }
  return best;
}

}  // namespace

TEST(VoxelGrid, NearestFaceMatchesBruteForce) {
  const Mesh mesh = height_field(30);
  for (double cell : {0.013, 0.05, 0.3}) {
    VoxelGrid grid(unit_box(), cell);
    grid.add_all(mesh);
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> u(-0.3, 1.3);
    for (int i = 0; i < 2000; ++i) {
      // Points near the surface, far from it and outside the grid's box.
      const Point p(u(rng), u(rng), (i % 3 == 0 ? 0.02 : 0.6) * u(rng));
      const auto hit = grid.nearest_face(mesh, p);
      ASSERT_TRUE(hit);
      ASSERT_DOUBLE_EQ(hit->squared_distance, brute_face(mesh, p)) << "cell " << cell << " point " << i;
    }
  }
}

// The engine's cap on the lists (rebuild_engine.cpp): coarsening re-lists every face, fewer
// times, and the queries stay exact, down to one voxel for the whole box.
TEST(VoxelGrid, CoarsenKeepsTheQueryExact) {
  const Mesh mesh = height_field(30);
  VoxelGrid grid(unit_box(), 0.013);
  grid.add_all(mesh);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-0.3, 1.3);
  std::size_t entries = grid.entries(), steps = 0;
  while (grid.coarsen(mesh)) {
    ++steps;
    EXPECT_LE(grid.entries(), entries);
    entries = grid.entries();
    for (int i = 0; i < 200; ++i) {
      const Point p(u(rng), u(rng), 0.6 * u(rng));
      const auto hit = grid.nearest_face(mesh, p);
      ASSERT_TRUE(hit);
      ASSERT_DOUBLE_EQ(hit->squared_distance, brute_face(mesh, p)) << "step " << steps << " point " << i;
    }
  }
  EXPECT_GE(steps, 6u);
  EXPECT_EQ(grid.entries(), mesh.n_faces());  // one voxel lists every face once
}

TEST(VoxelGrid, EveryFaceIsListedWhereItLies) {
  const Mesh mesh = height_field(20);
  VoxelGrid grid(unit_box(), 0.02);
  grid.add_all(mesh);
  for (auto f : mesh.faces()) {
    const auto c = face_corners(mesh, f);
    const Point centroid = (mesh.point(c[0]) + mesh.point(c[1]) + mesh.point(c[2])) / 3;
    const auto listed = grid.faces_at(centroid);
    EXPECT_NE(std::find(listed.begin(), listed.end(), std::uint32_t(f.idx())), listed.end());
  }
  // A face spanning several voxels is listed more than once, never fewer times than the faces.
  EXPECT_GT(grid.entries(), mesh.n_faces());
}

// Each voxel path of add (one voxel, one column, one layer by the 2D test, the 3D test) lists a
// triangle in every voxel it meets and in none it clearly misses, for general, axis-aligned and
// degenerate triangles of every size.
TEST(VoxelGrid, TriangleIsListedExactlyWhereItMeetsAVoxel) {
  meshcast::proto::Box box;
  box.max = {1, 1, 1};
  const double cell = 0.1;
  const double pad = std::sqrt(3.0) * 1e-6;  // as VoxelGrid pads the box
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(0.05, 0.95);
  std::normal_distribution<double> n(0, 1);
  int inside = 0, outside = 0;
  for (int t = 0; t < 400; ++t) {
    const double size = std::pow(10.0, -2 + 2 * (t % 10) / 10.0);  // 0.01 .. 0.6
    const Point a(u(rng), u(rng), u(rng));
    Point b = a + size * Point(n(rng), n(rng), n(rng)), c = a + size * Point(n(rng), n(rng), n(rng));
    if (t % 4 == 1) b[2] = c[2] = a[2];                  // flat in z: spans x and y only
    if (t % 4 == 2) b[0] = c[0] = a[0];                  // flat in x
    if (t % 8 == 3) c = a + 0.37 * (b - a);              // collinear
    for (Point* p : {&b, &c})
      for (int i = 0; i < 3; ++i) (*p)[i] = std::clamp((*p)[i], 0.0, 1.0);
    VoxelGrid grid(box, cell);
    grid.add(0, a, b, c);
    const auto dims = grid.dims();
    for (int z = 0; z < dims[2]; ++z)
      for (int y = 0; y < dims[1]; ++y)
        for (int x = 0; x < dims[0]; ++x) {
          const Point center(-pad + (x + 0.5) * cell, -pad + (y + 0.5) * cell, -pad + (z + 0.5) * cell);
          const bool listed = !grid.faces_at(center).empty();
          const Point shrunk = Point(1, 1, 1) * (0.5 * cell * (1 - 1e-6));
          const Point grown = Point(1, 1, 1) * (0.5 * cell * (1 + 1e-6));
          if (meshcast::geometry::triangle_box_overlap(center, shrunk, a, b, c)) {
            ASSERT_TRUE(listed) << t << " voxel " << x << " " << y << " " << z;
            ++inside;
          } else if (!meshcast::geometry::triangle_box_overlap(center, grown, a, b, c)) {
            ASSERT_FALSE(listed) << t << " voxel " << x << " " << y << " " << z;
            ++outside;
          }
        }
    grid.remove(0, a, b, c);
    ASSERT_EQ(grid.entries(), 0u);
  }
  EXPECT_GT(inside, 400);
  EXPECT_GT(outside, 400);
}

TEST(VoxelGrid, AddAndRemoveKeepTheQueryExact) {
  const Mesh mesh = height_field(25);
  VoxelGrid grid(unit_box(), 0.04);
  grid.add_all(mesh);
  std::vector<bool> present(mesh.n_faces(), true);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(0, 1);
  // Remove two thirds at random, re-add some, then check against brute force over what is left.
  for (auto f : mesh.faces())
    if (u(rng) < 0.66) {
      grid.remove(mesh, f);
      present[f.idx()] = false;
    }
  for (auto f : mesh.faces())
    if (!present[f.idx()] && u(rng) < 0.2) {
      grid.add(mesh, f);
      present[f.idx()] = true;
    }
  for (int i = 0; i < 2000; ++i) {
    const Point p(u(rng), u(rng), 0.1 * u(rng));
    const auto hit = grid.nearest_face(mesh, p);
    ASSERT_TRUE(hit);
    ASSERT_TRUE(present[hit->face.idx()]);
    ASSERT_DOUBLE_EQ(hit->squared_distance, brute_face(mesh, p, &present));
  }
  for (auto f : mesh.faces())
    if (present[f.idx()]) grid.remove(mesh, f);
  EXPECT_EQ(grid.entries(), 0u);
  EXPECT_FALSE(grid.nearest_face(mesh, Point(0.5, 0.5, 0)));
}

// fill lists each face where add_all does, in the same order, and leaves lists that add and
// remove go on updating.
TEST(VoxelGrid, FillListsWhatAddAllLists) {
  const Mesh mesh = height_field(25);
  VoxelGrid added(unit_box(), 0.013), filled(unit_box(), 0.013);
  added.add_all(mesh);
  filled.fill(mesh);
  EXPECT_EQ(filled.entries(), added.entries());
  const double h = added.cell_size();
  for (double x = -0.01 + h / 2; x < 1.01; x += h)
    for (double y = -0.01 + h / 2; y < 1.01; y += h)
      for (double z = -0.2 + h / 2; z < 0.2; z += h)
        ASSERT_EQ(filled.faces_at(Point(x, y, z)), added.faces_at(Point(x, y, z)));
  std::vector<bool> present(mesh.n_faces(), true);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(0, 1);
  for (auto f : mesh.faces())
    if (u(rng) < 0.5) {
      filled.remove(mesh, f);
      present[f.idx()] = false;
    }
  for (int i = 0; i < 500; ++i) {
    const Point p(u(rng), u(rng), 0.1 * u(rng));
    const auto hit = filled.nearest_face(mesh, p);
    ASSERT_TRUE(hit);
    ASSERT_DOUBLE_EQ(hit->squared_distance, brute_face(mesh, p, &present));
  }
  for (auto f : mesh.faces())
    if (present[f.idx()]) filled.remove(mesh, f);
  EXPECT_EQ(filled.entries(), 0u);
}

// move() updates only the voxels that differ; the lists must end as a fresh add would leave them.
TEST(VoxelGrid, MoveListsTheFaceExactlyWhereItNowLies) {
  VoxelGrid grid(unit_box(), 0.05);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  auto corner_near = [&](const Point& o, double r) {
    return o + Point(r * (u(rng) - 0.5), r * (u(rng) - 0.5), r * (u(rng) - 0.5));
  };
  std::array<Point, 3> was = {Point(0.5, 0.5, 0), Point(0.6, 0.5, 0), Point(0.5, 0.6, 0.01)};
  grid.add(0, was[0], was[1], was[2]);
  grid.add(1, Point(0.1, 0.1, 0), Point(0.9, 0.2, 0.05), Point(0.3, 0.8, -0.05));  // a bystander
  for (int step = 0; step < 300; ++step) {
    // Small moves share most voxels with the old triangle, large ones few; large triangles
    // take the grid's grouped path (more than 128 voxels in their box).
    const double r = step % 3 == 0 ? 0.8 : 0.08;
    const Point o = corner_near(was[0], 0.1);
    const std::array<Point, 3> now = {corner_near(o, r), corner_near(o, r), corner_near(o, r)};
    grid.move(0, was, now);
    VoxelGrid fresh(unit_box(), 0.05);
    fresh.add(0, now[0], now[1], now[2]);
    fresh.add(1, Point(0.1, 0.1, 0), Point(0.9, 0.2, 0.05), Point(0.3, 0.8, -0.05));
    ASSERT_EQ(grid.entries(), fresh.entries()) << "step " << step;
    const auto dims = grid.dims();
    for (int z = 0; z < dims[2]; ++z)
      for (int y = 0; y < dims[1]; ++y)
        for (int x = 0; x < dims[0]; ++x) {
          const Point center = Point(-0.01, -0.01, -0.2) + (Point(x, y, z) + Point(0.5, 0.5, 0.5)) * grid.cell_size();
          auto listed = grid.faces_at(center), expected = fresh.faces_at(center);
          std::sort(listed.begin(), listed.end());
          std::sort(expected.begin(), expected.end());
          ASSERT_EQ(listed, expected) << "step " << step << " voxel " << x << " " << y << " " << z;
        }
    was = now;
  }
}

// A small surface in a huge box (10,000 voxels a side): a query far from it tests every listed
// face instead of walking shells through millions of empty voxels, and stays exact.
TEST(VoxelGrid, FarQueryInAHugeBoxIsExactAndBounded) {
  const Mesh mesh = height_field(10);
  meshcast::proto::Box box;
  box.min = {-1e6, -1e6, -1e6};
  box.max = {1e6, 1e6, 1e6};
  VoxelGrid grid(box, 1.0, 0.0, 2000);
  ASSERT_GT(double(grid.dims()[0]) * grid.dims()[1] * grid.dims()[2], 1e11);
  grid.add_all(mesh);
  for (const Point& p : {Point(5e5, -3e5, 7e5), Point(-9e5, 9e5, -9e5), Point(0.5, 0.5, 3.0), Point(0.5, 0.5, 0)}) {
    const auto hit = grid.nearest_face(mesh, p);
    ASSERT_TRUE(hit);
    EXPECT_DOUBLE_EQ(hit->squared_distance, brute_face(mesh, p)) << p;
    const auto edge = grid.nearest_feature_edge(mesh, p);
    ASSERT_TRUE(edge);
    EXPECT_DOUBLE_EQ(edge->squared_distance, brute_feature(mesh, p)) << p;
  }
}

// Beside a fine surface, farther than the grid has listed voxels: the query visits the listed
// voxels nearest first and stops at the best face, so it tests the near side only (testing every
// listed face took meshcast-compare 11.5 s on fandisk against elephant, 1.8 s now).
TEST(VoxelGrid, FarQueryTestsTheNearSideOnly) {
  const Mesh mesh = height_field(60);  // 7,200 faces
  meshcast::proto::Box box = unit_box();
  box.max[0] = 40;
  VoxelGrid grid(box, 0.02);
  grid.add_all(mesh);
  for (const Point& p : {Point(39, 0.5, 0), Point(20, 0.9, 0.2), Point(12, 0.1, -0.2)}) {
    const std::size_t before = grid.candidates_tested();
    const auto hit = grid.nearest_face(mesh, p);
    ASSERT_TRUE(hit);
    EXPECT_DOUBLE_EQ(hit->squared_distance, brute_face(mesh, p)) << p;
    EXPECT_LT(grid.candidates_tested() - before, mesh.n_faces() / 10) << p;
    const auto edge = grid.nearest_feature_edge(mesh, p);
    ASSERT_TRUE(edge);
    EXPECT_DOUBLE_EQ(edge->squared_distance, brute_feature(mesh, p)) << p;
  }
}

// A face listed in many voxels, met by the shells and again by the ball, is tested once a query.
TEST(VoxelGrid, QueryTestsEachFaceOnce) {
  Mesh mesh;
  mesh.add_face(mesh.add_vertex(Point(-1, -1, 0)), mesh.add_vertex(Point(3, -1, 0)), mesh.add_vertex(Point(-1, 3, 0)));
  VoxelGrid grid(unit_box(), 0.1);
  grid.add_all(mesh);
  for (const double z : {0.02, 0.08, 0.15, 0.19}) {
    const std::size_t before = grid.candidates_tested();
    const auto hit = grid.nearest_face(mesh, Point(0.5, 0.5, z));
    ASSERT_TRUE(hit);
    EXPECT_NEAR(hit->squared_distance, z * z, 1e-12);
    EXPECT_EQ(grid.candidates_tested() - before, 1u) << z;
  }
}

TEST(VoxelGrid, SurfaceSizeSumsAreasAndPerimetersOfFiniteFaces) {
  Mesh mesh;
  const auto a = mesh.add_vertex(Point(0, 0, 0)), b = mesh.add_vertex(Point(3, 0, 0)),
             c = mesh.add_vertex(Point(0, 4, 0)), d = mesh.add_vertex(Point(std::nan(""), 1, 1));
  mesh.add_face(a, b, c);
  mesh.add_face(b, d, c);  // not finite: skipped
  const auto size = meshcast::geometry::surface_size(mesh);
  EXPECT_DOUBLE_EQ(size.area, 6.0);
  EXPECT_DOUBLE_EQ(size.perimeter, 12.0);
}

TEST(VoxelGrid, NearestFeatureEdgeMatchesBruteForce) {
  const Mesh mesh = height_field(30);
  VoxelGrid grid(unit_box(), 0.03);
  grid.add_all(mesh);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-0.1, 1.1);
  for (int i = 0; i < 2000; ++i) {
    const Point p(u(rng), u(rng), 0.1 * u(rng));
    const auto hit = grid.nearest_feature_edge(mesh, p);
    ASSERT_TRUE(hit);
    ASSERT_TRUE(mesh.status(mesh.edge_handle(hit->halfedge)).feature());
    // The same edge may be measured from its other end: equal up to rounding.
    ASSERT_NEAR(hit->squared_distance, brute_feature(mesh, p), 1e-15);
    ASSERT_LT((hit->point - p).sqrnorm() - hit->squared_distance, 1e-15);
  }
  Mesh plain = height_field(5);
  for (auto e : plain.edges()) plain.status(e).set_feature(false);
  VoxelGrid none(unit_box(), 0.1);
  none.add_all(plain);
  EXPECT_FALSE(none.nearest_feature_edge(plain, Point(0.5, 0.5, 0)));
}

// A point nearest to a vertex that two faces (and two feature edges) share is exactly as far
// from each: the answer is the lower id, whatever order the faces entered the voxel lists in
// (the rebuild engine batches its grid updates and relies on this).
TEST(VoxelGrid, TiesGoToTheLowerIdInAnyListOrder) {
  Mesh mesh;
  const auto o = mesh.add_vertex(Point(0, 0, 0)), x = mesh.add_vertex(Point(1, 0, 0)),
             y = mesh.add_vertex(Point(0, 1, 0)), w = mesh.add_vertex(Point(-1, 1, 0));
  const auto f0 = mesh.add_face(o, x, y), f1 = mesh.add_face(o, y, w);
  mesh.status(mesh.edge_handle(mesh.find_halfedge(o, x))).set_feature(true);
  mesh.status(mesh.edge_handle(mesh.find_halfedge(o, w))).set_feature(true);
  meshcast::proto::Box box;
  box.min = {-1, -1, -1};
  box.max = {1, 1, 1};
  // In the vertex region of o for both faces and both feature edges.
  const Point p(-0.2, -0.5, 1);
  int lowest_feature = std::numeric_limits<int>::max();
  for (auto h : mesh.halfedges())
    if (mesh.status(mesh.edge_handle(h)).feature()) lowest_feature = std::min(lowest_feature, h.idx());
  for (const bool reversed : {false, true}) {
    VoxelGrid grid(box, 4.0);  // one voxel: a single list holds both faces
    grid.add(mesh, reversed ? f1 : f0);
    grid.add(mesh, reversed ? f0 : f1);
    const auto face = grid.nearest_face(mesh, p);
    ASSERT_TRUE(face);
    EXPECT_EQ(face->face, f0) << "reversed " << reversed;
    const auto edge = grid.nearest_feature_edge(mesh, p);
    ASSERT_TRUE(edge);
    EXPECT_EQ(edge->halfedge.idx(), lowest_feature) << "reversed " << reversed;
  }
}

TEST(VoxelGrid, ResolutionRuleAndCap) {
  // h² = k · A / F: the surface of the unit cube (area 6) expecting 60000 faces.
  meshcast::proto::Box box;
  box.max = {1, 1, 1};
  const double h = VoxelGrid::cell_size_for(box, 6.0, 0, 60000);
  EXPECT_NEAR(h, std::sqrt(VoxelGrid::kFaceAreasPerVoxel * 6 / 60000), 1e-12);
  // A small surface in a large box: empty voxels cost nothing, so the rule holds (7,000³ voxels).
  EXPECT_NEAR(VoxelGrid::cell_size_for(box, 1e-6, 0, 1000), std::sqrt(VoxelGrid::kFaceAreasPerVoxel * 1e-6 / 1000),
              1e-15);
  // Slivers with next to no area: their sides floor h instead (P / h at most 4 F).
  EXPECT_NEAR(VoxelGrid::cell_size_for(box, 1e-12, 300.0, 2000), 300.0 / (VoxelGrid::kSideVoxelsPerFace * 2000), 1e-15);
  // Absurd face counts meet the ceilings: at most 2^26 voxels' worth of surface...
  EXPECT_NEAR(VoxelGrid::cell_size_for(box, 6.0, 0, 10000000000), std::sqrt(6.0 / 67108864.0), 1e-12);
  // ...and at most 2^40 voxels in the box (the voxel index's range).
  VoxelGrid grid(box, 1e-12, 0, 1000000);
  const auto d = grid.dims();
  EXPECT_LE(double(d[0]) * d[1] * d[2], 1099511627776.0);
  EXPECT_GT(grid.cell_size(), std::sqrt(VoxelGrid::kFaceAreasPerVoxel * 1e-12 / 1000000));
  // Hostile input: NaN box and zero area still give a usable grid.
  meshcast::proto::Box nan_box;
  nan_box.min = {std::nan(""), 0, 0};
  VoxelGrid odd(nan_box, 0.0, 0.0, 0);
  EXPECT_GE(odd.dims()[0], 1);
}
