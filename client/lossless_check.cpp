#include "client/lossless_check.hpp"

#include <algorithm>
#include <future>
#include <optional>
#include <random>
#include <vector>

#include "client/rebuild_engine.hpp"
#include "common/base_mesh.hpp"
#include "common/surface_distance.hpp"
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

// Appends to `keep` the corners of the input's faces that the rebuild misses (`far`, from the
// rebuild's distance to the input), and of the rebuilt faces that stray, with the input face under each.
void name_errors(const geometry::FarFaces& far, const Mesh& rebuilt, const Mesh& input,
                 const proto::Quantizer& quantizer, std::vector<proto::QuantizedPoint>& keep) {
  auto keep_corners = [&](const Mesh& mesh, Mesh::FaceHandle f) {
    for (auto v : mesh.fv_range(f)) {
      const auto& p = mesh.point(v);
      keep.push_back(quantizer.quantize({p[0], p[1], p[2]}));
    }
  };
  for (const auto& missed : far.of_reference) keep_corners(input, missed.face);
  for (const auto& stray : far.of_mesh) {
    keep_corners(input, stray.nearest);
    keep_corners(rebuilt, stray.face);
  }
}

// One order's rebuild, measured against the input, with what it names.
struct OrderCheck {
  bool stopped = false;
  geometry::SurfaceDistance distance;
  std::vector<proto::QuantizedPoint> keep;
};

OrderCheck check_order(const proto::Stream& order, const proto::Quantizer& quantizer, const Mesh& input,
                       double tolerance, const std::atomic<bool>* stop) {
  OrderCheck out;
  const auto rebuilt = rebuild(order, quantizer, stop);
  if (!rebuilt) {
    out.stopped = true;
    return out;
  }
  geometry::FarFaces far;
  far.limit = tolerance;
  out.distance = geometry::surface_distance(*rebuilt, input, 0, &far);
  if (out.distance.hausdorff > tolerance) name_errors(far, *rebuilt, input, quantizer, out.keep);
  return out;
}

}  // namespace

geometry::LosslessVerdict check_lossless(const proto::Stream& stream, const Mesh& input, double tolerance,
                                         const std::atomic<bool>* stop) {
  const proto::Quantizer quantizer(stream.box, stream.quant_bits);
  proto::Stream shuffled = stream;
  std::mt19937_64 rng(kShuffleSeed);
  std::shuffle(shuffled.vertices.begin(), shuffled.vertices.end(), rng);
  // The two orders share nothing but their inputs (read only), so each gets a core. With the
  // naming taken from the distance measurement's own samples (it had grids and queries of its
  // own before), armadillo × Loop³ (1.66M vertices) is checked in 57 s instead of 157 s.
  auto in_random_order =
      std::async(std::launch::async, [&] { return check_order(shuffled, quantizer, input, tolerance, stop); });
  OrderCheck in_stream_order = check_order(stream, quantizer, input, tolerance, stop);
  OrderCheck random = in_random_order.get();

  geometry::LosslessVerdict verdict;
  verdict.stopped = in_stream_order.stopped || random.stopped;
  if (verdict.stopped) return verdict;
  const bool random_is_worse = random.distance.hausdorff > in_stream_order.distance.hausdorff;
  verdict.distance = random_is_worse ? random.distance : in_stream_order.distance;
  verdict.keep = std::move(in_stream_order.keep);
  verdict.keep.insert(verdict.keep.end(), random.keep.begin(), random.keep.end());
  return verdict;
}

}  // namespace meshcast::client
