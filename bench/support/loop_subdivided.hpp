// Large benchmark inputs, as DESIGN.md asks: a real model Loop-subdivided `levels` times.
#pragma once

#include <cstddef>  // first: OpenMesh 9's LoopT.hh uses size_t without including it

#include <OpenMesh/Tools/Subdivider/Uniform/LoopT.hh>

#include "common/mesh.hpp"

namespace meshcast::bench {

inline geometry::Mesh loop_subdivided(geometry::Mesh mesh, int levels) {
  OpenMesh::Subdivider::Uniform::LoopT<geometry::Mesh, double> loop;
  loop.attach(mesh);
  loop(levels);
  loop.detach();
  mesh.update_face_normals();
  return mesh;
}

}  // namespace meshcast::bench
