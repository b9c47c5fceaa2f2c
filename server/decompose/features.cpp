#include "server/decompose/features.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace meshcast::server {

using geometry::Mesh;

namespace {

std::vector<int> valences(const Mesh& mesh) {
  std::vector<int> valence(mesh.n_vertices(), 0);
  for (auto e : mesh.edges()) {
    if (mesh.status(e).deleted() || !mesh.status(e).feature()) continue;
    const auto h = mesh.halfedge_handle(e, 0);
    ++valence[static_cast<std::size_t>(mesh.from_vertex_handle(h).idx())];
    ++valence[static_cast<std::size_t>(mesh.to_vertex_handle(h).idx())];
  }
  return valence;
}

// Walks from `start` along its feature halfedge `h` until a vertex of valence other than 2
// (or `start` again), marking the edges it crosses.
FeaturePath walk(const Mesh& mesh, const std::vector<int>& valence, Mesh::HalfedgeHandle h,
                 std::vector<char>* visited) {
  FeaturePath path;
  const auto start = mesh.from_vertex_handle(h);
  path.vertices.push_back(start.idx());
  while (true) {
    const auto e = mesh.edge_handle(h);
    (*visited)[static_cast<std::size_t>(e.idx())] = 1;
    path.boundary = path.boundary || mesh.is_boundary(e);
    const auto v = mesh.to_vertex_handle(h);
    path.vertices.push_back(v.idx());
    if (v == start) {
      path.closed = true;
      break;
    }
    if (valence[static_cast<std::size_t>(v.idx())] != 2) break;
    // Continue along v's other feature edge.
    Mesh::HalfedgeHandle next;
    for (auto out : mesh.voh_range(v)) {
      const auto oe = mesh.edge_handle(out);
      if (oe != e && mesh.status(oe).feature() && !mesh.status(oe).deleted()) {
        next = out;
        break;
      }
    }
    if (!next.is_valid()) break;
    h = next;
  }
  return path;
}

}  // namespace

int feature_valence(const Mesh& mesh, Mesh::VertexHandle v) {
  int n = 0;
  for (auto e : mesh.ve_range(v))
    if (mesh.status(e).feature() && !mesh.status(e).deleted()) ++n;
  return n;
}

std::vector<FeaturePath> feature_paths(const Mesh& mesh) {
  const auto valence = valences(mesh);
  std::vector<char> visited(mesh.n_edges(), 0);
  std::vector<FeaturePath> paths;
  // Open paths first, from their end vertices in index order.
  for (auto v : mesh.vertices()) {
    if (mesh.status(v).deleted()) continue;
    const int val = valence[static_cast<std::size_t>(v.idx())];
    if (val == 0 || val == 2) continue;
    for (auto h : mesh.voh_range(v)) {
      const auto e = mesh.edge_handle(h);
      if (!mesh.status(e).feature() || mesh.status(e).deleted() || visited[static_cast<std::size_t>(e.idx())]) continue;
      paths.push_back(walk(mesh, valence, h, &visited));
    }
  }
  // What is left are closed loops of valence-2 vertices.
  for (auto e : mesh.edges()) {
    if (!mesh.status(e).feature() || mesh.status(e).deleted() || visited[static_cast<std::size_t>(e.idx())]) continue;
    paths.push_back(walk(mesh, valence, mesh.halfedge_handle(e, 0), &visited));
  }
  return paths;
}

FeatureStats detect_features(Mesh& mesh, const FeatureOptions& options) {
  FeatureStats stats;
  const double cos_limit = std::cos(options.angle_deg * std::numbers::pi / 180.0);
  for (auto v : mesh.vertices()) {
    mesh.status(v).set_feature(false);
    mesh.status(v).set_locked(false);
  }
  for (auto e : mesh.edges()) {
    bool feature = false;
    if (mesh.status(e).deleted()) {
    } else if (mesh.is_boundary(e)) {
      feature = true;
      ++stats.boundary_edges;
    } else {
      const auto n0 = mesh.normal(mesh.face_handle(mesh.halfedge_handle(e, 0)));
      const auto n1 = mesh.normal(mesh.face_handle(mesh.halfedge_handle(e, 1)));
      // A degenerate face has no normal and no say.
      if (n0.sqrnorm() > 0.5 && n1.sqrnorm() > 0.5) feature = OpenMesh::dot(n0, n1) < cos_limit;
    }
    mesh.status(e).set_feature(feature);
  }

  // Noise rule, repeated: dropping a spur can turn a junction into a path vertex and expose
  // the next short spur.
  for (bool changed = true; changed;) {
    changed = false;
    const auto valence = valences(mesh);
    for (const auto& path : feature_paths(mesh)) {
      if (path.boundary || path.edges() >= options.min_path_edges) continue;
      const bool free_end = valence[static_cast<std::size_t>(path.vertices.front())] == 1 ||
                            valence[static_cast<std::size_t>(path.vertices.back())] == 1;
      if (!path.closed && !free_end) continue;
      for (std::size_t i = 0; i + 1 < path.vertices.size(); ++i) {
        const auto h =
            mesh.find_halfedge(Mesh::VertexHandle(path.vertices[i]), Mesh::VertexHandle(path.vertices[i + 1]));
        mesh.status(mesh.edge_handle(h)).set_feature(false);
      }
      ++stats.dropped_paths;
      stats.dropped_edges += path.edges();
      changed = true;
    }
  }

  const auto valence = valences(mesh);
  for (auto v : mesh.vertices()) {
    if (mesh.status(v).deleted()) continue;
    const int val = valence[static_cast<std::size_t>(v.idx())];
    if (val == 0) continue;
    mesh.status(v).set_feature(true);
    ++stats.feature_vertices;
    if (val != 2) {
      mesh.status(v).set_locked(true);
      ++stats.locked_vertices;
    }
  }
  for (auto e : mesh.edges())
    if (!mesh.status(e).deleted() && mesh.status(e).feature()) ++stats.feature_edges;
  stats.paths = feature_paths(mesh).size();
  return stats;
}

}  // namespace meshcast::server
