#include "common/grid_levels.hpp"

#include <algorithm>
#include <cmath>

namespace meshcast::geometry {

double GridLevels::fine_cell_size(const proto::Box& box, const Mesh& mesh) {
  // The perimeter too, not the area alone: slivers with next to no area would otherwise get
  // voxels so small that each is listed in millions of them (voxel_grid.hpp).
  const auto size = surface_size(mesh);
  return VoxelGrid::cell_size_for(box, size.area, size.perimeter, kFiner * mesh.n_faces());
}

GridLevels::GridLevels(const proto::Box& box, const Mesh& mesh) : box_(box), mesh_(mesh) {
  grids_.emplace_back(box, fine_cell_size(box, mesh));
  grids_[0].add_all(mesh);
  const auto dims = grids_[0].dims();
  const int widest = std::max({dims[0], dims[1], dims[2]});
  // Coarser levels only while they still split the box (down to a few voxels across).
  for (int cells = widest; cells > 4 && levels_ < kMaxLevels; cells /= 2) ++levels_;
}

std::optional<FaceHit> GridLevels::nearest(const Point& p, double bound) {
  int level = 0;
  while (level + 1 < levels_ && bound > kReach * cell(level)) ++level;
  return grid(level).nearest_face(mesh_, p);
}

double GridLevels::cell(int level) const { return std::ldexp(grids_[0].cell_size(), level); }

VoxelGrid& GridLevels::grid(int level) {
  while (static_cast<int>(grids_.size()) <= level) {
    grids_.emplace_back(box_, cell(static_cast<int>(grids_.size())));
    grids_.back().add_all(mesh_);
  }
  return grids_[level];
}

}  // namespace meshcast::geometry
