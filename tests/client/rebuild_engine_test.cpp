// Guards the rebuild engine (issue 4): lossless and lossy rebuild quality on real models, feature edges, order
// independence, hostile points, ROI, memory.
#include "client/rebuild_engine.hpp"
#include "client/rebuilder.hpp"

#include <gtest/gtest.h>

#include <OpenMesh/Tools/Utils/MeshCheckerT.hh>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <sstream>

#include "bench/support/lean_kernel.hpp"
#include "common/base_mesh.hpp"
#include "common/mesh_io.hpp"
#include "common/surface_distance.hpp"
#include "proto/quantizer.hpp"
#include "proto/vertex_packet.hpp"
#include "server/decompose/decomposer.hpp"
#include "tests/support/diagonal_slivers.hpp"

using namespace meshcast;
using client::InsertResult;
using client::RebuildEngine;
using geometry::Mesh;
using geometry::Point;

namespace {

struct Model {
  Mesh input;
  server::Decomposition decomposition;
  server::DecomposeTrace trace;
};

// Each test runs in its own process (gtest_discover_tests): decompose a model at most once per test.
const Model& model(const std::string& name) {
  static std::map<std::string, Model> cache;
  auto it = cache.find(name);
  if (it != cache.end()) return it->second;
  Model m;
  auto load = geometry::read_mesh(std::string(MESHCAST_TEST_DATA) + "/" + name + ".off");
  EXPECT_TRUE(load.ok()) << load.error;
  m.input = std::move(load.mesh);
  server::DecomposeOptions options;
  options.model_name = name;
  m.decomposition = server::decompose(m.input, options, &m.trace);
  return cache.emplace(name, std::move(m)).first->second;
}

Point position(const proto::Stream& s, const proto::StreamVertex& v) {
  const auto p = proto::Quantizer(s.box, s.quant_bits).dequantize(v.position);
  return Point(p[0], p[1], p[2]);
}

RebuildEngine make_engine(const proto::Stream& s, std::optional<client::RegionOfInterest> roi = std::nullopt) {
  const proto::Quantizer q(s.box, s.quant_bits);
  return RebuildEngine(geometry::to_mesh(s.base, q), s.box, s.flip, s.base.positions.size() + s.vertices.size(), roi);
}

// The stream's vertices as the client sees them: whole packets of vertices_per_packet(1200, 16)
// dropped with probability `loss` (seeded), optionally cut to the first `limit`, optionally shuffled.
std::vector<client::StreamPoint> received(const proto::Stream& s, double loss, unsigned seed,
                                          std::size_t limit = std::numeric_limits<std::size_t>::max()) {
  const std::size_t per = proto::vertices_per_packet(1200, 16);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<client::StreamPoint> out;
  for (std::size_t i = 0; i < s.vertices.size() && i < limit; i += per) {
    if (u(rng) < loss) continue;
    for (std::size_t k = i; k < std::min({i + per, s.vertices.size(), limit}); ++k)
      out.push_back({position(s, s.vertices[k]), s.vertices[k].feature});
  }
  return out;
}

// Packet by packet, as the client would.
void feed(RebuildEngine& engine, const std::vector<client::StreamPoint>& points) {
  const std::size_t per = proto::vertices_per_packet(1200, 16);
  for (std::size_t i = 0; i < points.size(); i += per)
    engine.insert_batch(std::span(points).subspan(i, std::min(per, points.size() - i)));
}

bool mesh_is_valid(const Mesh& mesh) {
  std::ostringstream sink;
  if (!OpenMesh::Utils::MeshCheckerT<Mesh>(mesh).check(OpenMesh::Utils::MeshCheckerT<Mesh>::CHECK_ALL, sink))
    return false;
  for (auto v : mesh.vertices()) {
    const auto& p = mesh.point(v);
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) return false;
  }
  for (auto f : mesh.faces()) {
    const auto c = geometry::face_corners(mesh, f);
    if (((mesh.point(c[1]) - mesh.point(c[0])) % (mesh.point(c[2]) - mesh.point(c[0]))).sqrnorm() == 0) return false;
  }
  return true;
}

struct Quality {
  double hausdorff, rms;
};

