// bench/rebuild's lean floor: the engine's recorded splits and flips on a minimal array kernel
// with the data the engine's mesh keeps, but none of OpenMesh's property machinery.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "client/rebuild_engine.hpp"
#include "common/base_mesh.hpp"
#include "common/mesh.hpp"

namespace meshcast::bench {

// Makes OpenMesh's face split, edge split and flip (TriConnectivity) the same way and hands
// out new elements in the same order, so the same operations build the same mesh, face for
// face. Points, halfedges with prev, face normals and 4-byte statuses, in plain vectors.
class LeanKernel {
 public:
  static constexpr std::uint32_t kNone = 0xffffffffu;
  struct Halfedge {
    std::uint32_t vertex, next, prev, face;
  };
  // A re-triangulated patch as OpenMesh left it (fold repair is rare: copied, not redone).
  struct PatchWrite {
    std::vector<std::pair<std::uint32_t, std::uint32_t>> faces, vertices;  // element, its halfedge
    std::vector<std::pair<std::uint32_t, Halfedge>> halfedges;
  };

  // Room for `vertices` in all; `touch` writes it once beforehand, so that the replay pays no
  // first-touch page faults (5-10 us a page on the machine this was measured on).
  LeanKernel(const geometry::Mesh& base, std::size_t vertices, bool touch = false) {
    const std::size_t edges = 3 * vertices + 16, faces = 2 * vertices + 16;
    room(points_, vertices, touch);
    room(vertex_halfedge_, vertices, touch);
    room(vertex_status_, vertices, touch);
    room(halfedges_, 2 * edges, touch);
    room(halfedge_status_, 2 * edges, touch);
    room(edge_status_, edges, touch);
    room(face_halfedge_, faces, touch);
    room(normals_, faces, touch);
    room(face_status_, faces, touch);
    for (auto v : base.vertices()) {
      add_vertex(base.point(v));
      vertex_halfedge_.back() = handle(base.halfedge_handle(v));
    }
    for (std::size_t i = 0; i < base.n_halfedges(); i += 2) new_edge(0, 0);
    for (std::size_t i = 0; i < base.n_halfedges(); ++i)
      halfedges_[i] = record(base, geometry::Mesh::HalfedgeHandle(int(i)));
    for (auto f : base.faces()) face_halfedge_[new_face()] = handle(base.halfedge_handle(f));
  }

  static PatchWrite capture(const geometry::Mesh& mesh, const std::vector<geometry::Mesh::FaceHandle>& faces) {
    PatchWrite w;
    for (auto f : faces) {
      w.faces.push_back({handle(f), handle(mesh.halfedge_handle(f))});
      for (auto h : mesh.fh_range(f)) {
        w.halfedges.push_back({handle(h), record(mesh, h)});
        const auto v = mesh.to_vertex_handle(h);
        w.vertices.push_back({handle(v), handle(mesh.halfedge_handle(v))});
      }
    }
    return w;
  }
  void apply(const PatchWrite& w) {
    for (const auto& [f, h] : w.faces) face_halfedge_[f] = h;
    for (const auto& [h, r] : w.halfedges) halfedges_[h] = r;
    for (const auto& [v, h] : w.vertices) vertex_halfedge_[v] = h;
  }

  // PolyConnectivity::split(FaceHandle, VertexHandle) on a triangle.
  void face_split(std::uint32_t f, const geometry::Point& p) {
    const std::uint32_t v = add_vertex(p), end = face_halfedge_[f];
    std::uint32_t h = halfedges_[end].next, old = new_edge(halfedges_[end].vertex, v);
    link(end, old);
    halfedges_[old].face = f;
    old ^= 1;
    while (h != end) {
      const std::uint32_t after = halfedges_[h].next, face = new_face(), spoke = new_edge(halfedges_[h].vertex, v);
      face_halfedge_[face] = h;
      link(spoke, old);
      link(old, h);
      link(h, spoke);
      halfedges_[spoke].face = halfedges_[old].face = halfedges_[h].face = face;
      old = spoke ^ 1;
      h = after;
    }
    link(old, end);
    link(halfedges_[end].next, old);
    halfedges_[old].face = f;
    vertex_halfedge_[v] = old;
  }

