// A copy of a mesh with its vertices and faces stored in Morton (Z-curve) order, so that
// elements near each other in space are near each other in memory.
#pragma once

#include "common/mesh.hpp"

namespace meshcast::server {

// Decimation pops collapses all over the surface; on a mesh of a million vertices from a
// subdivider, whose new vertices are stored edge by edge, each collapse then touches cold memory.
// Same vertices and faces (orientation kept); garbage-collected input. Falls back to a plain
// copy if OpenMesh refuses a face in the new order (it can for non-manifold-looking patches).
geometry::Mesh spatially_ordered(const geometry::Mesh& mesh);

}  // namespace meshcast::server