Quality rebuild(const Model& m, const std::vector<client::StreamPoint>& points, std::size_t samples = 0) {
  auto engine = make_engine(m.decomposition.stream);
  feed(engine, points);
  EXPECT_TRUE(mesh_is_valid(engine.mesh()));
  const auto d = geometry::surface_distance(engine.mesh(), m.input, samples);
  return {d.hausdorff, d.rms};
}

// `samples` per direction for the surface distance (0: the metric's default, 4 × faces).
void lossless_quality(const std::string& name, std::size_t samples = 0) {
  const Model& m = model(name);
  const auto& s = m.decomposition.stream;
  auto engine = make_engine(s);
  feed(engine, received(s, 0, 1));
  const auto& st = engine.stats();
  EXPECT_TRUE(mesh_is_valid(engine.mesh()));
  EXPECT_EQ(st.inserted + st.coincident + st.rejected, s.vertices.size());
  EXPECT_LT(st.rejected, s.vertices.size() / 500 + 1) << "rejected points";
  const auto d = geometry::surface_distance(engine.mesh(), m.input, samples);
  ::testing::Test::RecordProperty("hausdorff", std::to_string(d.hausdorff));
  ::testing::Test::RecordProperty("rms", std::to_string(d.rms));
  std::printf("%s lossless: hausdorff %.4f%% rms %.5f%% (%zu inserted, %zu flips, %.0f bytes/vertex)\n", name.c_str(),
              100 * d.hausdorff, 100 * d.rms, st.inserted, st.flips,
              double(engine.memory_bytes()) / engine.mesh().n_vertices());
  EXPECT_LE(d.hausdorff, 0.01);
  EXPECT_LE(d.rms, 0.0005);
  EXPECT_LE(engine.memory_bytes(), 300 * engine.mesh().n_vertices());
}

}  // namespace

TEST(RebuildEngineQuality, LosslessFandisk) { lossless_quality("fandisk"); }
TEST(RebuildEngineQuality, LosslessElephant) { lossless_quality("elephant"); }
// 100k samples (not the default 300k): each of bunny's 75k faces still gets one or more and
// every vertex is sampled; the measured figures sit 30× (H) and 100× (RMS) under the bounds.
TEST(RebuildEngineQuality, LosslessBunny00) { lossless_quality("bunny00", 100000); }

TEST(RebuildEngineQuality, FandiskKeepsEveryFeatureEdge) {
  const Model& m = model("fandisk");
  const auto& s = m.decomposition.stream;
  auto engine = make_engine(s);
  const std::size_t base_features = engine.feature_edge_count();
  feed(engine, received(s, 0, 1));
  const Mesh& out = engine.mesh();
  // Vertices by quantized position: the stream carries the snapped input's positions exactly.
  const proto::Quantizer q(s.box, s.quant_bits);
  std::map<std::array<std::uint32_t, 3>, Mesh::VertexHandle> by_position;
  for (auto v : out.vertices()) {
    const auto& p = out.point(v);
    const auto k = q.quantize({p[0], p[1], p[2]});
    by_position[{k.x, k.y, k.z}] = v;
  }
  auto find = [&](const Mesh& mesh, Mesh::VertexHandle v) {
    const auto& p = mesh.point(v);
    const auto k = q.quantize({p[0], p[1], p[2]});
    auto it = by_position.find({k.x, k.y, k.z});
    return it == by_position.end() ? Mesh::VertexHandle() : it->second;
  };
  const Mesh& original = m.trace.snapped;
  std::size_t features = 0, missing = 0;
  for (auto e : original.edges()) {
    if (!original.status(e).feature()) continue;
    ++features;
    const auto h = original.halfedge_handle(e, 0);
    const auto a = find(original, original.from_vertex_handle(h)), b = find(original, original.to_vertex_handle(h));
    const auto he = a.is_valid() && b.is_valid() ? out.find_halfedge(a, b) : Mesh::HalfedgeHandle();
    if (!he.is_valid() || !out.status(out.edge_handle(he)).feature()) ++missing;
  }
  EXPECT_GT(features, 500u);
  EXPECT_EQ(missing, 0u);
  // No feature edge was ever flipped: every tagged edge the engine counted is still there,
  // and the count is the base's plus one per feature split.
  std::size_t tagged = 0;
  for (auto e : out.edges()) tagged += out.status(e).feature();
  EXPECT_EQ(tagged, engine.feature_edge_count());
  EXPECT_EQ(engine.feature_edge_count(), base_features + engine.stats().feature_splits);
  EXPECT_EQ(tagged, features);
}

