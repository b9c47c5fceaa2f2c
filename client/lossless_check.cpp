#include "client/lossless_check.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <random>

#include "client/rebuild_engine.hpp"
#include "common/base_mesh.hpp"
#include "common/voxel_grid.hpp"
#include "proto/datagram.hpp"
#include "proto/packetizer.hpp"
#include "proto/quantizer.hpp"
#include "proto/vertex_packet.hpp"

namespace meshcast::client {

using geometry::Mesh;
using geometry::Point;

namespace {

// The permutation's seed: fixed, so that prep's output depends on its input only.
constexpr std::uint64_t kShuffleSeed = 1;

Point centroid(const Mesh& mesh, Mesh::FaceHandle f) {
  Point c(0, 0, 0);
  for (auto v : mesh.fv_range(f)) c += mesh.point(v);
  return c / 3;
}

// The faces of `mesh` listed in a grid, for nearest-face queries.
geometry::VoxelGrid grid_of(const Mesh& mesh, const proto::Box& box) {
  const auto size = geometry::surface_size(mesh);
  geometry::VoxelGrid grid(box, size.area, size.perimeter, mesh.n_faces());
  grid.add_all(mesh);
  return grid;
}

// Distance from p to the nearest face in `grid` (of `mesh`); infinite if it has none.
double distance(geometry::VoxelGrid& grid, const Mesh& mesh, const Point& p) {
  const auto hit = grid.nearest_face(mesh, p);
  return hit ? std::sqrt(hit->squared_distance) : std::numeric_limits<double>::infinity();
}

// What a client that hears every packet of `stream` rebuilds; nullopt once *stop is true.
std::optional<Mesh> rebuild(const proto::Stream& stream, const proto::Quantizer& quantizer,
                            const std::atomic<bool>* stop) {
  RebuildEngine engine(geometry::to_mesh(stream.base, quantizer), stream.box, stream.flip,
                       stream.base.positions.size() + stream.vertices.size());
  std::vector<StreamPoint> points;
  for (const auto& chunk : proto::packetize(stream, proto::kDefaultPacketSize).chunks)
    for (const auto& payload : chunk) {
      if (stop && stop->load()) return std::nullopt;
      const auto packet = proto::decode_vertex_packet(payload);
      if (!packet) continue;  // our own encoding: cannot happen
      points.clear();
      for (const auto& v : packet.value().vertices) {
        const auto p = quantizer.dequantize(v.position);
        points.push_back({Point(p[0], p[1], p[2]), v.feature});
      }
      engine.insert_batch(points);
    }
  return engine.mesh();
}

// Appends to `keep` the corners of the input's faces that `rebuilt` misses by more than
// `limit`, and of the rebuilt faces that stray that far, with the input face under each.
void name_errors(const Mesh& rebuilt, const Mesh& input, double limit, const proto::Box& box,
                 const proto::Quantizer& quantizer, std::vector<proto::QuantizedPoint>& keep) {
  auto keep_corners = [&](const Mesh& mesh, Mesh::FaceHandle f) {
    for (auto v : mesh.fv_range(f)) {
      const auto& p = mesh.point(v);
      keep.push_back(quantizer.quantize({p[0], p[1], p[2]}));
    }
  };
  // The grids' box holds both meshes: the stream's box is the input's.
  auto rebuilt_grid = grid_of(rebuilt, box);
  for (auto f : input.faces())
    if (distance(rebuilt_grid, rebuilt, centroid(input, f)) > limit) keep_corners(input, f);
  auto input_grid = grid_of(input, box);
  for (auto f : rebuilt.faces()) {
    const auto hit = input_grid.nearest_face(input, centroid(rebuilt, f));
    if (!hit || std::sqrt(hit->squared_distance) <= limit) continue;
    keep_corners(input, hit->face);
    keep_corners(rebuilt, f);
  }
}

}  // namespace

geometry::LosslessVerdict check_lossless(const proto::Stream& stream, const Mesh& input, double tolerance,
                                         const std::atomic<bool>* stop) {
  geometry::LosslessVerdict verdict;
  const proto::Quantizer quantizer(stream.box, stream.quant_bits);
  proto::Stream shuffled = stream;
  std::mt19937_64 rng(kShuffleSeed);
  std::shuffle(shuffled.vertices.begin(), shuffled.vertices.end(), rng);
  for (const proto::Stream* order : std::array<const proto::Stream*, 2>{&stream, &shuffled}) {
    const auto rebuilt = rebuild(*order, quantizer, stop);
    if (!rebuilt) {
      verdict.stopped = true;
      return verdict;
    }
    const auto measured = geometry::surface_distance(*rebuilt, input);
    if (order == &stream || measured.hausdorff > verdict.distance.hausdorff) verdict.distance = measured;
    if (measured.hausdorff > tolerance)
      name_errors(*rebuilt, input, tolerance * measured.diagonal, stream.box, quantizer, verdict.keep);
  }
  return verdict;
}

}  // namespace meshcast::client
