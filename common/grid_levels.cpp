#include "common/grid_levels.hpp"

#include <algorithm>
#include <cmath>

namespace meshcast::geometry {

double GridLevels::fine_cell_size(const proto::Box& box, const Mesh& mesh) {
  return fine_cell_size(box, mesh, surface_size(mesh));
}

double GridLevels::fine_cell_size(const proto::Box& box, const Mesh& mesh, const SurfaceSize& size) {
  // The perimeter too, not the area alone: slivers with next to no area would otherwise get
  // voxels so small that each is listed in millions of them (voxel_grid.hpp).
  return VoxelGrid::cell_size_for(box, size.area, size.perimeter, kFiner * mesh.n_faces());
}

GridLevels::GridLevels(const proto::Box& box, const Mesh& mesh) : GridLevels(box, mesh, surface_size(mesh)) {}

GridLevels::GridLevels(const proto::Box& box, const Mesh& mesh, const SurfaceSize& size) : box_(box), mesh_(mesh) {
  grids_.emplace_back(std::in_place, box, fine_cell_size(box, mesh, size));
  grids_[0]->fill(mesh);
  const auto dims = grids_[0]->dims();
  const int widest = std::max({dims[0], dims[1], dims[2]});
  // Coarser levels only while they still split the box (down to a few voxels across).
  for (int cells = widest; cells > 4 && levels() < kMaxLevels; cells /= 2) grids_.emplace_back();
}

std::optional<FaceHit> GridLevels::nearest(const Point& p, double bound) {
  int level = 0;
  while (level + 1 < levels() && bound > kReach * cell(level)) ++level;
  return grid(level).nearest_face(mesh_, p);
}

int GridLevels::levels_built() const {
  return static_cast<int>(std::count_if(grids_.begin(), grids_.end(), [](const auto& g) { return g.has_value(); }));
}

double GridLevels::cell(int level) const { return std::ldexp(grids_[0]->cell_size(), level); }

VoxelGrid& GridLevels::grid(int level) {
  auto& g = grids_[level];
  if (!g) {
    g.emplace(box_, cell(level));
    g->fill(mesh_);
  }
  return *g;
}

}  // namespace meshcast::geometry