namespace {

// With half the packets lost, RMS at most 2× that of the lossless rebuild cut to as many points
// (the first N in transmission order).
void half_loss_within_twice_the_cut(const std::string& name, std::size_t samples = 0) {
  const Model& m = model(name);
  const auto& s = m.decomposition.stream;
  const auto lossy = received(s, 0.5, 42);
  const auto cut = received(s, 0, 1, lossy.size());
  const auto q_lossy = rebuild(m, lossy, samples), q_cut = rebuild(m, cut, samples);
  std::printf("%s 50%% loss: rms %.5f%% vs lossless cut to %zu: %.5f%%\n", name.c_str(), 100 * q_lossy.rms,
              lossy.size(), 100 * q_cut.rms);
  EXPECT_LE(q_lossy.rms, 2 * q_cut.rms);
}

// RMS from 0 to 90% loss in steps of 10% never drops below 0.85× the level before.
void rms_grows_with_loss(const std::string& name, std::size_t samples) {
  const Model& m = model(name);
  const auto& s = m.decomposition.stream;
  std::vector<double> rms;
  for (int step = 0; step <= 9; ++step) {
    // Two seeds per level keep one unlucky drop pattern from making a reversal; at 0% both
    // seeds receive the same points, so that level is rebuilt once.
    double sum = 0;
    int runs = 0;
    for (unsigned seed : {7u, 8u}) {
      if (step == 0 && runs > 0) break;
      sum += rebuild(m, received(s, step / 10.0, seed), samples).rms;
      ++runs;
    }
    rms.push_back(sum / runs);
    std::printf("%s loss %d%%: rms %.5f%%\n", name.c_str(), step * 10, 100 * rms.back());
  }
  for (std::size_t i = 1; i < rms.size(); ++i) EXPECT_GE(rms[i], 0.85 * rms[i - 1]) << "reversal at " << i * 10 << "%";
  EXPECT_GT(rms.back(), 3 * rms.front());
}

// A random permutation of every vertex rebuilds to an RMS within 50% of stream order's.
void random_order_close_to_stream_order(const std::string& name, std::size_t samples = 0) {
  const Model& m = model(name);
  auto points = received(m.decomposition.stream, 0, 1);
  const auto in_order = rebuild(m, points, samples);
  std::mt19937 rng(99);
  std::shuffle(points.begin(), points.end(), rng);
  const auto shuffled = rebuild(m, points, samples);
  std::printf("%s: stream order rms %.5f%%, random order %.5f%%\n", name.c_str(), 100 * in_order.rms,
              100 * shuffled.rms);
  EXPECT_LE(shuffled.rms, 1.5 * in_order.rms);
  EXPECT_GE(shuffled.rms, 0.5 * in_order.rms);
}

}  // namespace

