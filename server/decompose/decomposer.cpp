#include "server/decompose/decomposer.hpp"

#include <algorithm>
#include <chrono>
#include <stdexcept>

#include <OpenMesh/Tools/Decimater/ModNormalFlippingT.hh>
#include <OpenMesh/Tools/Decimater/ModQuadricT.hh>
#include <OpenMesh/Tools/Decimater/ModAspectRatioT.hh>
#include <spdlog/spdlog.h>

#include "common/base_mesh.hpp"
#include "proto/fields.hpp"
#include "proto/quantizer.hpp"
#include "server/decompose/decimater.hpp"
#include "server/decompose/mod_feature_path.hpp"
#include "server/decompose/mod_reinsertion.hpp"
#include "server/decompose/spatial_order.hpp"

namespace meshcast::server {

using geometry::Mesh;

namespace {

Mesh garbage_collected(const Mesh& input) {
  Mesh collected = input;
  collected.garbage_collection();
  return collected;
}

// §3.4: the client's min-angle flips favour round triangles, so a base mesh of slivers would
// rebuild badly. A binary floor rather than a weight (DecimaterT takes one priority module, the
// quadric): a collapse may not leave a triangle longer than 5x its height unless it improves
// the worst triangle around v0. ModRoundnessT's absolute floor instead stalls fandisk.off at
// 1,700 faces, whose crease strips need long triangles on the way down.
constexpr float kMaxAspectRatio = 5.0f;
// Collapses that turn a face normal by more than this are refused (fold-overs).
constexpr double kMaxNormalDeviationDeg = 75.0;

using Decimater = RecheckingDecimaterT<Mesh>;

// Locks the vertices whose quantized position is listed (the decimater never removes a locked
// vertex); returns how many it locked beside those the feature rules locked already.
std::size_t keep_in_base(Mesh& mesh, const std::vector<proto::QuantizedPoint>& quantized,
                         std::vector<proto::QuantizedPoint> keep) {
  std::sort(keep.begin(), keep.end());
  std::size_t locked = 0;
  for (auto v : mesh.vertices()) {
    const auto& q = quantized[static_cast<std::size_t>(v.idx())];
    if (mesh.status(v).locked() || !std::binary_search(keep.begin(), keep.end(), q)) continue;
    mesh.status(v).set_locked(true);
    ++locked;
  }
  return locked;
}

}  // namespace

Decomposition decompose(const Mesh& input, const DecomposeOptions& options) {
  return decompose(input, options, nullptr);
}

Decomposition decompose(const Mesh& input, const DecomposeOptions& options, DecomposeTrace* trace) {
  const auto start = std::chrono::steady_clock::now();
  if (options.quant_bits < proto::kMinQuantBits || options.quant_bits > proto::kMaxQuantBits)
    throw std::invalid_argument("quant bits must be in [" + std::to_string(proto::kMinQuantBits) + ", " +
                                std::to_string(proto::kMaxQuantBits) + "]");
  if (!(options.feature_angle_deg >= 0 && options.feature_angle_deg <= 180))
    throw std::invalid_argument("feature angle must be in [0, 180] degrees");
  if (input.n_vertices() == 0 || input.n_faces() == 0) throw std::invalid_argument("the mesh has no faces");

  // spatially_ordered wants a garbage-collected mesh; copy the input only if it needs collecting.
  // (Initialized, not assigned: OpenMesh's meshes have no move assignment, so that would copy.)
  Mesh mesh = input.has_vertex_status() ? spatially_ordered(garbage_collected(input)) : spatially_ordered(input);

  // Quantize first, so the positions the client receives are the ones the rules were checked on.
  std::vector<std::array<double, 3>> points;
  points.reserve(mesh.n_vertices());
  for (auto v : mesh.vertices()) {
    const auto& p = mesh.point(v);
    points.push_back({p[0], p[1], p[2]});
  }
  const proto::Box box = proto::bounding_box(points);
  const proto::Quantizer quantizer(box, options.quant_bits);
  std::vector<proto::QuantizedPoint> quantized;
  quantized.reserve(points.size());
  for (auto v : mesh.vertices()) {
    quantized.push_back(quantizer.quantize(points[static_cast<std::size_t>(v.idx())]));
    const auto p = quantizer.dequantize(quantized.back());
    mesh.set_point(v, geometry::Point(p[0], p[1], p[2]));
  }
  points.clear();
  points.shrink_to_fit();
  mesh.update_face_normals();

  const FeatureStats features = detect_features(mesh, {options.feature_angle_deg, kMinFeaturePathEdges});
  spdlog::info(
      "features: {} edges ({} boundary), {} paths, {} vertices locked; noise rule dropped {} paths of {} edges",
      features.feature_edges, features.boundary_edges, features.paths, features.locked_vertices, features.dropped_paths,
      features.dropped_edges);
  if (options.stop && options.stop->load()) throw DecomposeStopped();
  const std::size_t kept = keep_in_base(mesh, quantized, options.keep);
  std::vector<char> feature_vertex(mesh.n_vertices(), 0);
  for (auto v : mesh.vertices()) feature_vertex[static_cast<std::size_t>(v.idx())] = mesh.status(v).feature();
  if (trace) {
    trace->snapped = mesh;
    trace->features = features;
  }

  Decomposition result;
  DecomposeSummary& summary = result.summary;
  summary.input_vertices = mesh.n_vertices();
  summary.input_faces = mesh.n_faces();
  summary.feature_edges = features.feature_edges;
  summary.locked_vertices = features.locked_vertices;
  summary.kept_vertices = kept;

  // Which input vertex each survivor was: garbage collection reorders.
  OpenMesh::VPropHandleT<int> input_index;
  mesh.add_property(input_index);
  for (auto v : mesh.vertices()) mesh.property(input_index, v) = v.idx();

  std::vector<Decimater::Removal> removals;
  {
    Decimater decimater(mesh);
    // Binary modules run in the order added: cheap ones first, the grid search last.
    ModFeaturePathT<Mesh>::Handle feature_path;
    OpenMesh::Decimater::ModAspectRatioT<Mesh>::Handle roundness;
    OpenMesh::Decimater::ModNormalFlippingT<Mesh>::Handle normal_flipping;
    ModReinsertionT<Mesh>::Handle reinsertion;
    OpenMesh::Decimater::ModQuadricT<Mesh>::Handle quadric;
    decimater.add(feature_path);
    decimater.add(roundness);
    decimater.add(normal_flipping);
    decimater.add(reinsertion);
    decimater.add(quadric);
    decimater.module(roundness).set_aspect_ratio(kMaxAspectRatio);
    decimater.module(normal_flipping).set_max_normal_deviation(kMaxNormalDeviationDeg);
    decimater.set_priority_module(&decimater.module(quadric));
    if (!decimater.initialize()) throw std::logic_error("decimater modules did not initialize");
    decimater.set_stop(options.stop);
    decimater.decimate_to_faces(options.base_faces);
    if (decimater.stopped()) throw DecomposeStopped();
    removals = decimater.removals();
    summary.stopped_early = decimater.stopped_early();
  }

  proto::Stream& stream = result.stream;
  stream.model_name = proto::model_name(options.model_name);
  stream.box = box;
  stream.quant_bits = static_cast<std::uint8_t>(options.quant_bits);
  stream.flip = options.flip;
  // Transmission order is the reverse of removal order: coarse detail first (§4).
  stream.vertices.reserve(removals.size());
  for (auto it = removals.rbegin(); it != removals.rend(); ++it) {
    const auto i = static_cast<std::size_t>(it->removed.idx());
    stream.vertices.push_back({quantized[i], feature_vertex[i] != 0});
  }
  if (trace) {
    trace->removals.clear();
    trace->removals.reserve(removals.size());
    for (const auto& r : removals)
      trace->removals.push_back(
          {static_cast<std::uint32_t>(r.removed.idx()), static_cast<std::uint32_t>(r.kept.idx())});
  }

  mesh.garbage_collection();
  stream.base = geometry::to_base_mesh(mesh, quantizer);
  if (trace) {
    trace->base_to_input.clear();
    for (auto v : mesh.vertices())
      trace->base_to_input.push_back(static_cast<std::uint32_t>(mesh.property(input_index, v)));
  }
  mesh.remove_property(input_index);

  summary.base_vertices = stream.base.positions.size();
  summary.base_faces = stream.base.faces.size();
  summary.stream_vertices = stream.vertices.size();
  stream.chunk_size = static_cast<std::uint32_t>(
      options.chunk_size > 0 ? options.chunk_size : std::max<std::size_t>(1, summary.base_vertices));
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (summary.stopped_early)
    spdlog::warn("decimation stopped early at {} faces (target {}): no legal collapse left", summary.base_faces,
                 options.base_faces);
  spdlog::info("base mesh: {} vertices, {} faces; {} vertices in the stream; {:.2f} s", summary.base_vertices,
               summary.base_faces, summary.stream_vertices, summary.seconds);
  return result;
}

}  // namespace meshcast::server
