#include "common/base_mesh.hpp"

#include "common/openmesh_quiet.hpp"

namespace meshcast::geometry {

Mesh to_mesh(const proto::BaseMesh& base, const proto::Quantizer& quantizer, std::size_t* rejected) {
  const OpenMeshQuiet quiet;  // faces OpenMesh refuses are counted, not one stderr line each
  Mesh mesh;
  std::vector<Mesh::VertexHandle> vertices;
  vertices.reserve(base.positions.size());
  for (std::size_t i = 0; i < base.positions.size(); ++i) {
    const auto p = quantizer.dequantize(base.positions[i]);
    auto v = mesh.add_vertex(Point(p[0], p[1], p[2]));
    mesh.status(v).set_feature(i < base.feature_vertex.size() && base.feature_vertex[i]);
    vertices.push_back(v);
  }
  std::size_t skipped = 0;
  for (const auto& f : base.faces) {
    if (f[0] >= vertices.size() || f[1] >= vertices.size() || f[2] >= vertices.size() || f[0] == f[1] ||
        f[1] == f[2] || f[0] == f[2]) {
      ++skipped;
      continue;
    }
    if (!mesh.add_face(vertices[f[0]], vertices[f[1]], vertices[f[2]]).is_valid()) ++skipped;
  }
  for (const auto& e : base.feature_edges) {
    if (e[0] >= vertices.size() || e[1] >= vertices.size()) continue;
    auto h = mesh.find_halfedge(vertices[e[0]], vertices[e[1]]);
    if (h.is_valid()) mesh.status(mesh.edge_handle(h)).set_feature(true);
  }
  if (rejected) *rejected = skipped;
  mesh.update_face_normals();
  return mesh;
}

proto::BaseMesh to_base_mesh(const Mesh& mesh, const proto::Quantizer& quantizer) {
  proto::BaseMesh base;
  base.positions.reserve(mesh.n_vertices());
  base.feature_vertex.reserve(mesh.n_vertices());
  for (auto v : mesh.vertices()) {
    const auto& p = mesh.point(v);
    base.positions.push_back(quantizer.quantize({p[0], p[1], p[2]}));
    base.feature_vertex.push_back(mesh.status(v).feature());
  }
  base.faces.reserve(mesh.n_faces());
  for (auto f : mesh.faces()) {
    proto::Face face{};
    int i = 0;
    for (auto v : mesh.fv_range(f)) face[i++] = static_cast<std::uint32_t>(v.idx());
    base.faces.push_back(face);
  }
  for (auto e : mesh.edges()) {
    if (!mesh.status(e).feature()) continue;
    auto h = mesh.halfedge_handle(e, 0);
    base.feature_edges.push_back({static_cast<std::uint32_t>(mesh.from_vertex_handle(h).idx()),
                                  static_cast<std::uint32_t>(mesh.to_vertex_handle(h).idx())});
  }
  return base;
}

}  // namespace meshcast::geometry
