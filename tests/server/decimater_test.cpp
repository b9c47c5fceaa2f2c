// Guards the decimation loop's stop: it ends only when no vertex has a legal collapse left,
// also where a rule's answer changed while the vertex's one-ring did not (the reinsertion
// rule looks beyond the one-ring, as the rule below does).
#include <gtest/gtest.h>

#include <OpenMesh/Tools/Decimater/ModBaseT.hh>
#include <OpenMesh/Tools/Decimater/ModQuadricT.hh>
#include <string>

#include "common/mesh_io.hpp"
#include "server/decompose/decimater.hpp"

namespace {

using meshcast::geometry::Mesh;

// Refuses to remove one vertex until `after` other collapses were made.
template <class MeshT>
class ModLateVertexT : public OpenMesh::Decimater::ModBaseT<MeshT> {
 public:
  DECIMATING_MODULE(ModLateVertexT, MeshT, LateVertex);

  explicit ModLateVertexT(MeshT& mesh) : Base(mesh, true) {}

  float collapse_priority(const CollapseInfo& ci) override {
    return ci.v0 == late && collapses < after ? float(Base::ILLEGAL_COLLAPSE) : float(Base::LEGAL_COLLAPSE);
  }
  void postprocess_collapse(const CollapseInfo&) override { ++collapses; }

  typename MeshT::VertexHandle late;
  std::size_t after = 0, collapses = 0;
};

TEST(Decimater, AsksAgainAVertexWhoseRuleChangedBeyondItsOneRing) {
  auto loaded = meshcast::geometry::read_mesh(std::string(MESHCAST_TEST_DATA) + "/elephant.off");
  ASSERT_TRUE(loaded.ok()) << loaded.error;
  Mesh& mesh = loaded.mesh;
  // The late vertex's neighbours are locked, so no collapse ever changes its one-ring: only
  // asking every vertex again finds that it became legal.
  const Mesh::VertexHandle late(100);
  for (auto w : mesh.vv_range(late)) mesh.status(w).set_locked(true);

  meshcast::server::RecheckingDecimaterT<Mesh> decimater(mesh);
  ModLateVertexT<Mesh>::Handle gate;
  OpenMesh::Decimater::ModQuadricT<Mesh>::Handle quadric;
  decimater.add(gate);
  decimater.add(quadric);
  decimater.module(gate).late = late;
  decimater.module(gate).after = 50;
  decimater.set_priority_module(&decimater.module(quadric));
  ASSERT_TRUE(decimater.initialize());
  decimater.decimate_to_faces(0);

  EXPECT_GE(decimater.module(gate).collapses, 50u);
  EXPECT_TRUE(mesh.status(late).deleted());
}

}  // namespace
