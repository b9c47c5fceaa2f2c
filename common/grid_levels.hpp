// Voxel grids over one mesh at cell edges h, 2h, 4h, ..., for nearest-face queries whose
// answer may lie far away (surface_distance's samples on a mesh far from the other one).
#pragma once

#include <optional>
#include <vector>

#include "common/mesh.hpp"
#include "common/voxel_grid.hpp"
#include "proto/types.hpp"

namespace meshcast::geometry {

// The fine grid (edge h) is sized by the resolution rule for kFiner × the face count; each
// coarser one is built when a query first needs it, and only that one (a query with no bound
// takes the coarsest: the levels in between cost a listing of every face each, 2-7 s in all
// for a 3.3M-face mesh, and samples near the surface never use most of them). A nearest-face
// query is exact on any of them; only its cost differs: on a grid of edge c a query whose
// answer lies at distance D scans about (2D/c + 1)³ voxels, and each voxel lists about
// (c/h)² × 2.5 faces. So a query with a known upper bound on D goes to the finest grid whose
// cell is at least D / kReach.
class GridLevels {
 public:
  // Voxels of ~2.5 face areas instead of 20, so a query near the surface tests a few faces
  // instead of dozens.
  static constexpr std::size_t kFiner = 8;
  static constexpr double kReach = 4;  // at most ~(2·4 + 1)³ = 729 voxels per query
  static constexpr int kMaxLevels = 12;

  // `mesh` must outlive this, unchanged; every query point should lie in `box`.
  GridLevels(const proto::Box& box, const Mesh& mesh);
  // With the mesh's surface_size known (on a large mesh a pass over it costs about as much as
  // a tenth of the listing).
  GridLevels(const proto::Box& box, const Mesh& mesh, const SurfaceSize& size);
  // The fine grid's voxel edge for `mesh` in `box`, the one the constructor uses: known
  // before any face is listed (a lost perimeter floor shows here, not as a listing that never ends).
  static double fine_cell_size(const proto::Box& box, const Mesh& mesh);
  static double fine_cell_size(const proto::Box& box, const Mesh& mesh, const SurfaceSize& size);

  // Exact nearest face to p; `bound` is an upper bound on its distance (infinity if unknown).
  std::optional<FaceHit> nearest(const Point& p, double bound);

  const VoxelGrid& finest() const { return *grids_[0]; }
  int levels() const { return static_cast<int>(grids_.size()); }
  int levels_built() const;

 private:
  double cell(int level) const;
  VoxelGrid& grid(int level);

  proto::Box box_;
  const Mesh& mesh_;
  std::vector<std::optional<VoxelGrid>> grids_;  // one per level, empty until first used
};

}  // namespace meshcast::geometry
