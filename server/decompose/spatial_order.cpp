#include "server/decompose/spatial_order.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <vector>

#include "common/morton.hpp"

namespace meshcast::server {

using geometry::Mesh;

namespace {

// Fills *out in Morton order; false if the order cannot be built (out is then to be discarded).
bool order_into(const Mesh& mesh, Mesh* out) {
  const auto n = mesh.n_vertices();
  if (n == 0) return false;
  Mesh::Point lo = mesh.point(Mesh::VertexHandle(0)), hi = lo;
  for (auto v : mesh.vertices()) {
    lo.minimize(mesh.point(v));
    hi.maximize(mesh.point(v));
  }
  const double extent = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
  const double scale = extent > 0 ? double(geometry::kMortonMaxCell) / extent : 0.0;
  std::vector<std::uint64_t> code(n);
  for (auto v : mesh.vertices()) {
    std::uint64_t c = 0;
    for (int a = 0; a < 3; ++a)
      c |= geometry::spread_bits(static_cast<std::uint64_t>((mesh.point(v)[a] - lo[a]) * scale)) << a;
    code[static_cast<std::size_t>(v.idx())] = c;
  }
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return code[a] < code[b]; });
  std::vector<std::uint32_t> rank(n);
  for (std::uint32_t i = 0; i < n; ++i) rank[order[i]] = i;

  // Faces by their lowest new vertex index: they follow the vertices along the curve.
  struct Face {
    std::uint32_t key;
    std::uint32_t v[3];
  };
  std::vector<Face> faces;
  faces.reserve(mesh.n_faces());
  for (auto f : mesh.faces()) {
    Face face{};
    int i = 0;
    for (auto v : mesh.fv_range(f)) face.v[i++] = rank[static_cast<std::size_t>(v.idx())];
    if (i != 3) return false;
    face.key = std::min({face.v[0], face.v[1], face.v[2]});
    faces.push_back(face);
  }
  std::stable_sort(faces.begin(), faces.end(), [](const Face& a, const Face& b) { return a.key < b.key; });

  out->reserve(n, mesh.n_edges(), mesh.n_faces());
  for (auto i : order) out->add_vertex(mesh.point(Mesh::VertexHandle(static_cast<int>(i))));
  for (const auto& face : faces) {
    const Mesh::VertexHandle a(static_cast<int>(face.v[0])), b(static_cast<int>(face.v[1])),
        c(static_cast<int>(face.v[2]));
    if (!out->add_face(a, b, c).is_valid()) return false;
  }
  return true;
}

}  // namespace

// One return of one named mesh: OpenMesh's meshes have no move constructor, so returning
// anything else would copy the result once more.
Mesh spatially_ordered(const Mesh& mesh) {
  Mesh out;
  if (!order_into(mesh, &out)) out = mesh;
  return out;
}

}  // namespace meshcast::server