  // TriConnectivity::split(EdgeHandle, VertexHandle).
  void edge_split(std::uint32_t e, const geometry::Point& p) {
    const std::uint32_t v = add_vertex(p), h0 = 2 * e, o0 = h0 + 1, v2 = halfedges_[o0].vertex;
    const std::uint32_t e1 = new_edge(v, v2), t1 = e1 ^ 1, f0 = halfedges_[h0].face, f3 = halfedges_[o0].face;
    vertex_halfedge_[v] = h0;
    halfedges_[o0].vertex = v;
    if (f0 != kNone) {
      const std::uint32_t h1 = halfedges_[h0].next, h2 = halfedges_[h1].next;
      const std::uint32_t e0 = new_edge(v, halfedges_[h1].vertex), t0 = e0 ^ 1, f1 = new_face();
      face_halfedge_[f0] = h0;
      face_halfedge_[f1] = h2;
      halfedges_[h1].face = halfedges_[t0].face = halfedges_[h0].face = f0;
      halfedges_[h2].face = halfedges_[t1].face = halfedges_[e0].face = f1;
      triangle(h0, h1, t0);
      triangle(e0, h2, t1);
    } else {
      link(halfedges_[h0].prev, t1);
      link(t1, h0);
    }
    if (f3 != kNone) {
      const std::uint32_t o1 = halfedges_[o0].next, o2 = halfedges_[o1].next;
      const std::uint32_t e2 = new_edge(v, halfedges_[o1].vertex), t2 = e2 ^ 1, f2 = new_face();
      face_halfedge_[f2] = o1;
      face_halfedge_[f3] = o0;
      halfedges_[o1].face = halfedges_[t2].face = halfedges_[e1].face = f2;
      halfedges_[o2].face = halfedges_[o0].face = halfedges_[e2].face = f3;
      triangle(e1, o1, t2);
      triangle(o0, e2, o2);
    } else {
      link(e1, halfedges_[o0].next);
      link(o0, e1);
      vertex_halfedge_[v] = e1;
    }
    if (vertex_halfedge_[v2] == h0) vertex_halfedge_[v2] = t1;
  }

  // TriConnectivity::flip.
  void flip(std::uint32_t e) {
    const std::uint32_t a0 = 2 * e, b0 = a0 + 1, a1 = halfedges_[a0].next, a2 = halfedges_[a1].next;
    const std::uint32_t b1 = halfedges_[b0].next, b2 = halfedges_[b1].next;
    const std::uint32_t va0 = halfedges_[a0].vertex, vb0 = halfedges_[b0].vertex;
    const std::uint32_t fa = halfedges_[a0].face, fb = halfedges_[b0].face;
    halfedges_[a0].vertex = halfedges_[a1].vertex;
    halfedges_[b0].vertex = halfedges_[b1].vertex;
    triangle(a0, a2, b1);
    triangle(b0, b2, a1);
    halfedges_[a1].face = fb;
    halfedges_[b1].face = fa;
    face_halfedge_[fa] = a0;
    face_halfedge_[fb] = b0;
    if (vertex_halfedge_[va0] == b0) vertex_halfedge_[va0] = a1;
    if (vertex_halfedge_[vb0] == a0) vertex_halfedge_[vb0] = b1;
  }

  std::size_t n_faces() const { return face_halfedge_.size(); }
  std::size_t n_vertices() const { return points_.size(); }
  std::uint32_t outgoing(std::uint32_t v) const { return vertex_halfedge_[v]; }
  // In geometry::face_corners' order.
  std::array<std::uint32_t, 3> corners(std::uint32_t f) const {
    const std::uint32_t h = face_halfedge_[f];
    return {halfedges_[h].vertex, halfedges_[halfedges_[h].next].vertex, halfedges_[h ^ 1].vertex};
  }

