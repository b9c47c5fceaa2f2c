// Guards the fold repair (client/fold_repair): a folded flap is re-triangulated flat in place;
// ridges, feature edges and patches that do not project one-to-one are left alone.
#include "client/fold_repair.hpp"

#include <gtest/gtest.h>

#include <OpenMesh/Tools/Utils/MeshCheckerT.hh>
#include <cmath>
#include <functional>
#include <sstream>

#include "common/voxel_grid.hpp"

using namespace meshcast;
using client::plan_unfolding;
using client::rewire;
using geometry::Mesh;
using geometry::Point;

namespace {

// An n × n grid of unit squares, each cut along the same diagonal; `height` lifts each point.
Mesh grid(int n, const std::function<double(double, double)>& height) {
  Mesh mesh;
  std::vector<Mesh::VertexHandle> v;
  for (int y = 0; y <= n; ++y)
    for (int x = 0; x <= n; ++x) v.push_back(mesh.add_vertex(Point(x, y, height(x, y))));
  auto at = [&](int x, int y) { return v[static_cast<std::size_t>(y * (n + 1) + x)]; };
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      mesh.add_face(at(x, y), at(x + 1, y), at(x + 1, y + 1));
      mesh.add_face(at(x, y), at(x + 1, y + 1), at(x, y + 1));
    }
  mesh.request_face_normals();
  mesh.update_face_normals();
  return mesh;
}

bool valid(const Mesh& mesh) {
  std::ostringstream sink;
  return OpenMesh::Utils::MeshCheckerT<Mesh>(mesh).check(OpenMesh::Utils::MeshCheckerT<Mesh>::CHECK_ALL, sink);
}

Point normal(const Mesh& mesh, Mesh::FaceHandle f) {
  const auto c = geometry::face_corners(mesh, f);
  const Point n = (mesh.point(c[1]) - mesh.point(c[0])) % (mesh.point(c[2]) - mesh.point(c[0]));
  return n / n.norm();
}

// The edge whose two faces meet most sharply.
Mesh::EdgeHandle sharpest_edge(const Mesh& mesh, double* cos = nullptr) {
  Mesh::EdgeHandle best;
  double lowest = 2;
  for (auto e : mesh.edges()) {
    if (mesh.is_boundary(e)) continue;
    const auto h = mesh.halfedge_handle(e, 0);
    const double c = normal(mesh, mesh.face_handle(h)) | normal(mesh, mesh.opposite_face_handle(h));
    if (c < lowest) {
      lowest = c;
      best = e;
    }
  }
  if (cos) *cos = lowest;
  return best;
}

// A flat grid with one vertex pushed across its neighbour: three of its faces lie upside down.
Mesh folded_grid() {
  Mesh mesh = grid(10, [](double, double) { return 0.0; });
  const auto v = Mesh::VertexHandle(5 * 11 + 5);  // (5, 5)
  mesh.set_point(v, Point(6.6, 5.3, 0.05));
  mesh.update_face_normals();
  return mesh;
}

}  // namespace

TEST(FoldRepair, AFoldedFlapIsLaidFlatInPlace) {
  Mesh mesh = folded_grid();
  double cos = 0;
  const auto fold = sharpest_edge(mesh, &cos);
  ASSERT_LT(cos, -0.5) << "the test mesh must be folded";
  const std::size_t vertices = mesh.n_vertices(), faces = mesh.n_faces(), edges = mesh.n_edges();
  const auto plan = plan_unfolding(mesh, fold);
  ASSERT_TRUE(plan.has_value());
  EXPECT_EQ(plan->faces.size(), plan->triangles.size());
  rewire(mesh, *plan);
  EXPECT_TRUE(valid(mesh));
  EXPECT_EQ(mesh.n_vertices(), vertices);
  EXPECT_EQ(mesh.n_faces(), faces);
  EXPECT_EQ(mesh.n_edges(), edges);
  for (auto f : mesh.faces()) EXPECT_GT(normal(mesh, f)[2], 0.9) << "face " << f.idx() << " still folded";
  sharpest_edge(mesh, &cos);
  EXPECT_GT(cos, 0.9);
}

