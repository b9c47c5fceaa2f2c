// Folds the greedy flips cannot undo: a patch around a folded edge is re-triangulated by
// projecting it onto its boundary's plane (a constrained Delaunay triangulation there).
#pragma once

#include <array>
#include <optional>
#include <span>
#include <vector>

#include "common/mesh.hpp"

namespace meshcast::client {

// The faces of a disk-shaped patch and the triangles that replace them: the same vertices,
// the same boundary, as many triangles as faces.
struct PatchRetriangulation {
  std::vector<geometry::Mesh::FaceHandle> faces;
  std::vector<std::array<geometry::Mesh::VertexHandle, 3>> triangles;
};

// A re-triangulation of the patch around `fold` (the faces around its ends, then one ring
// more, up to `max_faces` faces) that lowers the patch's sharpest crease, or nullopt: the patch is no
// disk, holds a feature or boundary edge, or does not project one-to-one onto its plane.
std::optional<PatchRetriangulation> plan_unfolding(const geometry::Mesh& mesh, geometry::Mesh::EdgeHandle fold,
                                                   std::size_t max_faces = 100);

// Rewires the patch's faces, interior edges and halfedges in place (no handle is added or
// deleted, so the grid's face ids and every handle outside the patch stay valid).
void rewire(geometry::Mesh& mesh, const PatchRetriangulation& plan);

}  // namespace meshcast::client
