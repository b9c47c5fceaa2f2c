#include "common/surface_distance.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <vector>

#include "common/grid_levels.hpp"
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

struct OneSided {
  double max = 0, rms = 0;
  std::size_t samples = 0;
};

// Samples `from` (of area `total_area`), measures against `to` (through `grids`, built over
// `to`). The distance at a point bounds the distance at a point q nearby (1-Lipschitz:
// d(q) <= d(p) + |q - p|); the bound from the face's corners and its previous sample picks
// the grid level for q. Vertices
// go in breadth-first order, so that each but the first of a component has a measured neighbour.
// Faces of `from` with a sample farther than `far_limit` go to *far (when given).
OneSided one_sided(const Mesh& from, double total_area, const Mesh& to, GridLevels& grids, std::size_t target,
                   double far_limit, std::vector<FarFaces::Face>* far) {
  OneSided out;
  if (to.n_faces() == 0) {
    out.max = out.rms = std::numeric_limits<double>::infinity();
    return out;
  }
  constexpr double kUnknown = std::numeric_limits<double>::infinity();
  double sum_sq = 0, weight = 0;
  Mesh::FaceHandle sampled;  // the face whose samples are being measured (none for vertex samples)
  // Returns the distance at p (kUnknown if p is skipped).
  auto measure = [&](const Point& p, double w, double bound) {
    if (!finite(p)) return kUnknown;
    const auto hit = grids.nearest(p, bound);
    if (!hit) return kUnknown;
    if (far && sampled.is_valid() && hit->squared_distance > far_limit * far_limit &&
        (far->empty() || far->back().face != sampled))
      far->push_back({sampled, hit->face});
    out.max = std::max(out.max, hit->squared_distance);
    sum_sq += w * hit->squared_distance;
    weight += w;
    ++out.samples;
    return std::sqrt(hit->squared_distance);
  };
  // Vertex samples weigh 0, so their order changes nothing but the cost.
  std::vector<double> at_vertex(from.n_vertices(), kUnknown);
  std::vector<char> queued(from.n_vertices(), 0);
  std::vector<Mesh::VertexHandle> queue;
  queue.reserve(from.n_vertices());
  for (auto seed : from.vertices()) {
    if (queued[seed.idx()]) continue;
    queued[seed.idx()] = 1;
    queue.clear();
    queue.push_back(seed);
    for (std::size_t next = 0; next < queue.size(); ++next) {
      const auto v = queue[next];
      const Point& p = from.point(v);
      double bound = kUnknown;
      for (auto n : from.vv_range(v)) {
        if (at_vertex[n.idx()] < kUnknown) bound = std::min(bound, at_vertex[n.idx()] + (p - from.point(n)).norm());
        if (!queued[n.idx()]) {
          queued[n.idx()] = 1;
          queue.push_back(n);
        }
      }
      at_vertex[v.idx()] = measure(p, 0.0, bound);
    }
  }
  // Sampling budget: when there are more faces than the target, a face whose share of the
  // samples is e < 1 is sampled (once, at its centroid, weighted area / e) only when the running
  // sum of those shares crosses an integer: a deterministic, area-weighted subset.
  const bool budget = from.n_faces() > target;
  double share_sum = 0;
  if (total_area > 0) {
    for (auto f : from.faces()) {
      const auto c = face_corners(from, f);
      const Point &a = from.point(c[0]), &b = from.point(c[1]), &d = from.point(c[2]);
      const double area = 0.5 * ((b - a) % (d - a)).norm();
      if (!(area > 0) || !std::isfinite(area)) continue;
      sampled = f;
      Point previous(0, 0, 0);
      double at_previous = kUnknown;  // the face's previous sample
      auto bound = [&](const Point& p) {
        double best = at_previous < kUnknown ? at_previous + (p - previous).norm() : kUnknown;
        for (int i = 0; i < 3; ++i)
          if (at_vertex[c[i].idx()] < kUnknown)
            best = std::min(best, at_vertex[c[i].idx()] + (p - from.point(c[i])).norm());
        return best;
      };
      const double share = area / total_area * static_cast<double>(target);
      if (budget && share < 1) {
        share_sum += share;
        if (share_sum < 1) continue;
        share_sum -= 1;
        const Point centroid = (a + b + d) / 3.0;
        measure(centroid, area / share, bound(centroid));
        continue;
      }
      const int k = std::max(1, static_cast<int>(std::ceil(std::sqrt(share))));
      const double w = area / (static_cast<double>(k) * k);
      const Point u = (b - a) / k, v = (d - a) / k;
      for (int i = 0; i < k; ++i)
        for (int j = 0; i + j < k; ++j) {
          const Point up = a + u * (i + 1.0 / 3) + v * (j + 1.0 / 3);  // upright sub-triangle
          at_previous = measure(up, w, bound(up));
          previous = up;
          if (i + j < k - 1) {
            const Point down = a + u * (i + 2.0 / 3) + v * (j + 2.0 / 3);  // inverted one
            at_previous = measure(down, w, bound(down));
            previous = down;
          }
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

SurfaceDistance surface_distance(const Mesh& mesh, const Mesh& reference, std::size_t samples, FarFaces* far) {
  if (samples == 0)
    samples = std::clamp<std::size_t>(4 * std::max(mesh.n_faces(), reference.n_faces()), 50000, 1000000);
  proto::Box box;
  bool any = false;
  grow(box, mesh, any);
  grow(box, reference, any);
  // Both grids span both meshes, so every sample lies inside the grid it queries (the grids
  // are short-lived; their memory does not matter here).
  const SurfaceSize mesh_size = surface_size(mesh), reference_size = surface_size(reference);
  GridLevels to_reference(box, reference, reference_size);
  GridLevels to_mesh(box, mesh, mesh_size);

  SurfaceDistance out;
  out.diagonal = bounding_diagonal(reference);
  const double scale = out.diagonal > 0 ? 1.0 / out.diagonal : 1.0;
  const double far_limit = far ? far->limit * out.diagonal : 0.0;
  const OneSided forward =
      one_sided(mesh, mesh_size.area, reference, to_reference, samples, far_limit, far ? &far->of_mesh : nullptr);
  const OneSided backward =
      one_sided(reference, reference_size.area, mesh, to_mesh, samples, far_limit, far ? &far->of_reference : nullptr);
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