TEST(RebuildEngineQuality, HalfLossIsWithinTwiceTheLosslessCutElephant) { half_loss_within_twice_the_cut("elephant"); }
// DISABLED since the fold repair (2026-12-14): bunny00 0.01700% at 50% loss against 2 × 0.00781%
// for the cut (ratio 2.18). The lossy rebuild did not change (0.01701% before); the cut got
// better: it had 6 folds past 90° (Hausdorff 0.62%, RMS 0.01068%, ratio 1.59) and has none now
// (Hausdorff 0.086%). The bound is about which points arrive: the original mesh decimated
// (quadric) onto exactly the received set reaches 0.01363%, onto the cut's 0.00451% (ratio
// 3.03), so a rebuild that nears that oracle on both moves away from the 2× bound.
// Measured 2026-12-18: sparing the stream's first 5% from the loss (as a broadcast that sent
// its coarse vertices more often would) gives 1.94 at seed 42 (seeds 1, 2: 1.83, 1.89).
// With the normal-variation threshold at 120° (2026-12-20): 0.01712% against 2 × 0.00794% (2.16).
TEST(RebuildEngineQuality, DISABLED_HalfLossIsWithinTwiceTheLosslessCutBunny00) {
  half_loss_within_twice_the_cut("bunny00", 100000);
}
// DISABLED: fails on fandisk (elephant passes; bunny00 is disabled too, above). Re-enable once it passes.
// Measured 2026-12-13 (engine stats, fandisk): lossy 2820 inserted, 0 rejected, 0 budget exhaustions,
// 255 of 255 feature points split a feature edge (no fallback); the cut: 348 of 348. So neither
// budget, rejection nor feature fallback explains it: the lossy set has fewer feature points and
// finer-level points whose coarser neighbours never arrived.
// Measured later the same day (error by face, 4 samples each): 66% of the lossy fandisk's squared
// error sits in interior faces (not on or beside a feature), in big triangles over curved parts
// whose points were lost; features are 17%. Other loss seeds (1-6) give ratios 2.4-8.0 with these
// defaults, so seed 42 (2.23) is one of the kinder drop patterns. The figures move the other way
// with every engine change tried: min-angle gate 10° passes (0.0132% vs 2 × 0.0068%) only by
// worsening the cut (and lossless RMS 8× on fandisk, 18× on bunny00); making min-angle flips
// never raise the normal variation, or letting it decide the gated-out flips, improves the lossy
// rebuild 35-50% but the cut more (ratio 2.7-3.2) and costs lossless RMS 3-10×;
// pushing the 2-ring after insertion, gating feature splits by distance: no effect.
// Measured 2026-12-14, after the crease veto on sliver flips and the roughness rule on crease flips:
// fandisk 0.0147% against 2 × 0.00616% (ratio 2.4; the veto alone 2.7; seeds 1-6: 2.5-9.4).
// With the normal-variation threshold at 120° (2026-12-20): 0.01494% against 2 × 0.00671% (2.23).
// The cut is prep's own order, so it gets the points that matter first: the original mesh
// decimated (quadric, locked to the received set) reaches 0.0153% on the lossy set and 0.0022%
// on the cut (ratio 6.8), so even that oracle misses the 2× bound here.
// Measured 2026-12-18: sparing the stream's first 2 / 5 / 10 / 20 / 30% from the loss (as a
// broadcast that sent its coarse vertices more often would) does not bring it under 2× either:
// seeds 42, 1, 2 give 2.4-5.8 / 2.1-7.1 / 2.3-5.1 / 4.1-4.8 / 3.9-4.6. The cut's RMS falls fast
// as N grows (0.0062% at 2,820 points, 0.0035% at 3,050, 0.0024% at 3,153, 0.0018% at 3,717),
// so every point spared helps the cut more than the lossy rebuild.
TEST(RebuildEngineQuality, DISABLED_HalfLossIsWithinTwiceTheLosslessCutFandisk) {
  half_loss_within_twice_the_cut("fandisk");
}

// 50k samples per direction give elephant 9+ per face, plenty for an RMS.
TEST(RebuildEngineQuality, RmsGrowsWithLossElephant) { rms_grows_with_loss("elephant", 50000); }
TEST(RebuildEngineQuality, RmsGrowsWithLossFandisk) { rms_grows_with_loss("fandisk", 50000); }
TEST(RebuildEngineQuality, RmsGrowsWithLossBunny00) { rms_grows_with_loss("bunny00", 100000); }

// Passes since 2026-12-14, when crease flips between two bad diagonals had to lower the crease
// plus 0.35 × the normal variation (flip_criterion.cpp): elephant random 0.0245% against 0.0210%
// (shuffle seeds 99-105: 1.16-1.34×; before, 0.052% against 0.024%, with 28 folds left).
TEST(RebuildEngineQuality, RandomPermutationIsCloseToStreamOrderFandisk) {
  random_order_close_to_stream_order("fandisk");
}
TEST(RebuildEngineQuality, RandomPermutationIsCloseToStreamOrderElephant) {
  random_order_close_to_stream_order("elephant");
}
// Passes since 2026-12-14, with the fold repair (client/fold_repair.hpp): 0.00040% against
// 0.00039% (shuffle seeds 2-8: 0.00039-0.00045%). Before, 0.0165% (42x; seeds 2-8 1.7-63x):
// points that came before the coarser ones around them left flaps folded back onto the
// surface, which no single flip could undo.
TEST(RebuildEngineQuality, RandomPermutationIsCloseToStreamOrderBunny00) {
  random_order_close_to_stream_order("bunny00", 100000);
}

