// OpenMesh's DecimaterT loop with one change: binary modules are asked again when a collapse
// leaves the heap, because the reinsertion rule looks beyond the one-ring and can go stale.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <vector>

#include <OpenMesh/Tools/Decimater/BaseDecimaterT.hh>

#include "server/decompose/vertex_heap.hpp"

namespace meshcast::server {

// DecimaterT only re-evaluates a vertex when its one-ring changes, and at pop time checks only
// topology. The §3.4 nearest-triangle rule depends on faces anywhere near the removed point, so
// a collapse that was legal when heaped may not be when popped: this loop re-asks all modules
// then, and re-heaps the vertex if the answer changed; when the heap runs dry, it asks every
// vertex again. It also orders a vertex's candidate collapses by the priority module first and
// stops at the first legal one, so the costly binary modules run about once per heap update
// instead of once per outgoing halfedge. Same result as DecimaterT otherwise: the best legal
// target per vertex, the lowest priority first.
// (Heaping by the priority alone and checking only at pop time runs the modules less often, but
// rebuilt bunny00 and elephant 1.4-30x worse: the keys must be those of legal collapses.)
template <class MeshT>
class RecheckingDecimaterT : public OpenMesh::Decimater::BaseDecimaterT<MeshT> {
 public:
  using Base = OpenMesh::Decimater::BaseDecimaterT<MeshT>;
  using CollapseInfo = typename Base::CollapseInfo;
  using Module = OpenMesh::Decimater::ModBaseT<MeshT>;
  using VertexHandle = typename MeshT::VertexHandle;
  using HalfedgeHandle = typename MeshT::HalfedgeHandle;

  struct Removal {
    VertexHandle removed;  // v0, gone
    VertexHandle kept;     // v1, which it collapsed into
  };

  explicit RecheckingDecimaterT(MeshT& mesh) : Base(mesh), mesh_(mesh) {}

  // The module that gives the priority (the decimater's non-binary one), to pre-sort targets.
  void set_priority_module(Module* module) { priority_module_ = module; }

  // Collapses until at most `n_faces` faces are left, no legal collapse remains, or *stop
  // (checked every 4096 heap pops) is true; stopped() says which.
  std::size_t decimate_to_faces(std::size_t n_faces);
  void set_stop(const std::atomic<bool>* stop) { stop_ = stop; }
  bool stopped() const { return stopped_; }

  const std::vector<Removal>& removals() const { return removals_; }
  bool stopped_early() const { return stopped_early_; }

 private:
  void heap_vertex(VertexHeap& heap, VertexHandle v);
  bool collapse_legal(const CollapseInfo& ci);
  bool link_condition(const CollapseInfo& ci);
  // valence(v) == 3, but stops after four steps instead of walking the whole ring.
  bool valence_is_3(VertexHandle v) const {
    const auto start = mesh_.halfedge_handle(v);
    auto h = start;
    for (int n = 1; n <= 3; ++n) {
      h = mesh_.cw_rotated_halfedge_handle(h);
      if (h == start) return n == 3;
    }
    return false;
  }

