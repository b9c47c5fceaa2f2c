// A uniform voxel grid over a box in which each voxel lists the faces that intersect it
// (exact separating-axis test), with incremental add/remove and nearest face / feature edge queries (§3.3.1).
#pragma once

#include <array>
#include <bit>
#include <cstdint>
#include <optional>
#include <span>
#include <utility>
#include <vector>

#include "common/mesh.hpp"
#include "proto/types.hpp"

namespace meshcast::geometry {

struct FaceHit {
  Mesh::FaceHandle face;
  Point point;                          // closest point on the face
  double squared_distance = 0;
  std::array<double, 3> barycentric{};  // of `point`, in the order of face_corners(mesh, face)
};

struct FeatureEdgeHit {
  Mesh::HalfedgeHandle halfedge;  // from -> to; point = from + t (to - from)
  Point point;
  double squared_distance = 0;
  double t = 0;
};

// The corners of a triangle in the order the grid and the engine use: to-vertices of
// halfedge h, next(h), next(next(h)) with h = halfedge_handle(f).
std::array<Mesh::VertexHandle, 3> face_corners(const Mesh& mesh, Mesh::FaceHandle f);

// A mesh's surface area and its faces' summed perimeters (faces with a non-finite one
// skipped): what the resolution rule below goes by.
struct SurfaceSize {
  double area = 0, perimeter = 0;
};
SurfaceSize surface_size(const Mesh& mesh);

// Resolution rule: cubic voxels of edge h with h² = kFaceAreasPerVoxel · A / F, A the surface
// area and F the face count the grid is made for, so that a voxel's slice of the surface holds
// about kFaceAreasPerVoxel such faces (the rebuild engine makes it for 4 × the faces its mesh
// has, up to the expected final count, and makes it finer as the mesh grows). Only the voxels that list a face take
// memory (a hash table of list heads), so the box's empty space costs nothing and h need not
// grow with it; h is floored so that A / h² stays below 2^26, and so that P / h, about the
// number of voxels the faces' sides cross (P their summed perimeters), stays below
// kSideVoxelsPerFace · F: slivers with next to no area (a hostile base mesh) would otherwise
// shrink h until each one is listed in millions of voxels.
class VoxelGrid {
 public:
  static constexpr double kFaceAreasPerVoxel = 20.0;
  static constexpr double kSideVoxelsPerFace = 4.0;

  VoxelGrid() = default;
  // The box is padded a little; every face added must lie inside it (faces outside are
  // still listed, in the clamped voxel of their centroid, so that nothing is lost).
  VoxelGrid(const proto::Box& box, double surface_area, double perimeter, std::size_t expected_faces);
  // Explicit voxel edge, for tests.
  VoxelGrid(const proto::Box& box, double cell_size);

  static double cell_size_for(const proto::Box& box, double surface_area, double perimeter, std::size_t expected_faces);

  // Adds or removes face `id` with corners a, b, c. remove must be called with the same
  // corners as add (positions never move, so call it before a split or flip changes the face).
  void add(std::uint32_t id, const Point& a, const Point& b, const Point& c);
  void remove(std::uint32_t id, const Point& a, const Point& b, const Point& c);
  // The face `id` had corners `was` and has `now`: only the voxels that differ are updated.
  void move(std::uint32_t id, const std::array<Point, 3>& was, const std::array<Point, 3>& now);
  void add(const Mesh& mesh, Mesh::FaceHandle f);
  void remove(const Mesh& mesh, Mesh::FaceHandle f);
  void add_all(const Mesh& mesh);
  // add_all into an empty grid, faster on a large mesh: the listings are sorted by voxel
  // first, so that each voxel is looked up once and its blocks are written together. Takes
  // 16 bytes per listing while it runs (the engine, bound in memory, uses add_all).
  void fill(const Mesh& mesh);
  // Doubles the voxel edge and lists every face of `mesh` anew; false (nothing done) once
  // one voxel holds the whole box. Answers are exact at any resolution.
  bool coarsen(const Mesh& mesh);
  // Voxels in the bounding box of triangle a, b, c: at least as many as add() would list it in.
  double voxels_spanned(const Point& a, const Point& b, const Point& c) const;
  void reserve(std::size_t faces);