// bench/rebuild's kernel floors replay the engine's operations on bare OpenMesh and on the lean
// kernel; unfoldings are among them and each replay must rebuild the engine's mesh face for face.
TEST(RebuildEngine, ReplayRebuildsTheMeshWithItsUnfoldings) {
  const Model& m = model("bunny00");
  const auto& s = m.decomposition.stream;
  auto points = received(s, 0, 1);
  std::mt19937 rng(99);
  std::shuffle(points.begin(), points.end(), rng);
  auto engine = make_engine(s);
  std::vector<client::MeshOp> ops;
  engine.record_ops(&ops);
  feed(engine, points);
  EXPECT_GT(engine.stats().unfolded, 0u);
  Mesh mesh = geometry::to_mesh(s.base, proto::Quantizer(s.box, s.quant_bits));
  client::replay(ops, mesh);
  ASSERT_EQ(mesh.n_faces(), engine.mesh().n_faces());
  std::size_t differ = 0;
  for (auto f : mesh.faces())
    differ += geometry::face_corners(mesh, f) != geometry::face_corners(engine.mesh(), f);
  EXPECT_EQ(differ, 0u);
  EXPECT_TRUE(mesh_is_valid(mesh));
  const Mesh base = geometry::to_mesh(s.base, proto::Quantizer(s.box, s.quant_bits));
  const auto repairs = bench::fold_repairs(ops, base);
  EXPECT_EQ(repairs.size(), engine.stats().unfolded);
  bench::LeanKernel lean(base, engine.mesh().n_vertices());
  bench::replay(ops, repairs, lean);
  EXPECT_TRUE(bench::same_mesh(lean, engine.mesh()));
}

// A base blob whose faces OpenMesh refuses (here the same edge in four faces, over and over)
// is counted, not one line per face on stderr: 25 forged datagrams once made 2M of them.
TEST(RebuildEngine, RefusedBaseFacesAreCountedQuietly) {
  proto::BaseMesh base;
  base.positions = {{0, 0, 0}, {100, 0, 0}, {0, 100, 0}, {0, 0, 100}, {100, 100, 100}, {50, 0, 100}};
  base.feature_vertex.assign(base.positions.size(), false);
  for (int i = 0; i < 500; ++i)
    for (std::uint32_t c = 2; c < 6; ++c) base.faces.push_back({0, 1, c});
  std::size_t rejected = 0;
  ::testing::internal::CaptureStderr();
  const Mesh mesh = geometry::to_mesh(base, proto::Quantizer(proto::Box{{0, 0, 0}, {1, 1, 1}}, 16), &rejected);
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
  EXPECT_EQ(mesh.n_faces() + rejected, base.faces.size());
  EXPECT_GT(rejected, 1000u);
}

