#include "common/surface_distance.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/voxel_grid.hpp"

namespace meshcast::geometry {

namespace {

bool finite(const Point& p) { return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]); }

void grow(proto::Box& box, const Mesh& mesh, bool& any) {
  for (auto v : mesh.vertices()) {
    const auto& p = mesh.point(v);
    if (!finite(p)) continue;
    for (int a = 0; a < 3; ++a) {
      box.min[a] = any ? std::min(box.min[a], p[a]) : p[a];
      box.max[a] = any ? std::max(box.max[a], p[a]) : p[a];
    }
    any = true;
  }
}

double area_of(const Mesh& mesh) {
  double area = 0;
  for (auto f : mesh.faces()) {
    const auto v = face_corners(mesh, f);
    const double a = 0.5 * ((mesh.point(v[1]) - mesh.point(v[0])) % (mesh.point(v[2]) - mesh.point(v[0]))).norm();
    if (std::isfinite(a)) area += a;
  }
  return area;
}

struct OneSided {
  double max = 0, rms = 0;
  std::size_t samples = 0;
};

// Samples `from`, measures against the grid over `to`.
OneSided one_sided(const Mesh& from, const Mesh& to, VoxelGrid& grid, std::size_t target) {
  OneSided out;
  const double total_area = area_of(from);
  if (to.n_faces() == 0) {
    out.max = out.rms = std::numeric_limits<double>::infinity();
    return out;
  }
  double sum_sq = 0, weight = 0;
  auto measure = [&](const Point& p, double w) {
    if (!finite(p)) return;
    const auto hit = grid.nearest_face(to, p);
    if (!hit) return;
    out.max = std::max(out.max, hit->squared_distance);
    sum_sq += w * hit->squared_distance;
    weight += w;
    ++out.samples;
  };
  for (auto v : from.vertices()) measure(from.point(v), 0.0);
  if (total_area > 0) {
    for (auto f : from.faces()) {
      const auto c = face_corners(from, f);
      const Point &a = from.point(c[0]), &b = from.point(c[1]), &d = from.point(c[2]);
      const double area = 0.5 * ((b - a) % (d - a)).norm();
      if (!(area > 0) || !std::isfinite(area)) continue;
      const int k = std::max(1, static_cast<int>(std::ceil(std::sqrt(area / total_area * static_cast<double>(target)))));
      const double w = area / (static_cast<double>(k) * k);
      const Point u = (b - a) / k, v = (d - a) / k;
      for (int i = 0; i < k; ++i)
        for (int j = 0; i + j < k; ++j) {
          measure(a + u * (i + 1.0 / 3) + v * (j + 1.0 / 3), w);                     // upright sub-triangle
          if (i + j < k - 1) measure(a + u * (i + 2.0 / 3) + v * (j + 2.0 / 3), w);  // inverted one
        }
    }
  }
  out.max = std::sqrt(out.max);
  out.rms = weight > 0 ? std::sqrt(sum_sq / weight) : out.max;
  return out;
}

}  // namespace

double bounding_diagonal(const Mesh& mesh) {
  proto::Box box;
  bool any = false;
  grow(box, mesh, any);
  if (!any) return 0;
  double d2 = 0;
  for (int a = 0; a < 3; ++a) d2 += (box.max[a] - box.min[a]) * (box.max[a] - box.min[a]);
  return std::sqrt(d2);
}

SurfaceDistance surface_distance(const Mesh& mesh, const Mesh& reference, std::size_t samples) {
  if (samples == 0) samples = std::clamp<std::size_t>(4 * std::max(mesh.n_faces(), reference.n_faces()), 50000, 1000000);
  proto::Box box;
  bool any = false;
  grow(box, mesh, any);
  grow(box, reference, any);
  // Both grids span both meshes, so every sample lies inside the grid it queries. The grids
  // are sized for 8× the face count: voxels of ~2.5 face areas instead of 20, so a query
  // tests a few faces instead of dozens (the grid is short-lived; memory does not matter here).
  constexpr std::size_t kFiner = 8;
  VoxelGrid to_reference(box, area_of(reference), kFiner * reference.n_faces());
  to_reference.add_all(reference);
  VoxelGrid to_mesh(box, area_of(mesh), kFiner * mesh.n_faces());
  to_mesh.add_all(mesh);

  SurfaceDistance out;
  out.diagonal = bounding_diagonal(reference);
  const double scale = out.diagonal > 0 ? 1.0 / out.diagonal : 1.0;
  const OneSided forward = one_sided(mesh, reference, to_reference, samples);
  const OneSided backward = one_sided(reference, mesh, to_mesh, samples);
  out.hausdorff_to_reference = forward.max * scale;
  out.rms_to_reference = forward.rms * scale;
  out.hausdorff_from_reference = backward.max * scale;
  out.rms_from_reference = backward.rms * scale;
  out.hausdorff = std::max(out.hausdorff_to_reference, out.hausdorff_from_reference);
  out.rms = std::max(out.rms_to_reference, out.rms_from_reference);
  out.samples = forward.samples + backward.samples;
  return out;
}

}  // namespace meshcast::geometry
