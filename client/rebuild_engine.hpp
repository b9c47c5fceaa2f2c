// The client's rebuild engine (§3.2–3.3): inserts stream vertices into the base mesh, by a
// 1-to-3 split of the nearest triangle or a split of the nearest feature edge, then restores
// the normal form by greedy FIFO edge flipping under the announced criterion. No I/O.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <utility>
#include <vector>

#include "client/region_of_interest.hpp"
#include "common/mesh.hpp"
#include "common/voxel_grid.hpp"
#include "proto/types.hpp"

namespace meshcast::client {

// What insert() did with a point.
enum class InsertResult {
  inserted,     // a new vertex: 1-to-3 face split, or an edge split (feature or fallback, below)
  coincident,   // within 1e-9 of the box diagonal of an existing vertex: nothing to add
  outside_roi,  // outside the region of interest: discarded on purpose
  outside_box,  // outside the announced box, or not finite (NaN, ±inf): discarded
  rejected,     // no split would be valid (all would fold or be degenerate), the mesh has no
                // faces, or the vertex cap (memory bound) is reached: discarded
};

struct EngineStats {
  std::size_t inserted = 0, coincident = 0, outside_roi = 0, outside_box = 0, rejected = 0, flips = 0,
              budget_exhausted = 0;
  std::size_t feature_splits = 0;  // inserted vertices that split a feature edge
  std::size_t edge_splits = 0;     // normal vertices that split a non-feature edge (closest point on an edge)
  std::size_t unfolded = 0;        // folded patches re-triangulated (fold_repair.hpp)
  std::size_t grid_coarsened = 0;  // times the voxel grid doubled its voxel edge (its entry cap)
  std::size_t grid_refined = 0;    // times it was made finer for the faces the mesh has grown to
};

// One topological change as the engine made it on OpenMesh; see RebuildEngine::record_ops.
struct MeshOp {
  // rewire_face: one face of an unfolded patch (fold_repair.hpp); a patch's faces come in a row.
  enum class Kind : std::uint8_t { face_split, edge_split, flip, rewire_face };
  Kind kind;
  int handle;              // the face split or rewired, or the edge split or flipped
  geometry::Point point;   // the new vertex, for a split; the face's new corners' indices, for a rewire
};

// Redoes `ops` on `mesh`, a copy of the engine's base mesh: the same mesh, by OpenMesh alone.
void replay(std::span<const MeshOp> ops, geometry::Mesh& mesh);

struct StreamPoint {
  geometry::Point position;
  bool feature = false;
};

// Where each kind of point goes (the cases the issue asks to document):
// - Normal point: the nearest face f (exact point–triangle distance through the voxel grid).
//   If p's projection onto f's plane lies inside f (every new triangle keeps a positive share
//   of f's projected area), f is split 1-to-3 at p. Otherwise p's closest point is on or next
//   to an edge or a corner of f: the engine tries, in order, a split of that edge (never a
//   feature edge: a normal vertex must not cut a feature line), a 1-to-3 split of the face
//   across it, and the faces and edges around the nearest corner; each is checked the same
//   way against the faces it replaces. If none is valid, the point is `rejected`.
// - Feature point: the nearest feature edge (a, b) is split at p and both halves stay
//   feature edges. If p is within the coincidence distance of a or b it is `coincident`;
//   if the split would fold a triangle (p beyond the end of the edge, or far off it) or no
//   feature edge exists, p is inserted as a normal point (and not tagged).
// - A point on an existing vertex: `coincident`. On an edge: the edge split (normal points
//   only if the edge is not a feature edge). Outside the box or NaN: `outside_box`.
// In every case a new triangle has positive area and faces the way the replaced one did,
// so no split or flip makes a degenerate triangle or a fold-over, and no NaN enters the mesh.
//
// Folds: a point that arrives before the coarser points around it (random order, a client
// that tuned in mid-cycle, heavy loss) can leave a flap folded back onto the surface, which
// no single flip can undo (the quad is not convex). After the flips, a non-feature edge of the
// insertion that creases past 60° has its patch re-triangulated in projection
// (fold_repair.hpp), then the flips run again (their budget anew). One attempt per insertion,
// at its sharpest such edge.
//
// Memory: the mesh is reserved for `expected_vertices` (the final vertex count, base
// included) and the engine refuses vertices beyond 2 × max(expected_vertices, base
// vertices) + 64 (`rejected`). Per vertex of the rebuilt mesh: OpenMesh's arrays take
// 228 bytes (vertex 32, 3 edges × (2 halfedges × 20 + 4), 2 faces × 32 with the normal),
// the voxel grid about 20 (block lists, and the hash table of their heads; 248 in all on the
// 1M stream); see memory_bytes(). The grid's resolution is for 4 × the faces the mesh has,
// up to the expected final count, and is made finer as it grows: an announced count alone
// sizes no memory (the reservations are address space until used). The grid's lists never
// hold more than 16 entries per expected face: past that it doubles its voxel edge (a hostile
// stream's huge faces).
class RebuildEngine {
 public:
  RebuildEngine(geometry::Mesh base, const proto::Box& box, const proto::FlipParams& params,
                std::size_t expected_vertices, std::optional<RegionOfInterest> roi = std::nullopt);

