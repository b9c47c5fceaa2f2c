// The OpenMesh triangle mesh both sides work on. Feature tags use OpenMesh's own
// status bits: status(eh).feature() marks a feature edge, status(vh).feature() a feature vertex.
#pragma once

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

namespace meshcast::geometry {

struct MeshTraits : public OpenMesh::DefaultTraits {
  using Point = OpenMesh::Vec3d;
  using Normal = OpenMesh::Vec3d;
  VertexAttributes(OpenMesh::Attributes::Status);
  EdgeAttributes(OpenMesh::Attributes::Status);
  HalfedgeAttributes(OpenMesh::Attributes::Status | OpenMesh::Attributes::PrevHalfedge);
  FaceAttributes(OpenMesh::Attributes::Status | OpenMesh::Attributes::Normal);
};

using Mesh = OpenMesh::TriMesh_ArrayKernelT<MeshTraits>;
using Point = Mesh::Point;

inline bool is_feature(const Mesh& mesh, Mesh::EdgeHandle e) { return mesh.status(e).feature(); }
inline bool is_feature(const Mesh& mesh, Mesh::VertexHandle v) { return mesh.status(v).feature(); }

// Whether a triangle with cross product length `cross_len` and longest side² `longest_sq` has
// a real area against its longest side: a sliver of (nearly) zero height is not a triangle.
inline bool has_real_area(double cross_len, double longest_sq) { return cross_len > 1e-10 * longest_sq; }

}  // namespace meshcast::geometry
