// Binary decimater module for the feature-path rule of §3.4: feature paths reach the base mesh
// intact, a path vertex is removed only along its path, and its two path neighbours stay joined.
#pragma once

#include <OpenMesh/Tools/Decimater/ModBaseT.hh>

namespace meshcast::server {

// A feature vertex v0 (feature valence 2; others are locked) may collapse only along one of its
// feature edges into v1, and only if that leaves v1 joined to v0's other path neighbour v2 by an
// edge that can be tagged feature: if (v1, v2) already is a feature edge the path would lose an
// edge of a 3-cycle, so that is illegal. Collapses of non-feature vertices are legal: they touch
// no feature edge but may merge one with an untagged edge, and postprocess_collapse keeps the tag.
template <class MeshT>
class ModFeaturePathT : public OpenMesh::Decimater::ModBaseT<MeshT> {
 public:
  DECIMATING_MODULE(ModFeaturePathT, MeshT, FeaturePath);

  explicit ModFeaturePathT(MeshT& mesh) : Base(mesh, true), mesh_(Base::mesh()) {}

  float collapse_priority(const CollapseInfo& ci) override {
    if (!mesh_.status(ci.v0).feature()) return float(Base::LEGAL_COLLAPSE);
    if (mesh_.status(ci.v0).locked() || !mesh_.status(mesh_.edge_handle(ci.v0v1)).feature())
      return float(Base::ILLEGAL_COLLAPSE);
    const auto v2 = other_path_neighbour(ci);
    if (!v2.is_valid()) return float(Base::ILLEGAL_COLLAPSE);
    const auto h = mesh_.find_halfedge(ci.v1, v2);
    if (h.is_valid() && mesh_.status(mesh_.edge_handle(h)).feature()) return float(Base::ILLEGAL_COLLAPSE);
    return float(Base::LEGAL_COLLAPSE);
  }

  void preprocess_collapse(const CollapseInfo& ci) override {
    // The two edges of fl (and of fr) at vl (vr) merge into one; remember whether either was tagged.
    keep_left_ = ci.vl.is_valid() && (tagged(ci.v0, ci.vl) || tagged(ci.vl, ci.v1));
    keep_right_ = ci.vr.is_valid() && (tagged(ci.v0, ci.vr) || tagged(ci.vr, ci.v1));
    v2_ = mesh_.status(ci.v0).feature() ? other_path_neighbour(ci) : typename MeshT::VertexHandle();
  }

  void postprocess_collapse(const CollapseInfo& ci) override {
    if (keep_left_) tag(ci.v1, ci.vl);
    if (keep_right_) tag(ci.v1, ci.vr);
    if (v2_.is_valid()) tag(ci.v1, v2_);  // §3.4: v1 and v2 become a feature edge
  }

 private:
  typename MeshT::VertexHandle other_path_neighbour(const CollapseInfo& ci) const {
    for (auto h : mesh_.voh_range(ci.v0))
      if (h != ci.v0v1 && mesh_.status(mesh_.edge_handle(h)).feature()) return mesh_.to_vertex_handle(h);
    return typename MeshT::VertexHandle();
  }
  bool tagged(typename MeshT::VertexHandle a, typename MeshT::VertexHandle b) const {
    const auto h = mesh_.find_halfedge(a, b);
    return h.is_valid() && mesh_.status(mesh_.edge_handle(h)).feature();
  }
  void tag(typename MeshT::VertexHandle a, typename MeshT::VertexHandle b) {
    const auto h = mesh_.find_halfedge(a, b);
    if (h.is_valid()) mesh_.status(mesh_.edge_handle(h)).set_feature(true);
  }

  MeshT& mesh_;
  bool keep_left_ = false, keep_right_ = false;
  typename MeshT::VertexHandle v2_;
};

}  // namespace meshcast::server