  // Nearest face to p, exactly; nullopt only if the grid is empty. Exact ties go to the lower
  // face id (to the lower halfedge id for feature edges): the answer never depends on list order.
  std::optional<FaceHit> nearest_face(const Mesh& mesh, const Point& p);
  // Nearest feature edge (status(e).feature()) to p; nullopt if no face has one.
  std::optional<FeatureEdgeHit> nearest_feature_edge(const Mesh& mesh, const Point& p);

  // Faces listed in the voxel that contains p (clamped), for tests and diagnostics.
  std::vector<std::uint32_t> faces_at(const Point& p) const;
  std::size_t entries() const { return entries_; }
  // Candidates handed to the exact distance tests by all queries so far (a face listed in
  // several voxels counts once a query).
  std::size_t candidates_tested() const { return candidates_tested_; }
  std::array<int, 3> dims() const { return dims_; }
  double cell_size() const { return cell_; }
  std::size_t memory_bytes() const;

 private:
  static constexpr std::uint32_t kNone = 0xffffffffu;
  static constexpr int kBlockItems = 6;
  // Voxel lists are chains of fixed blocks from one pool: only the head block is partial,
  // so add and remove touch one block and nothing is allocated once the pool has grown.
  struct Block {
    std::uint32_t next = kNone;
    std::uint32_t count = 0;
    std::uint32_t items[kBlockItems];
  };

  void init(const proto::Box& box, double cell_size);
  std::array<int, 3> cell_of(const Point& p) const;
  // The first and last voxel of the bounding box of triangle a, b, c.
  std::pair<std::array<int, 3>, std::array<int, 3>> cell_range(const Point& a, const Point& b, const Point& c) const;
  // A voxel's number in the box (x fastest): the key of its list head.
  std::size_t index(int x, int y, int z) const {
    return static_cast<std::size_t>(x) +
           static_cast<std::size_t>(dims_[0]) * (y + static_cast<std::size_t>(dims_[1]) * z);
  }
  template <typename Visit>
  void for_each_voxel_of(const Point& a, const Point& b, const Point& c, Visit&& visit) const;
  void push(std::size_t voxel, std::uint32_t id);
  void erase(std::size_t voxel, std::uint32_t id);
  // Appends the faces of the voxel list that starts at block `head` to `out`.
  void append_list(std::uint32_t head, std::vector<std::uint32_t>& out) const;
  template <typename Test>
  bool search(const Point& p, Test&& test, double& best);
  void gather_corners(const Mesh& mesh, std::span<const std::uint32_t> ids);
  void begin_query();
  void drop_repeats();  // from batch_, the faces this query has already tested

  proto::Box box_;  // as given (made finite), without the pad
  Point origin_{0, 0, 0};
  double cell_ = 1;
  double inv_cell_ = 1;
  std::array<int, 3> dims_{0, 0, 0};
  struct Slot {
    std::uint64_t key = 0;  // voxel index + 1; 0: empty
    std::uint32_t head = kNone;
  };
  std::size_t probe(std::uint64_t key) const;  // key's slot, or the empty one where it would go
  std::uint32_t head(std::size_t voxel) const;  // kNone for a voxel never listed
  std::uint32_t& head_slot(std::size_t voxel);  // inserts the voxel; valid until the next insert
  void rehash(std::size_t slots);
  std::uint64_t slot_of(std::uint64_t key) const {
    return (key * 0x9E3779B97F4A7C15ull) >> (64 - std::countr_zero(slots_.size()));  // Fibonacci hashing
  }
  std::vector<Slot> slots_;  // a power of two, at most 3/4 used
  std::size_t used_ = 0;
  std::vector<Block> blocks_;
  std::uint32_t free_ = kNone;
  std::size_t entries_ = 0;
  std::size_t candidates_tested_ = 0;
  // Scratch, reused: a query's candidates, their halfedges and corners; move()'s voxel lists.
  std::vector<std::uint32_t> batch_;
  std::vector<Mesh::HalfedgeHandle> halfedges_;
  std::vector<std::array<Mesh::VertexHandle, 3>> corners_;
  std::vector<std::size_t> was_, now_;
  std::vector<std::pair<double, std::uint32_t>> nearest_first_;  // a scan's voxels: distance², list head
  std::vector<bool> taken_;                                      // per face id: tested by this query
  std::vector<std::uint32_t> taken_ids_;  // the faces whose bit is set, cleared when the next query begins
};

}  // namespace meshcast::geometry
