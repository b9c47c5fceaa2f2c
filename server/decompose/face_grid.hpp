// A uniform grid of the mesh's faces for the exact nearest-triangle tests of decomposition:
// sparse (hashed cells), updated face by face as collapses change the mesh.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "common/mesh.hpp"

namespace meshcast::server {

// Each face is listed in every cell its bounding box meets, so a face within distance r of p
// is always found among the cells that meet the box [p - r, p + r].
class FaceGrid {
 public:
  // Lists every live face of `mesh` in cells of edge length `cell` (> 0).
  void build(const geometry::Mesh& mesh, double cell);
  // (Re-)lists f at its current position.
  void insert(const geometry::Mesh& mesh, geometry::Mesh::FaceHandle f);
  void remove(geometry::Mesh::FaceHandle f);

  // Calls visit(FaceHandle) once per face whose bounding box meets [lo, hi] until visit
  // returns true; returns whether it did.
  template <class Visit>
  bool find(const geometry::Point& lo, const geometry::Point& hi, Visit&& visit);

  double cell() const { return cell_; }
  std::size_t faces() const { return listed_; }

 private:
  using Cell = std::array<int, 3>;
  struct Range {
    Cell lo{0, 0, 0}, hi{-1, -1, -1};
    bool listed = false;
  };

  Cell cell_of(const geometry::Point& p) const;
  static std::uint64_t key(const Cell& c);
  // Index of the cell's bucket, or -1 (create = false) when the cell was never used.
  std::int64_t bucket(const Cell& c, bool create);
  void grow();

  double cell_ = 1;
  geometry::Point origin_{0, 0, 0};
  std::vector<std::uint64_t> keys_;     // open addressing, kEmpty marks a free slot
  std::vector<std::uint32_t> slots_;    // slot -> bucket index
  std::vector<std::vector<std::uint32_t>> buckets_;  // face indices per used cell
  std::vector<Cell> bucket_cells_;
  std::vector<Range> ranges_;           // per face
  // Per face, its bounding box rounded outwards to float: a cheap, conservative reject of the
  // faces that merely share a cell with the query box.
  std::vector<std::array<float, 6>> boxes_;
  std::vector<std::uint32_t> stamp_;    // per face, to visit each face once per query
  std::uint32_t query_ = 0;
  std::size_t listed_ = 0;
};

template <class Visit>
bool FaceGrid::find(const geometry::Point& lo, const geometry::Point& hi, Visit&& visit) {
  if (++query_ == 0) {
    std::fill(stamp_.begin(), stamp_.end(), 0);
    query_ = 1;
  }
  const Cell a = cell_of(lo), b = cell_of(hi);
  const auto visit_bucket = [&](std::size_t i) {
    for (std::uint32_t f : buckets_[i]) {
      if (stamp_[f] == query_) continue;
      stamp_[f] = query_;
      const auto& box = boxes_[f];
      if (box[0] > hi[0] || box[1] > hi[1] || box[2] > hi[2] || box[3] < lo[0] || box[4] < lo[1] || box[5] < lo[2])
        continue;
      if (visit(geometry::Mesh::FaceHandle(static_cast<int>(f)))) return true;
    }
    return false;
  };
  const double cells = double(b[0] - a[0] + 1) * double(b[1] - a[1] + 1) * double(b[2] - a[2] + 1);
  if (cells > double(buckets_.size())) {
    // A box wider than the occupied grid: scanning the used cells is cheaper than probing.
    for (std::size_t i = 0; i < buckets_.size(); ++i) {
      const Cell& c = bucket_cells_[i];
      if (c[0] < a[0] || c[0] > b[0] || c[1] < a[1] || c[1] > b[1] || c[2] < a[2] || c[2] > b[2]) continue;
      if (visit_bucket(i)) return true;
    }
    return false;
  }
  for (int x = a[0]; x <= b[0]; ++x)
    for (int y = a[1]; y <= b[1]; ++y)
      for (int z = a[2]; z <= b[2]; ++z) {
        const auto i = bucket({x, y, z}, false);
        if (i >= 0 && visit_bucket(static_cast<std::size_t>(i))) return true;
      }
  return false;
}

}  // namespace meshcast::server