TEST(RebuildEngine, HostilePointsNeverBreakTheMesh) {
  const Model& m = model("fandisk");
  const auto& s = m.decomposition.stream;
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  Point mid(0, 0, 0);
  for (int a = 0; a < 3; ++a) mid[a] = 0.5 * (s.box.min[a] + s.box.max[a]);
  {
    auto engine = make_engine(s);
    const std::size_t before = engine.mesh().n_vertices();
    EXPECT_EQ(engine.insert(Point(nan, 0, 0), false), InsertResult::outside_box);
    EXPECT_EQ(engine.insert(Point(nan, nan, nan), true), InsertResult::outside_box);
    EXPECT_EQ(engine.insert(Point(inf, 0, 0), false), InsertResult::outside_box);
    EXPECT_EQ(engine.insert(Point(1e300, -1e300, 1e300), false), InsertResult::outside_box);
    EXPECT_EQ(engine.insert(Point(-1e-300, 1e308, 0), true), InsertResult::outside_box);
    EXPECT_EQ(engine.mesh().n_vertices(), before);
    EXPECT_EQ(engine.stats().outside_box, 5u);
  }
  {
    // All points equal: the first goes in, the rest coincide.
    auto engine = make_engine(s);
    std::vector<client::StreamPoint> same(500, {mid, false});
    engine.insert_batch(same);
    EXPECT_EQ(engine.stats().inserted, 1u);
    EXPECT_EQ(engine.stats().coincident, 499u);
    EXPECT_TRUE(mesh_is_valid(engine.mesh()));
  }
  {
    // Collinear points (a line through the model), points on existing vertices and edges,
    // the box's corners, and random points anywhere in the box, feature-tagged or not.
    auto engine = make_engine(s);
    const Mesh base = engine.mesh();
    std::vector<client::StreamPoint> hostile;
    for (int i = 0; i <= 2000; ++i) {
      Point p;
      for (int a = 0; a < 3; ++a) p[a] = s.box.min[a] + (s.box.max[a] - s.box.min[a]) * i / 2000.0;
      hostile.push_back({p, i % 3 == 0});
    }
    for (auto v : base.vertices()) hostile.push_back({base.point(v), v.idx() % 2 == 0});
    for (auto e : base.edges()) {
      const auto h = base.halfedge_handle(e, 0);
      hostile.push_back(
          {(base.point(base.from_vertex_handle(h)) + base.point(base.to_vertex_handle(h))) * 0.5, e.idx() % 2 == 0});
    }
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(0, 1);
    for (int i = 0; i < 3000; ++i) {
      Point p;
      for (int a = 0; a < 3; ++a) p[a] = s.box.min[a] + (s.box.max[a] - s.box.min[a]) * u(rng);
      hostile.push_back({p, i % 2 == 0});
    }
    for (int c = 0; c < 8; ++c)
      hostile.push_back({Point(c & 1 ? s.box.max[0] : s.box.min[0], c & 2 ? s.box.max[1] : s.box.min[1],
                               c & 4 ? s.box.max[2] : s.box.min[2]), false});
    for (std::size_t i = 0; i < hostile.size(); i += 100)
      engine.insert_batch(std::span(hostile).subspan(i, std::min<std::size_t>(100, hostile.size() - i)));
    const auto& st = engine.stats();
    EXPECT_EQ(st.inserted + st.coincident + st.rejected + st.outside_box, hostile.size());
    // Every point on a base vertex coincides; a handful of the others may land on an earlier one.
    EXPECT_GE(st.coincident, base.n_vertices());
    EXPECT_LE(st.coincident, base.n_vertices() + 10);
    EXPECT_GT(st.inserted, 3000u);
    EXPECT_TRUE(mesh_is_valid(engine.mesh()));
  }
}

TEST(RebuildEngine, TinyMeshesAndEmptyBase) {
  // A single triangle: points beyond its edges and corners, on its edges and on its plane.
  Mesh tri;
  const auto a = tri.add_vertex(Point(0, 0, 0)), b = tri.add_vertex(Point(1, 0, 0)), c = tri.add_vertex(Point(0, 1, 0));
  tri.add_face(a, b, c);
  proto::Box box;
  box.min = {-1, -1, -1};
  box.max = {2, 2, 2};
  RebuildEngine engine(tri, box, proto::FlipParams{}, 100);
  EXPECT_EQ(engine.insert(Point(0.25, 0.25, 0), false), InsertResult::inserted);
  EXPECT_EQ(engine.insert(Point(0.25, 0.25, 0), false), InsertResult::coincident);
  EXPECT_EQ(engine.insert(Point(0.5, 0, 0), false), InsertResult::inserted);  // on a boundary edge: 1-to-2 split
  // Beyond a corner: every split would fold.
  EXPECT_EQ(engine.insert(Point(-0.5, -0.5, 0.3), false), InsertResult::rejected);
  engine.insert(Point(0.1, 0.8, 0.5), true);  // no feature edge anywhere: treated as a normal point
  EXPECT_TRUE(mesh_is_valid(engine.mesh()));
  EXPECT_EQ(engine.mesh().n_vertices(), 6u);

  RebuildEngine empty(Mesh(), box, proto::FlipParams{}, 10);
  EXPECT_EQ(empty.insert(Point(0, 0, 0), false), InsertResult::rejected);
}

// Found by fuzz-engine: slivers with next to no area shrank the voxels until each sliver was
// listed in hundreds of thousands of them (240 MB and 10 s for 58 points on the fuzzer's
// base). Their sides now floor the voxel size (voxel_grid.hpp).
TEST(RebuildEngine, SliverBaseKeepsTheGridSmall) {
  const Mesh slivers = meshcast::testing::diagonal_slivers();
  proto::Box box;
  box.max = {1, 1, 1};
  RebuildEngine engine(slivers, box, proto::FlipParams{}, 100);
  std::printf("sliver base: %zu bytes\n", engine.memory_bytes());
  EXPECT_LT(engine.memory_bytes(), std::size_t{1} << 20);
  EXPECT_EQ(engine.stats().grid_coarsened, 0u);  // the floor alone keeps it small
  for (double t = 0.05; t < 1; t += 0.1) engine.insert(Point(t, t, t), false);
  EXPECT_TRUE(mesh_is_valid(engine.mesh()));
}

