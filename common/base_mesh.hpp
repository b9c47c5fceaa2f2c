// Conversion between the protocol's quantized BaseMesh and the OpenMesh Mesh.
#pragma once

#include "common/mesh.hpp"
#include "proto/quantizer.hpp"
#include "proto/types.hpp"

namespace meshcast::geometry {

// Positions dequantized, faces added in order, feature tags set on edges and vertices.
// Faces OpenMesh rejects (non-manifold) are skipped; the count is returned through `rejected`.
Mesh to_mesh(const proto::BaseMesh& base, const proto::Quantizer& quantizer, std::size_t* rejected = nullptr);

// Quantized positions in vertex-index order, faces, feature edges and feature vertex flags.
// Deleted elements must have been garbage-collected first.
proto::BaseMesh to_base_mesh(const Mesh& mesh, const proto::Quantizer& quantizer);

}  // namespace meshcast::geometry