 private:
  template <typename Handle>
  static std::uint32_t handle(Handle h) {
    return h.is_valid() ? static_cast<std::uint32_t>(h.idx()) : kNone;
  }
  static Halfedge record(const geometry::Mesh& mesh, geometry::Mesh::HalfedgeHandle h) {
    return {handle(mesh.to_vertex_handle(h)), handle(mesh.next_halfedge_handle(h)),
            handle(mesh.prev_halfedge_handle(h)), handle(mesh.face_handle(h))};
  }
  template <typename T>
  static void room(std::vector<T>& v, std::size_t n, bool touch) {
    v.reserve(n);
    if (!touch) return;
    v.resize(n);
    v.clear();
  }
  void link(std::uint32_t h, std::uint32_t next) {
    halfedges_[h].next = next;
    halfedges_[next].prev = h;
  }
  void triangle(std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    link(a, b);
    link(b, c);
    link(c, a);
  }
  std::uint32_t add_vertex(const geometry::Point& p) {
    points_.push_back(p);
    vertex_halfedge_.push_back(kNone);
    vertex_status_.push_back(0);
    return static_cast<std::uint32_t>(points_.size() - 1);
  }
  std::uint32_t new_edge(std::uint32_t from, std::uint32_t to) {
    const auto h = static_cast<std::uint32_t>(halfedges_.size());
    halfedges_.push_back({to, kNone, kNone, kNone});
    halfedges_.push_back({from, kNone, kNone, kNone});
    edge_status_.push_back(0);
    halfedge_status_.insert(halfedge_status_.end(), 2, 0);
    return h;
  }
  std::uint32_t new_face() {
    face_halfedge_.push_back(kNone);
    normals_.push_back(geometry::Point(0, 0, 0));
    face_status_.push_back(0);
    return static_cast<std::uint32_t>(face_halfedge_.size() - 1);
  }

  std::vector<geometry::Point> points_, normals_;
  std::vector<std::uint32_t> vertex_halfedge_, face_halfedge_;
  std::vector<Halfedge> halfedges_;
  std::vector<std::uint32_t> vertex_status_, edge_status_, halfedge_status_, face_status_;
};

// The engine's fold repairs in `ops`, as OpenMesh's replay (on a copy of the base) leaves them.
inline std::vector<LeanKernel::PatchWrite> fold_repairs(std::span<const client::MeshOp> ops, geometry::Mesh mesh) {
  using Kind = client::MeshOp::Kind;
  std::vector<LeanKernel::PatchWrite> repairs;
  std::size_t done = 0;
  for (std::size_t last = 0; last < ops.size(); ++last) {
    if (ops[last].kind != Kind::rewire_face || (last + 1 < ops.size() && ops[last + 1].kind == Kind::rewire_face))
      continue;
    std::size_t first = last;
    while (first > done && ops[first - 1].kind == Kind::rewire_face) --first;
    client::replay(ops.subspan(done, last + 1 - done), mesh);
    std::vector<geometry::Mesh::FaceHandle> faces;
    for (std::size_t k = first; k <= last; ++k) faces.push_back(geometry::Mesh::FaceHandle(ops[k].handle));
    repairs.push_back(LeanKernel::capture(mesh, faces));
    done = last + 1;
  }
  return repairs;
}

// client::replay on the lean kernel, with fold_repairs(ops)'s patches copied in.
inline void replay(std::span<const client::MeshOp> ops, std::span<const LeanKernel::PatchWrite> repairs,
                   LeanKernel& kernel) {
  using Kind = client::MeshOp::Kind;
  std::size_t next_repair = 0;
  for (std::size_t i = 0; i < ops.size(); ++i) {
    const auto handle = static_cast<std::uint32_t>(ops[i].handle);
    switch (ops[i].kind) {
      case Kind::face_split:
        kernel.face_split(handle, ops[i].point);
        break;
      case Kind::edge_split:
        kernel.edge_split(handle, ops[i].point);
        break;
      case Kind::flip:
        kernel.flip(handle);
        break;
      case Kind::rewire_face:
        if (i + 1 == ops.size() || ops[i + 1].kind != Kind::rewire_face) kernel.apply(repairs[next_repair++]);
        break;
    }
  }
}

// Whether the kernel holds mesh's faces, each with the same corners in the same order, and
// each vertex leaves by the same halfedge.
inline bool same_mesh(const LeanKernel& kernel, const geometry::Mesh& mesh) {
  if (kernel.n_faces() != mesh.n_faces() || kernel.n_vertices() != mesh.n_vertices()) return false;
  for (auto v : mesh.vertices())
    if (kernel.outgoing(static_cast<std::uint32_t>(v.idx())) !=
        static_cast<std::uint32_t>(mesh.halfedge_handle(v).idx()))
      return false;
  for (std::size_t f = 0; f < mesh.n_faces(); ++f) {
    const auto c = geometry::face_corners(mesh, geometry::Mesh::FaceHandle(static_cast<int>(f)));
    const std::array<std::uint32_t, 3> want{static_cast<std::uint32_t>(c[0].idx()),
                                            static_cast<std::uint32_t>(c[1].idx()),
                                            static_cast<std::uint32_t>(c[2].idx())};
    if (kernel.corners(static_cast<std::uint32_t>(f)) != want) return false;
  }
  return true;
}

}  // namespace meshcast::bench