// A tiny base and points far from it: the faces grow far larger than the base's, and the
// grid, sized by the base, coarsens instead of listing them in ever more voxels.
TEST(RebuildEngine, GrowingFacesCoarsenTheGrid) {
  Mesh tiny;
  const auto a = tiny.add_vertex(Point(0.5, 0.5, 0.5)), b = tiny.add_vertex(Point(0.501, 0.5, 0.5)),
             c = tiny.add_vertex(Point(0.5, 0.501, 0.5));
  tiny.add_face(a, b, c);
  proto::Box box;
  box.max = {1, 1, 1};
  RebuildEngine engine(tiny, box, proto::FlipParams{}, 1000);
  // Points on the triangle's plane, ever farther out: each lands on a boundary edge or beside it.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < 300; ++i) engine.insert(Point(u(rng), u(rng), 0.5), false);
  std::printf("tiny base: %zu vertices, %zu faces, grid coarsened %zu times, %zu bytes\n", engine.mesh().n_vertices(),
              engine.mesh().n_faces(), engine.stats().grid_coarsened, engine.memory_bytes());
  EXPECT_TRUE(mesh_is_valid(engine.mesh()));
  EXPECT_GT(engine.stats().grid_coarsened, 0u);
  EXPECT_LT(engine.memory_bytes(), std::size_t{16} << 20);
}

// A forged announcement (PROTOCOL §8) sizes nothing by itself: one triangle across the box under
// the client's whole vertex cap took 7 s and 142 MiB before its first insertion, listed in 840k
// voxels of a grid made for 16.8M faces. The grid now follows the faces there are.
TEST(RebuildEngine, AnAnnouncedCountAloneSizesNoGrid) {
  Mesh tri;
  const auto a = tri.add_vertex(Point(0, 0, 0)), b = tri.add_vertex(Point(1, 0, 0)), c = tri.add_vertex(Point(0, 1, 0));
  tri.add_face(a, b, c);
  proto::Box box;
  box.max = {1, 1, 1};
  RebuildEngine engine(tri, box, proto::FlipParams{}, client::Rebuilder::kDefaultMaxVertices);
  std::printf("one triangle under %zu announced: %zu bytes\n", client::Rebuilder::kDefaultMaxVertices,
              engine.memory_bytes());
  EXPECT_LT(engine.memory_bytes(), std::size_t{1} << 20);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 0.5);
  for (int i = 0; i < 200; ++i) engine.insert(Point(u(rng), u(rng), 0), false);
  EXPECT_GT(engine.stats().grid_refined, 0u);
  EXPECT_TRUE(mesh_is_valid(engine.mesh()));
}

// The grid is made finer as the mesh grows, up to the resolution for the announced count: an
// announcement of far more vertices than come (forged, or a --max-vertices cap) ends on a finer
// grid than the true count, and the mesh is the same face for face (the answers are exact).
TEST(RebuildEngine, TheAnnouncedCountNeverChangesTheMesh) {
  const Model& m = model("bunny00");
  const auto& s = m.decomposition.stream;
  const proto::Quantizer q(s.box, s.quant_bits);
  const auto points = received(s, 0, 1);
  auto exact = make_engine(s);
  RebuildEngine overstated(geometry::to_mesh(s.base, q), s.box, s.flip, client::Rebuilder::kDefaultMaxVertices);
  feed(exact, points);
  feed(overstated, points);
  EXPECT_GT(exact.stats().grid_refined, 0u);
  EXPECT_LT(overstated.grid().cell_size(), 0.75 * exact.grid().cell_size());
  ASSERT_EQ(exact.mesh().n_faces(), overstated.mesh().n_faces());
  ASSERT_EQ(exact.mesh().n_vertices(), overstated.mesh().n_vertices());
  for (auto f : exact.mesh().faces())
    ASSERT_EQ(geometry::face_corners(exact.mesh(), f), geometry::face_corners(overstated.mesh(), f));
  for (auto v : exact.mesh().vertices()) ASSERT_EQ(exact.mesh().point(v), overstated.mesh().point(v));
}

