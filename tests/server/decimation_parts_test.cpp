// Guards two parts of the decimater that must change speed and nothing else: the spatial
// reordering of the input (same surface, same orientation) and the vertex heap (same pops).
#include <gtest/gtest.h>

#include <array>
#include <random>
#include <set>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "common/mesh_io.hpp"
#include "server/decompose/spatial_order.hpp"
#include "server/decompose/vertex_heap.hpp"

namespace {

using meshcast::geometry::Mesh;
using meshcast::server::spatially_ordered;
using meshcast::server::VertexHeap;

using Corner = std::array<double, 3>;
using Face = std::array<Corner, 3>;

// A face by its corner positions, rotated to start at the smallest: orientation is kept.
std::multiset<Face> faces_of(const Mesh& mesh) {
  std::multiset<Face> out;
  for (auto f : mesh.faces()) {
    Face face;
    int i = 0;
    for (auto v : mesh.fv_range(f)) {
      const auto& p = mesh.point(v);
      face[static_cast<std::size_t>(i++)] = {p[0], p[1], p[2]};
    }
    std::size_t first = 0;
    for (std::size_t k = 1; k < 3; ++k)
      if (face[k] < face[first]) first = k;
    out.insert({face[first], face[(first + 1) % 3], face[(first + 2) % 3]});
  }
  return out;
}

// Sum over faces of the spread of their vertex indices: small when neighbours are stored close.
double mean_index_spread(const Mesh& mesh) {
  double sum = 0;
  for (auto f : mesh.faces()) {
    int lo = 1 << 30, hi = -1;
    for (auto v : mesh.fv_range(f)) {
      lo = std::min(lo, v.idx());
      hi = std::max(hi, v.idx());
    }
    sum += hi - lo;
  }
  return sum / double(mesh.n_faces());
}

class SpatialOrder : public ::testing::TestWithParam<std::string> {};

TEST_P(SpatialOrder, KeepsEveryVertexAndOrientedFace) {
  auto loaded = meshcast::geometry::read_mesh(std::string(MESHCAST_TEST_DATA) + "/" + GetParam());
  ASSERT_TRUE(loaded.ok()) << loaded.error;
  const Mesh& input = loaded.mesh;
  const Mesh ordered = spatially_ordered(input);
  ASSERT_EQ(ordered.n_vertices(), input.n_vertices());
  ASSERT_EQ(ordered.n_faces(), input.n_faces());
  ASSERT_EQ(ordered.n_edges(), input.n_edges());
  std::multiset<Corner> a, b;
  for (auto v : input.vertices()) a.insert({input.point(v)[0], input.point(v)[1], input.point(v)[2]});
  for (auto v : ordered.vertices()) b.insert({ordered.point(v)[0], ordered.point(v)[1], ordered.point(v)[2]});
  EXPECT_EQ(a, b);
  EXPECT_EQ(faces_of(input), faces_of(ordered));
  std::size_t boundary_in = 0, boundary_out = 0;
  for (auto e : input.edges()) boundary_in += input.is_boundary(e);
  for (auto e : ordered.edges()) boundary_out += ordered.is_boundary(e);
  EXPECT_EQ(boundary_in, boundary_out);
  std::printf("%s: mean vertex-index spread per face %.0f -> %.0f\n", GetParam().c_str(), mean_index_spread(input),
              mean_index_spread(ordered));
}

// fandisk is closed, mech-holes-shark has boundaries, elephant is a scan.
INSTANTIATE_TEST_SUITE_P(Models, SpatialOrder,
                         ::testing::Values("fandisk.off", "mech-holes-shark.off", "elephant.off"));

TEST(VertexHeap, PopsInKeyThenIndexOrderUnderRandomUpdates) {
  constexpr int kVertices = 500;
  VertexHeap heap(kVertices);
  std::set<std::pair<float, int>> reference;
  std::vector<float> key(kVertices, -1);
  std::mt19937 random(7);
  std::uniform_int_distribution<int> vertex(0, kVertices - 1), op(0, 9);
  std::uniform_int_distribution<int> value(0, 50);  // few distinct keys: many ties
  for (int step = 0; step < 20000; ++step) {
    const int v = vertex(random), o = op(random);
    if (o < 6) {
      const float k = float(value(random));
      if (key[static_cast<std::size_t>(v)] >= 0) reference.erase({key[static_cast<std::size_t>(v)], v});
      key[static_cast<std::size_t>(v)] = k;
      reference.insert({k, v});
      heap.set(v, k);
    } else if (o < 8) {
      if (key[static_cast<std::size_t>(v)] >= 0) reference.erase({key[static_cast<std::size_t>(v)], v});
      key[static_cast<std::size_t>(v)] = -1;
      heap.remove(v);
    } else if (!reference.empty()) {
      ASSERT_FALSE(heap.empty());
      const auto [k, first] = *reference.begin();
      ASSERT_EQ(heap.front(), first) << "step " << step;
      reference.erase(reference.begin());
      key[static_cast<std::size_t>(first)] = -1;
      heap.pop_front();
    }
    ASSERT_EQ(heap.contains(v), key[static_cast<std::size_t>(v)] >= 0);
  }
  while (!reference.empty()) {
    ASSERT_EQ(heap.front(), reference.begin()->second);
    reference.erase(reference.begin());
    heap.pop_front();
  }
  EXPECT_TRUE(heap.empty());
}

}  // namespace