  MeshT& mesh_;
  std::vector<VertexHandle> ring_;
  Module* priority_module_ = nullptr;
  std::vector<HalfedgeHandle> target_;
  std::vector<std::pair<float, HalfedgeHandle>> candidates_;
  std::vector<Removal> removals_;
  bool stopped_early_ = false;
  const std::atomic<bool>* stop_ = nullptr;
  bool stopped_ = false;
};

// BaseDecimaterT::is_collapse_legal, test for test, with TriConnectivity::is_collapse_ok done
// here: OpenMesh 9's looks a property up by name and allocates on every call, a third of the
// whole decimation time. The tests replay every removal through OpenMesh's own is_collapse_ok.
template <class MeshT>
bool RecheckingDecimaterT<MeshT>::collapse_legal(const CollapseInfo& ci) {
  if (mesh_.status(ci.v0).locked()) return false;
  // The constant-time boundary rule before the link condition, which walks both rings (v1
  // may be a fan's hub): the answer is the same, every test must pass.
  if (mesh_.is_boundary(ci.v0)) {
    if (!mesh_.is_boundary(ci.v1)) return false;
    if (ci.vl.is_valid() && ci.vr.is_valid()) return false;
  }
  if (!link_condition(ci)) return false;
  // Collapsing would leave the two valence-3 vertices vl, vr joined twice.
  if (ci.vl.is_valid() && ci.vr.is_valid() && valence_is_3(ci.vl) && valence_is_3(ci.vr) &&
      mesh_.find_halfedge(ci.vl, ci.vr).is_valid())
    return false;
  if (mesh_.status(ci.v0).feature() && !mesh_.status(mesh_.edge_handle(ci.v0v1)).feature()) return false;
  // v0 needs at least two faces.
  return mesh_.cw_rotated_halfedge_handle(mesh_.cw_rotated_halfedge_handle(ci.v0v1)) != ci.v0v1;
}

template <class MeshT>
bool RecheckingDecimaterT<MeshT>::link_condition(const CollapseInfo& ci) {
  if (mesh_.status(mesh_.edge_handle(ci.v0v1)).deleted() || mesh_.status(ci.v0).deleted() ||
      mesh_.status(ci.v1).deleted())
    return false;
  // Neither triangle at the edge may have its two other edges on the boundary.
  for (auto h : {ci.v0v1, ci.v1v0}) {
    if (mesh_.is_boundary(h)) continue;
    const auto h1 = mesh_.next_halfedge_handle(h), h2 = mesh_.next_halfedge_handle(h1);
    if (mesh_.is_boundary(mesh_.opposite_halfedge_handle(h1)) && mesh_.is_boundary(mesh_.opposite_halfedge_handle(h2)))
      return false;
  }
  if (ci.vl == ci.vr) return false;  // equal, or both missing
  // The one-rings of v0 and v1 may share only vl and vr.
  ring_.clear();
  for (auto w : mesh_.vv_range(ci.v1)) ring_.push_back(w);
  for (auto w : mesh_.vv_range(ci.v0))
    if (w != ci.vl && w != ci.vr && std::find(ring_.begin(), ring_.end(), w) != ring_.end()) return false;
  // An edge between two boundary vertices must be a boundary edge.
  return !(mesh_.is_boundary(ci.v0) && mesh_.is_boundary(ci.v1) && !mesh_.is_boundary(ci.v0v1) &&
           !mesh_.is_boundary(ci.v1v0));
}

template <class MeshT>
void RecheckingDecimaterT<MeshT>::heap_vertex(VertexHeap& heap, VertexHandle v) {
  // A vertex of more than kMaxValence edges is not collapsed (its neighbours still collapse
  // into it): scoring its k collapses costs k² (each module walks its ring), and it is asked
  // again after every collapse in its ring, so the hub of a fan (a CAD cylinder's cap, or an
  // n-gon fan-triangulated) cost k³: a 4000-triangle disc took 8 minutes. No libcgal-demo
  // model has a vertex of more than 44 faces, and their decompositions are unchanged.
  constexpr int kMaxValence = 64;
  int valence = 0;
  for (auto it = mesh_.cvoh_begin(v); it.is_valid() && valence <= kMaxValence; ++it) ++valence;
  if (valence > kMaxValence) {
    target_[static_cast<std::size_t>(v.idx())] = HalfedgeHandle();
    heap.remove(v.idx());
    return;
  }
  // Priority first, topology later: the link condition costs more than the quadric, and only
  // the candidates ahead of the first legal one need it. The stable sort keeps the legal ones
  // in the order they had, so the choice is the same as testing all of them first.
  candidates_.clear();
  for (auto h : mesh_.voh_range(v)) {
    const float prio = priority_module_ ? priority_module_->collapse_priority(CollapseInfo(mesh_, h)) : 0.0f;
    if (prio >= 0.0f) candidates_.push_back({prio, h});
  }
  // Insertion sort: a handful of entries, stable, and no allocation (std::stable_sort allocates).
  for (std::size_t i = 1; i < candidates_.size(); ++i)
    for (std::size_t j = i; j > 0 && candidates_[j].first < candidates_[j - 1].first; --j)
      std::swap(candidates_[j], candidates_[j - 1]);
  HalfedgeHandle best;
  float best_prio = -1;
  for (const auto& [prio, h] : candidates_) {
    CollapseInfo ci(mesh_, h);
    if (!collapse_legal(ci)) continue;
    const float full = this->collapse_priority(ci);  // every binary module, then the priority
    if (full >= 0.0f) {
      best = h;
      best_prio = full;
      break;
    }
  }
  const auto i = static_cast<std::size_t>(v.idx());
  target_[i] = best;
  if (best.is_valid())
    heap.set(v.idx(), best_prio);
  else
    heap.remove(v.idx());
}

template <class MeshT>
std::size_t RecheckingDecimaterT<MeshT>::decimate_to_faces(std::size_t n_faces) {
  stopped_early_ = false;
  stopped_ = false;
  if (!this->is_initialized()) return 0;
  std::size_t faces = 0;
  for (auto f : mesh_.faces())
    if (!mesh_.status(f).deleted()) ++faces;
  if (faces <= n_faces) return 0;

  target_.assign(mesh_.n_vertices(), HalfedgeHandle());
  VertexHeap heap(mesh_.n_vertices());
  std::vector<VertexHandle> support;
  std::size_t collapses = 0, pops = 0;
  // A vertex leaves the heap when nothing is legal for it, and comes back only when its
  // one-ring changes. The reinsertion rule looks farther, so a collapse elsewhere can make it
  // legal again: once the heap runs dry, every vertex is asked again, for as long as that finds
  // collapses (bench_rebuild's fandisk x Loop^4 stopped at 24,826 faces without this, at 14,444
  // with it; on a copy saved as OFF, the sweeps found 6,857, 990, 144, 35 and 0). At most
  // kMaxSweeps after the first, so that a chain of single finds cannot make it quadratic.
  constexpr std::size_t kMaxSweeps = 8;
  for (std::size_t sweep = 0;; ++sweep) {
    const std::size_t collapses_before = collapses;
    for (auto v : mesh_.vertices())
      if (!mesh_.status(v).deleted()) heap_vertex(heap, v);
    while (!heap.empty() && faces > n_faces) {
      ++pops;
      if (stop_ && pops % 4096 == 0 && stop_->load(std::memory_order_relaxed)) {
        stopped_ = true;
        return collapses;
      }
      const VertexHandle v(heap.front());
      heap.pop_front();
      CollapseInfo ci(mesh_, target_[static_cast<std::size_t>(v.idx())]);
      // The one change from DecimaterT: ask topology and every module again, since the mesh may
      // have moved on, and look for another target if the answer changed.
      if (!collapse_legal(ci) || this->collapse_priority(ci) < 0.0f) {
        heap_vertex(heap, v);
        continue;
      }
      support.clear();
      for (auto w : mesh_.vv_range(ci.v0)) support.push_back(w);
      faces -= (mesh_.is_boundary(ci.v0v1) || mesh_.is_boundary(ci.v1v0)) ? 1 : 2;
      this->preprocess_collapse(ci);
      mesh_.collapse(ci.v0v1);
      ++collapses;
      removals_.push_back({ci.v0, ci.v1});
      if (mesh_.has_face_normals())
        for (auto f : mesh_.vf_range(ci.v1)) mesh_.set_normal(f, mesh_.calc_face_normal(f));
      this->postprocess_collapse(ci);
      for (auto w : support) heap_vertex(heap, w);
    }
    if (faces <= n_faces || collapses == collapses_before || sweep == kMaxSweeps) break;
  }
  stopped_early_ = faces > n_faces;
  return collapses;
}

}  // namespace meshcast::server