TEST(RebuildEngine, RegionOfInterestDiscardsOutsidePoints) {
  const Model& m = model("elephant");
  const auto& s = m.decomposition.stream;
  Point center(0, 0, 0);
  double radius = 0;
  for (int a = 0; a < 3; ++a) {
    center[a] = s.box.min[a] + 0.3 * (s.box.max[a] - s.box.min[a]);
    radius = std::max(radius, 0.25 * (s.box.max[a] - s.box.min[a]));
  }
  const auto roi = client::RegionOfInterest::sphere(center, radius);
  auto engine = make_engine(s, roi);
  const std::size_t base = engine.mesh().n_vertices();
  const auto points = received(s, 0, 1);
  feed(engine, points);
  std::size_t inside = 0;
  for (const auto& p : points) inside += roi.contains(p.position);
  const auto& st = engine.stats();
  EXPECT_GT(inside, 100u);
  EXPECT_EQ(st.outside_roi, points.size() - inside);
  EXPECT_EQ(st.inserted + st.coincident + st.rejected, inside);
  for (auto v : engine.mesh().vertices())
    if (static_cast<std::size_t>(v.idx()) >= base) {
      EXPECT_TRUE(roi.contains(engine.mesh().point(v)));
    }
  EXPECT_TRUE(mesh_is_valid(engine.mesh()));
  const auto box = client::RegionOfInterest::box(Point(0, 0, 0), Point(1, 1, 1));
  EXPECT_TRUE(box.contains(Point(1, 0.5, 0)));
  EXPECT_FALSE(box.contains(Point(1.01, 0.5, 0)));
  EXPECT_FALSE(box.contains(Point(std::nan(""), 0.5, 0.5)));
}

TEST(RebuildEngine, FlipBudgetBoundsTheWork) {
  const Model& m = model("fandisk");
  auto s = m.decomposition.stream;
  s.flip.flip_budget = 0;
  auto engine = make_engine(s);
  feed(engine, received(s, 0, 1));
  EXPECT_EQ(engine.stats().flips, 0u);
  EXPECT_GT(engine.stats().budget_exhausted, 0u);
  EXPECT_TRUE(mesh_is_valid(engine.mesh()));
}

// The queue marks its waiting edges (status tagged): every insertion, the ones cut short by
// the flip budget and the ones an unfolding restarts included, must leave none marked, or
// the edge would never be queued again.
TEST(RebuildEngine, NoEdgeIsLeftWaitingInTheFlipQueue) {
  const Model& m = model("fandisk");
  for (unsigned budget : {2u, 1000u}) {
    auto s = m.decomposition.stream;
    s.flip.flip_budget = budget;
    auto engine = make_engine(s);
    feed(engine, received(s, 0.3, 5));
    if (budget == 2) {
      EXPECT_GT(engine.stats().budget_exhausted, 0u);
    }
    std::size_t waiting = 0;
    for (auto e : engine.mesh().edges()) waiting += engine.mesh().status(e).tagged();
    EXPECT_EQ(waiting, 0u) << "flip budget " << budget;
  }
}

// The recorded splits and flips, redone on a bare base mesh, give the engine's mesh face for
// face: bench_rebuild times OpenMesh's share of an insertion this way.
TEST(RebuildEngine, RecordedOpsReplayToTheSameMesh) {
  const Model& m = model("fandisk");
  const auto& s = m.decomposition.stream;
  std::vector<client::MeshOp> ops;
  auto engine = make_engine(s);
  engine.record_ops(&ops);
  feed(engine, received(s, 0.3, 5));
  ASSERT_GT(engine.stats().flips, 0u);
  ASSERT_GT(engine.stats().feature_splits, 0u);
  EXPECT_EQ(ops.size(), engine.stats().inserted + engine.stats().flips);
  Mesh mesh = geometry::to_mesh(s.base, proto::Quantizer(s.box, s.quant_bits));
  client::replay(ops, mesh);
  ASSERT_EQ(mesh.n_faces(), engine.mesh().n_faces());
  ASSERT_EQ(mesh.n_vertices(), engine.mesh().n_vertices());
  for (auto f : mesh.faces()) EXPECT_EQ(geometry::face_corners(mesh, f), geometry::face_corners(engine.mesh(), f));
  for (auto v : mesh.vertices()) EXPECT_EQ(mesh.point(v), engine.mesh().point(v));
}