  InsertResult insert(const geometry::Point& p, bool feature);
  // One VERTICES packet: the points are inserted in spatial (Morton) order for locality.
  void insert_batch(std::span<const StreamPoint> points);

  const geometry::Mesh& mesh() const { return mesh_; }
  const geometry::VoxelGrid& grid() const { return grid_; }
  const EngineStats& stats() const { return stats_; }
  std::size_t memory_bytes() const;
  std::size_t feature_edge_count() const { return feature_edges_; }
  std::size_t vertex_cap() const { return vertex_cap_; }
  // From now on, append every split and flip to *log (nullptr: stop). bench/rebuild replays
  // them on a bare copy of the base mesh to time OpenMesh's share of an insertion.
  void record_ops(std::vector<MeshOp>* log) { ops_ = log; }

 private:
  // The outcome for a point outside the box or the region of interest (counted); nullopt to keep it.
  std::optional<InsertResult> discard(const geometry::Point& p);
  InsertResult insert_kept(const geometry::Point& p, bool feature);
  InsertResult insert_normal(const geometry::Point& p);
  InsertResult insert_feature(const geometry::Point& p);
  bool try_face_split(geometry::Mesh::FaceHandle f, const geometry::Point& p);
  bool try_edge_split(geometry::Mesh::EdgeHandle e, const geometry::Point& p);
  void attach_new_vertex(geometry::Mesh::VertexHandle v);
  void restore_normal_form();
  void enqueue(geometry::Mesh::EdgeHandle e);
  void clear_queue();
  void unfold();
  bool adjacent(geometry::Mesh::VertexHandle c, geometry::Mesh::VertexHandle d) const;
  void touch(geometry::Mesh::FaceHandle f, bool listed);
  void update_grid();
  bool coarsen_grid_for(const std::array<geometry::Point, 3>& at);
  void refine_grid();
  void set_normal(geometry::Mesh::FaceHandle f);
  bool coincides(const geometry::Point& p, geometry::Mesh::VertexHandle v) const;

  geometry::Mesh mesh_;
  proto::Box box_;
  proto::FlipParams params_;
  std::optional<RegionOfInterest> roi_;
  geometry::VoxelGrid grid_;
  EngineStats stats_;
  double coincident_sq_ = 0;
  std::size_t vertex_cap_ = 0;
  std::size_t grid_entry_cap_ = 0;
  proto::Box grid_box_;
  std::size_t final_faces_ = 0;  // the faces expected once every announced vertex is in
  std::size_t grid_faces_ = 0;   // the faces the grid's resolution is for, at most final_faces_
  std::size_t feature_edges_ = 0;
  // Reused on every insertion: nothing is allocated per point once they have grown.
  std::vector<geometry::Mesh::EdgeHandle> queue_;
  // Faces the current insertion changed, with the corners the grid lists them by (`listed`;
  // a new face is not listed yet). Nothing queries the grid while a split and its flips run,
  // so it is brought up to date once per insertion (update_grid) instead of on every flip.
  struct TouchedFace {
    geometry::Mesh::FaceHandle face;
    bool listed = false;
    std::array<geometry::Mesh::VertexHandle, 3> corners;
  };
  std::vector<TouchedFace> touched_;
  std::vector<std::pair<std::uint64_t, std::uint32_t>> order_;
  std::vector<MeshOp>* ops_ = nullptr;
};

}  // namespace meshcast::client
