// Feature detection (§2.1, §3.4): sharp and boundary edges, their paths, and the vertices
// where the feature graph is no simple path, which are locked into the base mesh.
#pragma once

#include <cstddef>
#include <vector>

#include "common/mesh.hpp"

namespace meshcast::server {

// Rule 1: an edge is a feature edge if it is a boundary edge or its dihedral angle (between the
// two face normals) exceeds the feature angle. 50 degrees keeps every crease of fandisk.off
// while the smooth scans (bunny00.off, elephant.off) tag only scattered noise edges.
constexpr double kDefaultFeatureAngleDeg = 50.0;
// Rule 2 (noise): a non-boundary feature path with fewer edges than this that is a closed loop or
// has a free end (a vertex of feature valence 1) is untagged, repeatedly until nothing changes.
// Paths that join two junctions are kept at any length: on CAD models they are real creases.
constexpr std::size_t kMinFeaturePathEdges = 4;

struct FeatureOptions {
  double angle_deg = kDefaultFeatureAngleDeg;
  std::size_t min_path_edges = kMinFeaturePathEdges;
};

struct FeatureStats {
  std::size_t feature_edges = 0;    // after the noise rule, boundary edges included
  std::size_t boundary_edges = 0;
  std::size_t feature_vertices = 0;
  std::size_t locked_vertices = 0;  // feature valence other than 2
  std::size_t paths = 0;            // after the noise rule
  std::size_t dropped_paths = 0;    // by the noise rule
  std::size_t dropped_edges = 0;
};

// A maximal chain of feature edges whose inner vertices have feature valence 2. An open path
// runs between two vertices of other valence; a closed one starts and ends at the same vertex.
struct FeaturePath {
  std::vector<int> vertices;  // vertex indices along the path; closed: front() == back()
  bool closed = false;
  bool boundary = false;      // holds a boundary edge
  std::size_t edges() const { return vertices.empty() ? 0 : vertices.size() - 1; }
};

// Number of feature edges at v.
int feature_valence(const geometry::Mesh& mesh, geometry::Mesh::VertexHandle v);

// The paths of the feature graph as tagged on `mesh`, in a deterministic order. Deleted
// elements are skipped.
std::vector<FeaturePath> feature_paths(const geometry::Mesh& mesh);

// Tags feature edges and vertices (status feature) and locks (status locked) the vertices of
// feature valence other than 2, replacing any tags present. Needs current face normals.
FeatureStats detect_features(geometry::Mesh& mesh, const FeatureOptions& options);

}  // namespace meshcast::server
