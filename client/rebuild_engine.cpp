#include "client/rebuild_engine.hpp"

#include <algorithm>
#include <cmath>

#include "client/fold_repair.hpp"
#include "common/flip_criterion.hpp"
#include "common/morton.hpp"

namespace meshcast::client {

using geometry::Mesh;
using geometry::Point;

namespace {

// A new triangle must keep this share of the replaced triangle's projected area.
constexpr double kMinShare = 1e-8;

// The grid's resolution comes from the mesh's area, but a hostile stream can grow faces far
// larger than the base's (points far off a small, degenerate base): fuzz-engine found 41
// faces listed 240 MB deep, 10 s for 58 points. Past this many entries per expected face the
// grid coarsens. A real stream stays far below: about 1.5 per face once complete. The check
// comes before a face is listed (its bounding box's voxels), so one huge face cannot overshoot it.
constexpr std::size_t kGridEntriesPerFace = 16;

// The grid's resolution is for this many times the faces the mesh has (at most the expected
// final count), and is made finer each time the mesh outgrows it: so an announced count, which
// a forger sets at no cost, sizes nothing until the faces are there (one triangle under the
// default vertex cap was listed in 840k voxels: 7 s and 142 MiB from two datagrams). Answers
// are exact at any resolution, so this changes speed, never the mesh.
constexpr std::size_t kGridFacesAhead = 4;

// The triangle with cross product `cross` faces like `parent` (a cross product too) and
// keeps a positive share of its area, and has a real area against its longest side.
bool keeps_orientation(const Point& parent, const Point& u, const Point& v, const Point& w) {
  const Point cross = (v - u) % (w - u);
  if (!((cross | parent) > kMinShare * parent.sqrnorm())) return false;
  const double longest = std::max({(v - u).sqrnorm(), (w - v).sqrnorm(), (u - w).sqrnorm()});
  return geometry::has_real_area(cross.norm(), longest);
}

// The announced box, grown to hold the base mesh (the grid must contain every face).
proto::Box grid_box(const proto::Box& box, const Mesh& mesh) {
  proto::Box out = box;
  for (auto v : mesh.vertices()) {
    const auto& p = mesh.point(v);
    for (int a = 0; a < 3; ++a) {
      if (!std::isfinite(p[a])) continue;
      out.min[a] = std::min(out.min[a], p[a]);
      out.max[a] = std::max(out.max[a], p[a]);
    }
  }
  return out;
}

}  // namespace

void replay(std::span<const MeshOp> ops, Mesh& mesh) {
  PatchRetriangulation patch;
  for (std::size_t i = 0; i < ops.size(); ++i) {
    const auto& op = ops[i];
    switch (op.kind) {
      case MeshOp::Kind::face_split: mesh.split(Mesh::FaceHandle(op.handle), mesh.add_vertex(op.point)); break;
      case MeshOp::Kind::edge_split: mesh.split_edge(Mesh::EdgeHandle(op.handle), mesh.add_vertex(op.point)); break;
      case MeshOp::Kind::flip: mesh.flip(Mesh::EdgeHandle(op.handle)); break;
      case MeshOp::Kind::rewire_face:
        patch.faces.push_back(Mesh::FaceHandle(op.handle));
        patch.triangles.push_back({Mesh::VertexHandle(int(op.point[0])), Mesh::VertexHandle(int(op.point[1])),
                                   Mesh::VertexHandle(int(op.point[2]))});
        if (i + 1 == ops.size() || ops[i + 1].kind != MeshOp::Kind::rewire_face) {
          rewire(mesh, patch);
          patch = {};
        }
        break;
    }
  }
}

RebuildEngine::RebuildEngine(Mesh base, const proto::Box& box, const proto::FlipParams& params,
                             std::size_t expected_vertices, std::optional<RegionOfInterest> roi)
    : mesh_(std::move(base)), box_(box), params_(params), roi_(roi) {
  mesh_.request_face_normals();
  if (mesh_.has_vertex_status()) mesh_.garbage_collection();
  const std::size_t base_vertices = mesh_.n_vertices();
  const std::size_t expected = std::max(expected_vertices, base_vertices);
  vertex_cap_ = 2 * expected + 64;
  // Euler: a closed mesh of V vertices has about 3V edges and 2V faces.
  mesh_.reserve(expected, 3 * expected + 16, 2 * expected + 16);
  const auto size = geometry::surface_size(mesh_);
  grid_box_ = grid_box(box, mesh_);
  final_faces_ = 2 * expected;
  grid_faces_ = std::min(final_faces_, kGridFacesAhead * std::max<std::size_t>(mesh_.n_faces(), 1));
  grid_ = geometry::VoxelGrid(grid_box_, size.area, size.perimeter, grid_faces_);
  grid_.reserve(grid_faces_);
  grid_.add_all(mesh_);
  grid_entry_cap_ = kGridEntriesPerFace * final_faces_;
  for (auto f : mesh_.faces()) set_normal(f);
  for (auto e : mesh_.edges())
    if (mesh_.status(e).feature()) ++feature_edges_;
  double diag2 = 0;
  for (int a = 0; a < 3; ++a) diag2 += (box.max[a] - box.min[a]) * (box.max[a] - box.min[a]);
  coincident_sq_ = std::isfinite(diag2) ? 1e-18 * diag2 : 0.0;
  queue_.reserve(4 * static_cast<std::size_t>(params_.flip_budget) + 16);
  touched_.reserve(2 * static_cast<std::size_t>(params_.flip_budget) + 16);
}

void RebuildEngine::set_normal(Mesh::FaceHandle f) {
  const auto v = geometry::face_corners(mesh_, f);
  Point n = (mesh_.point(v[1]) - mesh_.point(v[0])) % (mesh_.point(v[2]) - mesh_.point(v[0]));
  const double len = n.norm();
  mesh_.set_normal(f, len > 0 ? n / len : Point(0, 0, 0));
}

bool RebuildEngine::coincides(const Point& p, Mesh::VertexHandle v) const {
  return (p - mesh_.point(v)).sqrnorm() <= coincident_sq_;
}

std::optional<InsertResult> RebuildEngine::discard(const Point& p) {
  for (int a = 0; a < 3; ++a) {
    // Written so that NaN fails too.
    if (!(p[a] >= box_.min[a] && p[a] <= box_.max[a])) {
      ++stats_.outside_box;
      return InsertResult::outside_box;
    }
  }
  if (roi_ && !roi_->contains(p)) {
    ++stats_.outside_roi;
    return InsertResult::outside_roi;
  }
  return std::nullopt;
}

InsertResult RebuildEngine::insert(const Point& p, bool feature) {
  if (const auto discarded = discard(p)) return *discarded;
  return insert_kept(p, feature);
}

InsertResult RebuildEngine::insert_kept(const Point& p, bool feature) {
  InsertResult r = InsertResult::rejected;
  if (mesh_.n_vertices() < vertex_cap_) r = feature && feature_edges_ > 0 ? insert_feature(p) : insert_normal(p);
  switch (r) {
    case InsertResult::inserted:
      ++stats_.inserted;
      restore_normal_form();
      unfold();
      update_grid();
      break;
    case InsertResult::coincident: ++stats_.coincident; break;
    default: ++stats_.rejected; break;
  }
  clear_queue();
  return r;
}

void RebuildEngine::insert_batch(std::span<const StreamPoint> points) {
  order_.clear();
  double scale[3];
  for (int a = 0; a < 3; ++a) {
    const double extent = box_.max[a] - box_.min[a];
    scale[a] = extent > 0 ? double(geometry::kMortonMaxCell) / extent : 0.0;
  }
  for (std::uint32_t i = 0; i < points.size(); ++i) {
    // Discarded first: a client with a small region of interest sorts only what it keeps.
    if (discard(points[i].position)) continue;
    std::uint64_t key = 0;
    for (int a = 0; a < 3; ++a) {
      const double t = (points[i].position[a] - box_.min[a]) * scale[a];
      const std::uint64_t q =
          t >= 0 ? (t < double(geometry::kMortonMaxCell) ? static_cast<std::uint64_t>(t) : geometry::kMortonMaxCell)
                 : 0u;
      key |= geometry::spread_bits(q) << a;
    }
    order_.emplace_back(key, i);
  }
  std::sort(order_.begin(), order_.end());
  for (const auto& [key, i] : order_) insert_kept(points[i].position, points[i].feature);
}

InsertResult RebuildEngine::insert_normal(const Point& p) {
  const auto hit = grid_.nearest_face(mesh_, p);
  if (!hit) return InsertResult::rejected;
  const auto corners = geometry::face_corners(mesh_, hit->face);
  for (auto v : corners)
    if (coincides(p, v)) return InsertResult::coincident;
  if (try_face_split(hit->face, p)) return InsertResult::inserted;

  // p projects outside the face: its closest point is on (or next to) an edge or a corner.
  const auto& w = hit->barycentric;
  const int low = static_cast<int>(std::min_element(w.begin(), w.end()) - w.begin());
  const int high = static_cast<int>(std::max_element(w.begin(), w.end()) - w.begin());
  const auto from = corners[(low + 1) % 3], to = corners[(low + 2) % 3];
  const auto h = mesh_.find_halfedge(from, to);
  if (h.is_valid()) {
    const auto e = mesh_.edge_handle(h);
    if (!mesh_.status(e).feature() && try_edge_split(e, p)) {
      ++stats_.edge_splits;
      return InsertResult::inserted;
    }
    const auto across = mesh_.opposite_face_handle(h);
    if (across.is_valid() && try_face_split(across, p)) return InsertResult::inserted;
  }
  const auto corner = corners[high];
  for (auto f : mesh_.vf_range(corner))
    if (f != hit->face && try_face_split(f, p)) return InsertResult::inserted;
  for (auto e : mesh_.ve_range(corner))
    if (!mesh_.status(e).feature() && try_edge_split(e, p)) {
      ++stats_.edge_splits;
      return InsertResult::inserted;
    }
  return InsertResult::rejected;
}

InsertResult RebuildEngine::insert_feature(const Point& p) {
  const auto hit = grid_.nearest_feature_edge(mesh_, p);
  if (!hit) return insert_normal(p);
  if (coincides(p, mesh_.from_vertex_handle(hit->halfedge)) || coincides(p, mesh_.to_vertex_handle(hit->halfedge)))
    return InsertResult::coincident;
  // The nearest feature edge may be far from a point that sits on some other vertex.
  if (const auto face = grid_.nearest_face(mesh_, p))
    for (auto v : geometry::face_corners(mesh_, face->face))
      if (coincides(p, v)) return InsertResult::coincident;
  if (try_edge_split(mesh_.edge_handle(hit->halfedge), p)) {
    ++stats_.feature_splits;
    return InsertResult::inserted;
  }
  return insert_normal(p);
}

bool RebuildEngine::try_face_split(Mesh::FaceHandle f, const Point& p) {
  const auto v = geometry::face_corners(mesh_, f);
  const Point &a = mesh_.point(v[0]), &b = mesh_.point(v[1]), &c = mesh_.point(v[2]);
  const Point parent = (b - a) % (c - a);
  if (!keeps_orientation(parent, a, b, p) || !keeps_orientation(parent, b, c, p) ||
      !keeps_orientation(parent, c, a, p))
    return false;
  touch(f, true);
  if (ops_) ops_->push_back({MeshOp::Kind::face_split, f.idx(), p});
  const auto vh = mesh_.add_vertex(p);
  mesh_.split(f, vh);
  attach_new_vertex(vh);
  return true;
}

bool RebuildEngine::try_edge_split(Mesh::EdgeHandle e, const Point& p) {
  const auto h0 = mesh_.halfedge_handle(e, 0), h1 = mesh_.halfedge_handle(e, 1);
  const Point &a = mesh_.point(mesh_.from_vertex_handle(h0)), &b = mesh_.point(mesh_.to_vertex_handle(h0));
  // Each side (a, b, c) becomes (a, p, c) and (p, b, c).
  for (auto h : {h0, h1}) {
    if (mesh_.is_boundary(h)) continue;
    const Point& u = mesh_.point(mesh_.from_vertex_handle(h));
    const Point& w = mesh_.point(mesh_.to_vertex_handle(h));
    const Point& c = mesh_.point(mesh_.to_vertex_handle(mesh_.next_halfedge_handle(h)));
    const Point parent = (w - u) % (c - u);
    if (!keeps_orientation(parent, u, p, c) || !keeps_orientation(parent, p, w, c)) return false;
  }
  if (mesh_.is_boundary(h0) && mesh_.is_boundary(h1)) return false;  // a dangling edge: no face to split
  (void)a;
  (void)b;
  const bool feature = mesh_.status(e).feature();
  const auto va = mesh_.from_vertex_handle(h0), vb = mesh_.to_vertex_handle(h0);
  for (auto h : {h0, h1})
    if (!mesh_.is_boundary(h)) touch(mesh_.face_handle(h), true);
  if (ops_) ops_->push_back({MeshOp::Kind::edge_split, e.idx(), p});
  const auto vh = mesh_.add_vertex(p);
  mesh_.split_edge(e, vh);
  // Both halves inherit the tag; the new spokes never carry one.
  for (auto oh : mesh_.voh_range(vh)) {
    const auto to = mesh_.to_vertex_handle(oh);
    mesh_.status(mesh_.edge_handle(oh)).set_feature(feature && (to == va || to == vb));
  }
  if (feature) {
    mesh_.status(vh).set_feature(true);
    ++feature_edges_;
  }
  attach_new_vertex(vh);
  return true;
}

// Faces around the new vertex get their normals (and go into the grid at the end of the
// insertion); the edges of its link go on the queue.
void RebuildEngine::attach_new_vertex(Mesh::VertexHandle v) {
  for (auto oh : mesh_.voh_range(v)) {
    const auto f = mesh_.face_handle(oh);
    if (!f.is_valid()) continue;
    set_normal(f);
    touch(f, false);  // the split face itself is recorded already, as listed
    enqueue(mesh_.edge_handle(mesh_.next_halfedge_handle(oh)));
  }
}

void RebuildEngine::restore_normal_form() {
  std::uint32_t flips = 0;
  auto outer = [&](Mesh::HalfedgeHandle side) {
    const auto e = mesh_.edge_handle(side);
    const auto f = mesh_.opposite_face_handle(side);
    if (mesh_.status(e).feature() || !f.is_valid()) return Point(0, 0, 0);
    return mesh_.normal(f);
  };
  for (std::size_t next = 0; next < queue_.size(); ++next) {
    const auto e = queue_[next];
    mesh_.status(e).set_tagged(false);
    if (mesh_.status(e).feature() || mesh_.is_boundary(e)) continue;
    const auto h0 = mesh_.halfedge_handle(e, 0), h1 = mesh_.halfedge_handle(e, 1);
    const auto h0n = mesh_.next_halfedge_handle(h0), h0p = mesh_.next_halfedge_handle(h0n);
    const auto h1n = mesh_.next_halfedge_handle(h1), h1p = mesh_.next_halfedge_handle(h1n);
    geometry::FlipQuad q;
    q.a = mesh_.point(mesh_.from_vertex_handle(h0));
    q.b = mesh_.point(mesh_.to_vertex_handle(h0));
    q.c = mesh_.point(mesh_.to_vertex_handle(h0n));
    q.d = mesh_.point(mesh_.to_vertex_handle(h1n));
    // Sides c-a, b-c, a-d, d-b.
    q.outer = {outer(h0p), outer(h0n), outer(h1n), outer(h1p)};
    // The topological test (no duplicate edge c-d) walks a vertex ring: do it last.
    const auto c = mesh_.to_vertex_handle(h0n), d = mesh_.to_vertex_handle(h1n);
    if (c == d || !geometry::flip_criterion(q, params_) || adjacent(c, d)) continue;
    if (flips >= params_.flip_budget) {
      ++stats_.budget_exhausted;
      break;
    }
    const auto f0 = mesh_.face_handle(h0), f1 = mesh_.face_handle(h1);
    touch(f0, true);
    touch(f1, true);
    if (ops_) ops_->push_back({MeshOp::Kind::flip, e.idx(), Point(0, 0, 0)});
    mesh_.flip(e);
    set_normal(f0);
    set_normal(f1);
    ++flips;
    for (auto side : {h0n, h0p, h1n, h1p}) enqueue(mesh_.edge_handle(side));
  }
  stats_.flips += flips;
}

// Past this crease a non-feature edge of the insertion is taken for a fold (prep tags the
// input's edges past 50° as features; bunny00's sharpest edge creases 36°). On bunny00 in
// random order (shuffle seeds 99, 2-8; stream order 0.00039% RMS), folds stayed in 5 of 8
// rebuilds at 120° (up to 0.0196%), in 2 of 8 at 90° (0.0088%, 0.00097%), in none at 60°
// (0.00038-0.00045%).
constexpr double kFoldCos = 0.5;

// One attempt per insertion, at its sharpest fold: a failed plan costs a patch's worth of
// work, and where nothing flips (hostile parameters) every insertion leaves several folds.
void RebuildEngine::unfold() {
  Mesh::EdgeHandle fold;
  double sharpest = kFoldCos;
  for (const auto& t : touched_)
    for (auto h : mesh_.fh_range(t.face)) {
      const auto across = mesh_.opposite_face_handle(h);
      if (!across.is_valid() || mesh_.status(mesh_.edge_handle(h)).feature()) continue;
      const double cos = mesh_.normal(t.face) | mesh_.normal(across);
      if (cos < sharpest) {
        sharpest = cos;
        fold = mesh_.edge_handle(h);
      }
    }
  if (!fold.is_valid()) return;
  const auto plan = plan_unfolding(mesh_, fold);
  if (!plan) return;
  for (auto g : plan->faces) touch(g, true);
  if (ops_)
    for (std::size_t k = 0; k < plan->faces.size(); ++k) {
      const auto& t = plan->triangles[k];
      ops_->push_back({MeshOp::Kind::rewire_face, plan->faces[k].idx(), Point(t[0].idx(), t[1].idx(), t[2].idx())});
    }
  rewire(mesh_, *plan);
  clear_queue();
  for (auto g : plan->faces) {
    set_normal(g);
    for (auto gh : mesh_.fh_range(g)) enqueue(mesh_.edge_handle(gh));
  }
  ++stats_.unfolded;
  restore_normal_form();
}

// An edge already waiting in the queue is not queued again: it is evaluated once, after the
// last change to its quad (a change after its evaluation queues it anew). The edge status
// bit `tagged` marks the waiting ones.
void RebuildEngine::enqueue(Mesh::EdgeHandle e) {
  auto& status = mesh_.status(e);
  if (status.tagged()) return;
  status.set_tagged(true);
  queue_.push_back(e);
}

// Empties the queue and unmarks its edges: a flip budget that ran out leaves some still waiting.
void RebuildEngine::clear_queue() {
  for (auto e : queue_) mesh_.status(e).set_tagged(false);
  queue_.clear();
}

// OpenMesh's is_flip_ok minus what the caller has checked (not boundary, c != d): whether
// c-d is an edge already. Its vertex circulator checks every handle it passes; this walk
// around c's outgoing halfedges is the same test at a fraction of the cost.
bool RebuildEngine::adjacent(Mesh::VertexHandle c, Mesh::VertexHandle d) const {
  const auto start = mesh_.halfedge_handle(c);
  auto h = start;
  do {
    if (mesh_.to_vertex_handle(h) == d) return true;
    h = mesh_.next_halfedge_handle(mesh_.opposite_halfedge_handle(h));
  } while (h != start);
  return false;
}

// The first touch records the corners the grid lists f by; the face's status bit tagged2
// marks it as recorded until update_grid. A face not yet recorded in this insertion is
// listed with its current corners, unless the insertion just created it (listed = false).
void RebuildEngine::touch(Mesh::FaceHandle f, bool listed) {
  auto& status = mesh_.status(f);
  if (status.tagged2()) return;
  status.set_tagged2(true);
  touched_.push_back({f, listed, geometry::face_corners(mesh_, f)});
}

// Each recorded face moves in the grid once, from the corners it was listed with to its final
// ones (only the voxels that differ change; a split's face keeps part of its old place): the
// same lists as removing and adding on every change.
void RebuildEngine::update_grid() {
  bool relisted = false;  // by a coarsening, every face where it lies now
  for (auto& t : touched_) {
    mesh_.status(t.face).set_tagged2(false);
    if (relisted) continue;
    const auto now = geometry::face_corners(mesh_, t.face);
    const std::array<Point, 3> at{mesh_.point(now[0]), mesh_.point(now[1]), mesh_.point(now[2])};
    if ((relisted = coarsen_grid_for(at))) continue;
    const auto id = static_cast<std::uint32_t>(t.face.idx());
    if (!t.listed) {
      grid_.add(id, at[0], at[1], at[2]);
      continue;
    }
    if (now == t.corners) continue;  // flipped back to where it was: the grid is right already
    grid_.move(id, {mesh_.point(t.corners[0]), mesh_.point(t.corners[1]), mesh_.point(t.corners[2])}, at);
  }
  touched_.clear();
  if (mesh_.n_faces() > grid_faces_ && grid_faces_ < final_faces_) refine_grid();
}

// The resolution rule for kGridFacesAhead × the faces there are, on the mesh as it is now (its
// area, and its sides for the sliver floor): every face listed anew, if that is finer than now.
void RebuildEngine::refine_grid() {
  grid_faces_ = std::min(final_faces_, kGridFacesAhead * mesh_.n_faces());
  const auto size = geometry::surface_size(mesh_);
  const double cell = geometry::VoxelGrid::cell_size_for(grid_box_, size.area, size.perimeter, grid_faces_);
  if (!(cell < grid_.cell_size())) return;
  grid_ = geometry::VoxelGrid(grid_box_, cell);
  grid_.reserve(grid_faces_);
  grid_.fill(mesh_);
  ++stats_.grid_refined;
  while (grid_.entries() > grid_entry_cap_ && grid_.coarsen(mesh_)) ++stats_.grid_coarsened;
}

// Coarsens the grid until the bounding box of a face with corners `at` fits under the entry
// cap beside what is listed; true if it did (it then lists every face anew, that one included).
bool RebuildEngine::coarsen_grid_for(const std::array<Point, 3>& at) {
  auto full = [&] {
    return double(grid_.entries()) + grid_.voxels_spanned(at[0], at[1], at[2]) > double(grid_entry_cap_);
  };
  bool coarsened = false;
  while (full() && grid_.coarsen(mesh_)) {
    ++stats_.grid_coarsened;
    coarsened = true;
  }
  return coarsened;
}

std::size_t RebuildEngine::memory_bytes() const {
  std::size_t bytes = sizeof(*this);
  for (auto it = mesh_.vprops_begin(); it != mesh_.vprops_end(); ++it)
    if (*it) bytes += (*it)->size_of();
  for (auto it = mesh_.hprops_begin(); it != mesh_.hprops_end(); ++it)
    if (*it) bytes += (*it)->size_of();
  for (auto it = mesh_.eprops_begin(); it != mesh_.eprops_end(); ++it)
    if (*it) bytes += (*it)->size_of();
  for (auto it = mesh_.fprops_begin(); it != mesh_.fprops_end(); ++it)
    if (*it) bytes += (*it)->size_of();
  // The kernel's own connectivity arrays (handles), beside the properties.
  bytes += mesh_.n_vertices() * 4 + mesh_.n_halfedges() * 16 + mesh_.n_faces() * 4;
  bytes += grid_.memory_bytes() + queue_.capacity() * sizeof(Mesh::EdgeHandle) +
           touched_.capacity() * sizeof(TouchedFace) +
           order_.capacity() * sizeof(order_[0]);
  return bytes;
}

}  // namespace meshcast::client
