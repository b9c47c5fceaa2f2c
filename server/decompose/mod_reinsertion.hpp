// Binary decimater module for the reinsertion rule of §3.4: remove a vertex only if the client,
// inserting it into the nearest triangle (or, for a feature vertex, nearest feature edge), finds one the removal made.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>
#include <vector>

#include <OpenMesh/Tools/Decimater/ModBaseT.hh>

#include "common/mesh.hpp"
#include "server/decompose/distance.hpp"
#include "server/decompose/face_grid.hpp"

namespace meshcast::server {

// Legal only if, after the collapse v0 -> v1, every triangle the collapse did not change is
// farther from p0 than kMargin times the nearest changed one, and, when v0 is a feature vertex,
// every other feature edge is strictly farther from p0 than the new feature edge (v1, v2). Exact:
// a grid of all faces, kept current through preprocess/postprocess_collapse, bounds the search.
//
// Why a margin for triangles: the client meets p0 in a mesh with the same vertices but its own
// connectivity (the flips' normal form, not the collapses'), so its nearest triangle can be a
// little farther than the one the collapse made. Without the margin, fandisk × Loop⁴ had a point
// on a ledge 0.04 from a wall across a gap; the client put it into the wall, a spike no later
// flip undid (lossless rebuild: Hausdorff 1.35%, RMS 0.0146%; with a margin of 1.1, 0.0044% and
// 0.00015%, and 2 more base vertices). A larger margin changes more collapses for nothing: 1.5
// made elephant's lossless RMS 9% worse. Feature edges need none: they are never flipped, so
// the client's feature edges are the collapses' own.
template <class MeshT>
class ModReinsertionT : public OpenMesh::Decimater::ModBaseT<MeshT> {
 public:
  DECIMATING_MODULE(ModReinsertionT, MeshT, Reinsertion);
  static_assert(std::is_same_v<MeshT, geometry::Mesh>, "the face grid works on geometry::Mesh");

  // Every unchanged triangle must be farther than this times the nearest changed one.
  static constexpr double kMargin = 1.1;

  explicit ModReinsertionT(MeshT& mesh) : Base(mesh, true), mesh_(Base::mesh()) {}

  void initialize() override {
    live_faces_ = 0;
    for (auto f : mesh_.faces())
      if (!mesh_.status(f).deleted()) ++live_faces_;
    rebuild();
  }

  float collapse_priority(const CollapseInfo& ci) override {
    ring_.clear();
    for (auto f : mesh_.vf_range(ci.v0)) ring_.push_back(f);
    // The triangles the collapse makes: v0's faces but fl and fr, with v0 moved onto v1.
    double d_new = std::numeric_limits<double>::infinity();
    for (auto f : ring_) {
      if (f == ci.fl || f == ci.fr) continue;
      geometry::Point p[3];
      int i = 0;
      for (auto v : mesh_.fv_range(f)) p[i++] = v == ci.v0 ? ci.p1 : mesh_.point(v);
      d_new = std::min(d_new, sq_distance_to_triangle(ci.p0, p[0], p[1], p[2]));
    }
    if (!std::isfinite(d_new)) return float(Base::ILLEGAL_COLLAPSE);
    const auto in_ring = [&](typename MeshT::FaceHandle f) {
      return std::find(ring_.begin(), ring_.end(), f) != ring_.end();
    };
    // §3.4: an unchanged triangle about as close could take the vertex on reinsertion.
    const double d_other = kMargin * kMargin * d_new;
    if (search(ci.p0, d_other, [&](typename MeshT::FaceHandle f) {
          if (in_ring(f)) return false;
          geometry::Point p[3];
          int i = 0;
          for (auto v : mesh_.fv_range(f)) p[i++] = mesh_.point(v);
          return sq_distance_to_triangle(ci.p0, p[0], p[1], p[2]) <= d_other;
        }))
      return float(Base::ILLEGAL_COLLAPSE);
    if (!mesh_.status(ci.v0).feature()) return float(Base::LEGAL_COLLAPSE);

    // The new feature edge (v1, v2) replaces v0's two path edges; v2 is v0's other path neighbour.
    typename MeshT::VertexHandle v2;
    for (auto h : mesh_.voh_range(ci.v0)) {
      const auto e = mesh_.edge_handle(h);
      if (mesh_.status(e).feature() && mesh_.to_vertex_handle(h) != ci.v1) v2 = mesh_.to_vertex_handle(h);
    }
    if (!v2.is_valid()) return float(Base::ILLEGAL_COLLAPSE);
    const double d_edge = sq_distance_to_segment(ci.p0, ci.p1, mesh_.point(v2));
    // Every feature edge has a face, so the face grid finds them too. Edges at v0 vanish or
    // become (v1, v2); every other edge keeps its place and its tag.
    if (search(ci.p0, d_edge, [&](typename MeshT::FaceHandle f) {
          for (auto h : mesh_.fh_range(f)) {
            const auto a = mesh_.from_vertex_handle(h), b = mesh_.to_vertex_handle(h);
            if (a == ci.v0 || b == ci.v0 || !mesh_.status(mesh_.edge_handle(h)).feature()) continue;
            if ((a == ci.v1 && b == v2) || (a == v2 && b == ci.v1)) continue;
            if (sq_distance_to_segment(ci.p0, mesh_.point(a), mesh_.point(b)) <= d_edge) return true;
          }
          return false;
        }))
      return float(Base::ILLEGAL_COLLAPSE);
    return float(Base::LEGAL_COLLAPSE);
  }

  void preprocess_collapse(const CollapseInfo& ci) override {
    changed_.clear();
    for (auto f : mesh_.vf_range(ci.v0)) {
      grid_.remove(f);
      if (f != ci.fl && f != ci.fr) changed_.push_back(f);
    }
    live_faces_ -= (ci.fl.is_valid() ? 1 : 0) + (ci.fr.is_valid() ? 1 : 0);
  }

  void postprocess_collapse(const CollapseInfo& /*ci*/) override {
    // Coarser mesh, coarser grid: keeps the faces per cell and the cells per face both small.
    if (live_faces_ * 4 < built_faces_) {
      rebuild();
      return;
    }
    for (auto f : changed_) grid_.insert(mesh_, f);
  }

 private:
  template <class Visit>
  bool search(const geometry::Point& p, double sq_radius, Visit&& visit) {
    const double r = std::sqrt(sq_radius);
    return grid_.find(p - geometry::Point(r), p + geometry::Point(r), visit);
  }

  void rebuild() {
    // Cells about the size of the mean edge of the current mesh.
    double length = 0;
    std::size_t edges = 0;
    for (auto e : mesh_.edges()) {
      if (mesh_.status(e).deleted()) continue;
      length += mesh_.calc_edge_length(e);
      ++edges;
    }
    grid_.build(mesh_, edges > 0 && length > 0 ? kCellPerEdge * length / double(edges) : 1.0);
    built_faces_ = live_faces_;
  }

  static constexpr double kCellPerEdge = 1.5;

  MeshT& mesh_;
  FaceGrid grid_;
  std::size_t live_faces_ = 0;
  std::size_t built_faces_ = 0;
  std::vector<typename MeshT::FaceHandle> ring_;
  std::vector<typename MeshT::FaceHandle> changed_;
};

}  // namespace meshcast::server