TEST(FoldRepair, ACurvedPatchIsNoFold) {
  // A bowl over a sheared grid whose diagonals are the long ones: re-triangulated in
  // projection its creases would be milder, but no face stands steeply on its plane.
  Mesh mesh;
  std::vector<Mesh::VertexHandle> v;
  for (int y = 0; y <= 10; ++y)
    for (int x = 0; x <= 10; ++x) {
      const double px = x + 0.5 * y - 7.5, py = y - 5.0;
      v.push_back(mesh.add_vertex(Point(px, py, 0.05 * (px * px + py * py))));
    }
  auto at = [&](int x, int y) { return v[static_cast<std::size_t>(y * 11 + x)]; };
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 10; ++x) {
      mesh.add_face(at(x, y), at(x + 1, y), at(x + 1, y + 1));
      mesh.add_face(at(x, y), at(x + 1, y + 1), at(x, y + 1));
    }
  const auto h = mesh.find_halfedge(at(5, 5), at(6, 6));
  ASSERT_TRUE(h.is_valid());
  EXPECT_FALSE(plan_unfolding(mesh, mesh.edge_handle(h)).has_value());
}

TEST(FoldRepair, FeatureEdgesAreNeverReplaced) {
  Mesh mesh = folded_grid();
  for (auto e : mesh.edges()) mesh.status(e).set_feature(true);
  EXPECT_FALSE(plan_unfolding(mesh, sharpest_edge(mesh)).has_value());
}

TEST(FoldRepair, APatchOnTheMeshBoundaryIsLeftAlone) {
  // The same fold, one square from the grid's edge: every patch around it reaches the boundary.
  Mesh mesh = grid(3, [](double, double) { return 0.0; });
  mesh.set_point(Mesh::VertexHandle(1 * 4 + 1), Point(2.6, 1.3, 0.05));
  mesh.update_face_normals();
  double cos = 0;
  const auto fold = sharpest_edge(mesh, &cos);
  ASSERT_LT(cos, -0.5);
  EXPECT_FALSE(plan_unfolding(mesh, fold).has_value());
}

TEST(FoldRepair, AVertexOnAHoleKeepsItsBoundaryHalfedge) {
  // A hole where (5, 5)'s faces were, and the fold at (7, 5), pushed past (8, 5): the patch
  // around (7, 5) and (8, 5) has (6, 5), on the hole, on its loop.
  Mesh mesh = grid(10, [](double, double) { return 0.0; });
  auto at = [&](double x, double y) -> Mesh::VertexHandle {
    for (auto v : mesh.vertices())
      if (mesh.point(v)[0] == x && mesh.point(v)[1] == y) return v;
    return Mesh::VertexHandle();
  };
  std::vector<Mesh::FaceHandle> hole(mesh.vf_range(at(5, 5)).begin(), mesh.vf_range(at(5, 5)).end());
  for (auto f : hole) mesh.delete_face(f, true);
  mesh.garbage_collection();
  const auto from = at(7, 5), to = at(8, 5);
  mesh.set_point(from, Point(8.6, 5.3, 0.05));
  mesh.update_face_normals();
  ASSERT_TRUE(mesh.is_boundary(at(6, 5)));
  const auto plan = plan_unfolding(mesh, mesh.edge_handle(mesh.find_halfedge(from, to)));
  ASSERT_TRUE(plan.has_value());
  rewire(mesh, *plan);
  EXPECT_TRUE(valid(mesh));
  EXPECT_TRUE(mesh.is_boundary(at(6, 5)));
  for (auto f : mesh.faces()) EXPECT_GT(normal(mesh, f)[2], 0.9) << "face " << f.idx() << " still folded";
}

TEST(FoldRepair, AClosedMeshSmallerThanTwoRingsIsNoDisk) {
  // A tetrahedron: the faces around any edge's ends are the whole surface, with no boundary.
  Mesh mesh;
  const auto a = mesh.add_vertex(Point(0, 0, 0)), b = mesh.add_vertex(Point(1, 0, 0)),
             c = mesh.add_vertex(Point(0, 1, 0)), d = mesh.add_vertex(Point(0, 0, 1));
  mesh.add_face(a, c, b);
  mesh.add_face(a, b, d);
  mesh.add_face(b, c, d);
  mesh.add_face(c, a, d);
  for (auto e : mesh.edges()) EXPECT_FALSE(plan_unfolding(mesh, e).has_value());
}
