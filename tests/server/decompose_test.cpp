// Guards decomposition (§3.4) on real models: counts, feature paths into the base mesh, the
// reinsertion rule for every removal (replayed and checked by brute force), determinism.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <string>

#include "common/base_mesh.hpp"
#include "common/mesh_io.hpp"
#include "proto/quantizer.hpp"
#include "proto/stream_file.hpp"
#include "server/decompose/decomposer.hpp"
#include "server/decompose/features.hpp"
#include "server/decompose/mod_reinsertion.hpp"

namespace {

using meshcast::geometry::Mesh;
using meshcast::geometry::Point;
using namespace meshcast::server;

constexpr double kMargin = ModReinsertionT<Mesh>::kMargin;

Mesh load(const std::string& name) {
  auto loaded = meshcast::geometry::read_mesh(std::string(MESHCAST_TEST_DATA) + "/" + name);
  EXPECT_TRUE(loaded.ok()) << loaded.error;
  return std::move(loaded.mesh);
}

// Independent of server/decompose/distance.cpp: project onto the plane, test the inside by
// edge-normal signs, else take the nearest of the three edges.
double seg_dist(const Point& p, const Point& a, const Point& b) {
  const Point d = b - a;
  const double l = d | d;
  double t = l > 0 ? ((p - a) | d) / l : 0;
  t = std::max(0.0, std::min(1.0, t));
  return (p - (a + d * t)).norm();
}
double tri_dist(const Point& p, const Point& a, const Point& b, const Point& c) {
  const Point n = (b - a) % (c - a);
  const double nn = n | n;
  if (nn > 0) {
    const Point q = p - n * (((p - a) | n) / nn);
    const bool inside =
        (((b - a) % (q - a)) | n) >= 0 && (((c - b) % (q - b)) | n) >= 0 && (((a - c) % (q - c)) | n) >= 0;
    if (inside) return (p - q).norm();
  }
  return std::min({seg_dist(p, a, b), seg_dist(p, b, c), seg_dist(p, c, a)});
}

bool tagged(const Mesh& m, Mesh::VertexHandle a, Mesh::VertexHandle b) {
  const auto h = m.find_halfedge(a, b);
  return h.is_valid() && m.status(m.edge_handle(h)).feature();
}
void tag(Mesh& m, Mesh::VertexHandle a, Mesh::VertexHandle b) {
  const auto h = m.find_halfedge(a, b);
  ASSERT_TRUE(h.is_valid());
  m.status(m.edge_handle(h)).set_feature(true);
}

struct Replay {
  std::size_t removals = 0, feature_removals = 0;
};

// Replays the removals on the snapped input with plain OpenMesh collapses and checks, over all
// faces and all feature edges, that the removed point's nearest triangle (feature edge) is one
// the collapse made, strictly. Then compares the result with the stream's base mesh.
Replay replay_and_check(const Decomposition& d, const DecomposeTrace& trace) {
  Replay out;
  Mesh m = trace.snapped;
  for (const auto& [removed, kept] : trace.removals) {
    const Mesh::VertexHandle v0(static_cast<int>(removed)), v1(static_cast<int>(kept));
    const auto h = m.find_halfedge(v0, v1);
    EXPECT_TRUE(h.is_valid());
    if (!h.is_valid()) return out;
    EXPECT_FALSE(m.status(v0).locked());
    EXPECT_TRUE(m.is_collapse_ok(h));
    const Point p0 = m.point(v0);
    std::set<int> ring;
    for (auto f : m.vf_range(v0)) ring.insert(f.idx());
    const bool feature = m.status(v0).feature();
    Mesh::VertexHandle v2;
    if (feature) {
      ++out.feature_removals;
      EXPECT_TRUE(m.status(m.edge_handle(h)).feature()) << "feature vertex left its path";
      int others = 0;
      for (auto g : m.voh_range(v0))
        if (m.status(m.edge_handle(g)).feature() && m.to_vertex_handle(g) != v1) {
          v2 = m.to_vertex_handle(g);
          ++others;
        }
      EXPECT_EQ(others, 1);
    }
    // The tags the paper asks for: merged edges keep a tag, (v1, v2) becomes a feature edge.
    const auto fl = m.face_handle(h), fr = m.face_handle(m.opposite_halfedge_handle(h));
    Mesh::VertexHandle vl, vr;
    if (fl.is_valid()) vl = m.to_vertex_handle(m.next_halfedge_handle(h));
    if (fr.is_valid()) vr = m.to_vertex_handle(m.next_halfedge_handle(m.opposite_halfedge_handle(h)));
    const bool keep_l = vl.is_valid() && (tagged(m, v0, vl) || tagged(m, vl, v1));
    const bool keep_r = vr.is_valid() && (tagged(m, v0, vr) || tagged(m, vr, v1));
    m.collapse(h);
    if (keep_l) tag(m, v1, vl);
    if (keep_r) tag(m, v1, vr);
    if (v2.is_valid()) tag(m, v1, v2);
    ++out.removals;

    const auto corners = [&](Mesh::FaceHandle f, Point* p) {
      int i = 0;
      for (auto v : m.fv_range(f)) p[i++] = m.point(v);
    };
    double changed = std::numeric_limits<double>::infinity(), other = changed;
    for (int f : ring) {
      if (m.status(Mesh::FaceHandle(f)).deleted()) continue;
      Point p[3];
      corners(Mesh::FaceHandle(f), p);
      changed = std::min(changed, tri_dist(p0, p[0], p[1], p[2]));
    }
    for (auto f : m.faces()) {
      if (m.status(f).deleted() || ring.count(f.idx())) continue;
      Point p[3];
      corners(f, p);
      // Skip faces whose bounding box is already farther than the changed ones: only "is any
      // unchanged face as close" matters.
      Point lo = p[0], hi = p[0];
      for (int i = 1; i < 3; ++i) {
        lo.minimize(p[i]);
        hi.maximize(p[i]);
      }
      double box = 0;
      for (int a = 0; a < 3; ++a) {
        const double g = std::max({lo[a] - p0[a], 0.0, p0[a] - hi[a]});
        box += g * g;
      }
      if (std::sqrt(box) > kMargin * changed) continue;
      other = std::min(other, tri_dist(p0, p[0], p[1], p[2]));
    }
    EXPECT_LT(kMargin * changed, other) << "removal " << out.removals << ": an unchanged triangle is about as close";
    if (feature) {
      double target = seg_dist(p0, m.point(v1), m.point(v2)), nearest_other = std::numeric_limits<double>::infinity();
      for (auto e : m.edges()) {
        if (m.status(e).deleted() || !m.status(e).feature()) continue;
        const auto g = m.halfedge_handle(e, 0);
        const auto a = m.from_vertex_handle(g), b = m.to_vertex_handle(g);
        if ((a == v1 && b == v2) || (a == v2 && b == v1)) continue;
        nearest_other = std::min(nearest_other, seg_dist(p0, m.point(a), m.point(b)));
      }
      EXPECT_LT(target, nearest_other) << "removal " << out.removals << ": another feature edge is as close";
    }
    if (::testing::Test::HasFailure()) return out;
  }

  // The replayed mesh is the base mesh: same survivors, faces and feature edges.
  const auto& base = d.stream.base;
  const meshcast::proto::Quantizer q(d.stream.box, d.stream.quant_bits);
  EXPECT_EQ(base.positions.size(), trace.base_to_input.size());
  for (std::size_t i = 0; i < trace.base_to_input.size(); ++i) {
    const auto& p = m.point(Mesh::VertexHandle(static_cast<int>(trace.base_to_input[i])));
    EXPECT_EQ(base.positions[i], q.quantize({p[0], p[1], p[2]}));
  }
  std::set<std::array<std::uint32_t, 3>> replay_faces, base_faces;
  const auto normal = [](std::array<std::uint32_t, 3> f) {
    std::rotate(f.begin(), std::min_element(f.begin(), f.end()), f.end());
    return f;
  };
  for (auto f : m.faces()) {
    if (m.status(f).deleted()) continue;
    std::array<std::uint32_t, 3> t{};
    int i = 0;
    for (auto v : m.fv_range(f)) t[i++] = static_cast<std::uint32_t>(v.idx());
    replay_faces.insert(normal(t));
  }
  for (const auto& f : base.faces)
    base_faces.insert(normal({trace.base_to_input[f[0]], trace.base_to_input[f[1]], trace.base_to_input[f[2]]}));
  EXPECT_EQ(replay_faces, base_faces);
  std::set<std::pair<std::uint32_t, std::uint32_t>> replay_edges, base_edges;
  for (auto e : m.edges()) {
    if (m.status(e).deleted() || !m.status(e).feature()) continue;
    const auto g = m.halfedge_handle(e, 0);
    const auto a = static_cast<std::uint32_t>(m.from_vertex_handle(g).idx()),
               b = static_cast<std::uint32_t>(m.to_vertex_handle(g).idx());
    replay_edges.insert({std::min(a, b), std::max(a, b)});
  }
  for (const auto& e : base.feature_edges) {
    const auto a = trace.base_to_input[e[0]], b = trace.base_to_input[e[1]];
    base_edges.insert({std::min(a, b), std::max(a, b)});
  }
  EXPECT_EQ(replay_edges, base_edges);
  return out;
}

// Every path of the input's feature graph (after the noise rule) is a path of the base mesh's:
// same end vertices, and the base path's vertices are a subsequence of the input path's.
void expect_paths_survive(const Decomposition& d, const DecomposeTrace& trace) {
  const auto input_paths = feature_paths(trace.snapped);
  const meshcast::proto::Quantizer q(d.stream.box, d.stream.quant_bits);
  const Mesh base = meshcast::geometry::to_mesh(d.stream.base, q);
  const auto base_paths = feature_paths(base);
  ASSERT_EQ(base_paths.size(), input_paths.size());
  std::vector<bool> used(input_paths.size(), false);
  for (const auto& bp : base_paths) {
    std::vector<int> mapped;
    for (int v : bp.vertices) mapped.push_back(static_cast<int>(trace.base_to_input[static_cast<std::size_t>(v)]));
    // Parallel paths may join the same two junctions: take the shortest unused one that fits.
    std::size_t best = input_paths.size();
    for (std::size_t i = 0; i < input_paths.size(); ++i) {
      if (used[i] || input_paths[i].closed != bp.closed) continue;
      if (best < input_paths.size() && input_paths[best].vertices.size() <= input_paths[i].vertices.size()) continue;
      const auto& iv = input_paths[i].vertices;
      bool fits = false;
      for (int dir = 0; dir < 2 && !fits; ++dir) {
        std::vector<int> seq = mapped;
        if (dir) std::reverse(seq.begin(), seq.end());
        std::vector<int> ref = iv;
        if (bp.closed) {
          // A loop may start anywhere: rotate the input loop to the base loop's start.
          auto it = std::find(iv.begin(), iv.end() - 1, seq.front());
          if (it == iv.end() - 1) continue;
          ref.assign(it, iv.end() - 1);
          ref.insert(ref.end(), iv.begin(), it);
          ref.push_back(*it);
        } else if (seq.front() != iv.front() || seq.back() != iv.back()) {
          continue;
        }
        std::size_t k = 0;
        for (int v : ref)
          if (k < seq.size() && v == seq[k]) ++k;
        fits = k == seq.size();
      }
      if (fits) best = i;
    }
    const bool found = best < input_paths.size();
    if (found) used[best] = true;
    if (!found) {
      // Name the path and the input paths through its first vertex.
      std::ostringstream what;
      what << (bp.closed ? "closed:" : "open:");
      for (int v : mapped) what << ' ' << v;
      for (const auto& ip : input_paths)
        if (std::find(ip.vertices.begin(), ip.vertices.end(), mapped.front()) != ip.vertices.end()) {
          what << " | input path" << (ip.closed ? " closed:" : " open:");
          for (int v : ip.vertices) what << ' ' << v;
        }
      ADD_FAILURE() << "a base-mesh feature path of " << bp.edges() << " edges matches no input path: " << what.str();
    }
  }
}

struct Case {
  std::string model;
  std::size_t base_faces;
};

class DecomposeModel : public ::testing::TestWithParam<Case> {};

TEST_P(DecomposeModel, CountsPathsAndReinsertionRule) {
  const auto& c = GetParam();
  const Mesh input = load(c.model);
  DecomposeOptions options;
  options.base_faces = c.base_faces;
  DecomposeTrace trace;
  const auto d = decompose(input, options, &trace);
  const auto& s = d.summary;
  EXPECT_EQ(s.input_vertices, input.n_vertices());
  EXPECT_EQ(s.base_vertices + s.stream_vertices, s.input_vertices);
  EXPECT_EQ(s.base_vertices, d.stream.base.positions.size());
  EXPECT_EQ(s.base_faces, d.stream.base.faces.size());
  EXPECT_EQ(d.stream.vertices.size(), trace.removals.size());
  EXPECT_EQ(d.stream.chunk_size, s.base_vertices);
  EXPECT_GT(s.stream_vertices, 0u);
  if (!s.stopped_early) {
    EXPECT_LE(s.base_faces, c.base_faces);
  }
  // Transmission order is the reverse of removal order, with each vertex's feature flag.
  const meshcast::proto::Quantizer q(d.stream.box, d.stream.quant_bits);
  for (std::size_t k = 0; k < trace.removals.size(); ++k) {
    const Mesh::VertexHandle v(static_cast<int>(trace.removals[trace.removals.size() - 1 - k][0]));
    const auto& p = trace.snapped.point(v);
    EXPECT_EQ(d.stream.vertices[k].position, q.quantize({p[0], p[1], p[2]}));
    EXPECT_EQ(d.stream.vertices[k].feature, trace.snapped.status(v).feature());
  }
  const auto replay = replay_and_check(d, trace);
  EXPECT_EQ(replay.removals, trace.removals.size());
  expect_paths_survive(d, trace);
}

INSTANTIATE_TEST_SUITE_P(RealModels, DecomposeModel,
                         ::testing::Values(Case{"joint.off", 150}, Case{"elephant.off", 1000},
                                           Case{"fandisk.off", 1000}, Case{"mech-holes-shark.off", 1000}),
                         [](const auto& info) {
                           std::string n = info.param.model.substr(0, info.param.model.find('.'));
                           std::replace(n.begin(), n.end(), '-', '_');
                           return n;
                         });

TEST(Decompose, ElephantReachesTheTarget) {
  const auto d = decompose(load("elephant.off"), DecomposeOptions{});
  EXPECT_FALSE(d.summary.stopped_early);
  EXPECT_LE(d.summary.base_faces, 1000u);
  EXPECT_GE(d.summary.base_faces, 990u);
}

TEST(Decompose, FandiskKeepsAllItsCreases) {
  Mesh mesh = load("fandisk.off");
  DecomposeTrace trace;
  const auto d = decompose(mesh, DecomposeOptions{}, &trace);
  // The noise rule drops nothing on a CAD model, and every crease path reaches the base mesh.
  EXPECT_EQ(trace.features.dropped_paths, 0u);
  EXPECT_GE(trace.features.paths, 20u);
  EXPECT_GT(trace.features.feature_edges, 500u);
  const meshcast::proto::Quantizer q(d.stream.box, d.stream.quant_bits);
  EXPECT_EQ(feature_paths(meshcast::geometry::to_mesh(d.stream.base, q)).size(), trace.features.paths);
  EXPECT_FALSE(d.summary.stopped_early);
}

// A disc of 3000 triangles round one hub (a CAD cylinder's cap): the hub was scored anew, all
// 3000 of its collapses at the cost of its whole ring each, after every collapse on the rim,
// and this took minutes (4000 triangles: 8). The hub stays; the rim decimates to the target.
TEST(Decompose, AFanDecimatesRoundItsHub) {
  constexpr int kRim = 3000;
  Mesh fan;
  std::vector<Mesh::VertexHandle> rim;
  const auto hub = fan.add_vertex({0, 0, 0});
  for (int i = 0; i < kRim; ++i) {
    const double a = 2 * M_PI * i / kRim;
    rim.push_back(fan.add_vertex({std::cos(a), std::sin(a), 0}));
  }
  for (int i = 0; i < kRim; ++i) fan.add_face(hub, rim[i], rim[(i + 1) % kRim]);
  DecomposeTrace trace;
  const auto d = decompose(fan, DecomposeOptions{}, &trace);
  EXPECT_FALSE(d.summary.stopped_early);
  EXPECT_LE(d.summary.base_faces, 1000u);
  // The decomposer numbers vertices in its spatial order: the hub is the one at the centre.
  int centre = -1;
  for (auto v : trace.snapped.vertices())
    if (trace.snapped.point(v).norm() < 1e-3) centre = v.idx();
  ASSERT_GE(centre, 0);
  for (const auto& removal : trace.removals) EXPECT_NE(removal[0], static_cast<std::uint32_t>(centre));
}

// A raised stop flag ends the decomposition with DecomposeStopped; a lowered one changes nothing.
TEST(Decompose, StopsWhenAsked) {
  const Mesh input = load("elephant.off");
  std::atomic<bool> stop{true};
  DecomposeOptions options;
  options.stop = &stop;
  EXPECT_THROW(decompose(input, options), DecomposeStopped);
  stop = false;
  const auto stream = meshcast::proto::encode_stream_file(decompose(input, options).stream);
  options.stop = nullptr;
  EXPECT_EQ(stream, meshcast::proto::encode_stream_file(decompose(input, options).stream));
}

TEST(Decompose, IsDeterministic) {
  const Mesh input = load("mech-holes-shark.off");
  DecomposeOptions options;
  options.model_name = "shark";
  const auto a = meshcast::proto::encode_stream_file(decompose(input, options).stream);
  const auto b = meshcast::proto::encode_stream_file(decompose(input, options).stream);
  EXPECT_EQ(a, b);
  options.feature_angle_deg = 30;
  EXPECT_NE(a, meshcast::proto::encode_stream_file(decompose(input, options).stream));
}

// A file's stem is the model name, and file names are not printable ASCII: "Büste.off"
// once made a stream that prep wrote and that nothing, prep's --inspect included, could read.
TEST(Decompose, AnyFileNameGivesAStreamThatDecodes) {
  const Mesh input = load("elephant.off");
  DecomposeOptions options;
  options.model_name = "B\xC3\xBCste de l'\xC3\xA9l\xC3\xA9phant\t1\\2";
  const auto bytes = meshcast::proto::encode_stream_file(decompose(input, options).stream);
  const auto decoded = meshcast::proto::decode_stream_file(bytes);
  ASSERT_TRUE(decoded.ok()) << meshcast::proto::to_string(decoded.error());
  EXPECT_EQ(decoded.value().model_name, "B_ste de l'_l_phant_1_2");
}

TEST(Decompose, PositionsAreOnTheQuantizerGrid) {
  DecomposeOptions options;
  options.quant_bits = 10;
  DecomposeTrace trace;
  const auto d = decompose(load("elephant.off"), options, &trace);
  EXPECT_EQ(d.stream.quant_bits, 10);
  const meshcast::proto::Quantizer q(d.stream.box, 10);
  for (auto v : trace.snapped.vertices()) {
    const auto& p = trace.snapped.point(v);
    const auto back = q.dequantize(q.quantize({p[0], p[1], p[2]}));
    EXPECT_EQ(back[0], p[0]);
    EXPECT_EQ(back[1], p[1]);
    EXPECT_EQ(back[2], p[2]);
  }
}

TEST(Decompose, RejectsBadOptions) {
  const Mesh input = load("joint.off");
  DecomposeOptions options;
  options.quant_bits = 30;
  EXPECT_THROW(decompose(input, options), std::invalid_argument);
  EXPECT_THROW(decompose(Mesh(), DecomposeOptions{}), std::invalid_argument);
}

TEST(Features, NoiseRuleDropsShortSpursOnly) {
  // elephant.off at the default angle tags scattered sharp edges: the rule drops them as noise.
  Mesh mesh = load("elephant.off");
  FeatureOptions options;
  options.min_path_edges = 1;
  const auto all = detect_features(mesh, options);
  EXPECT_EQ(all.dropped_paths, 0u);
  options.min_path_edges = kMinFeaturePathEdges;
  const auto cleaned = detect_features(mesh, options);
  EXPECT_GT(cleaned.dropped_paths, 0u);
  EXPECT_LT(cleaned.locked_vertices, all.locked_vertices);
  for (const auto& path : feature_paths(mesh)) {
    const bool free_end = feature_valence(mesh, Mesh::VertexHandle(path.vertices.front())) == 1 ||
                          feature_valence(mesh, Mesh::VertexHandle(path.vertices.back())) == 1;
    if (path.closed || free_end) {
      EXPECT_GE(path.edges(), kMinFeaturePathEdges);
    }
  }
  for (auto v : mesh.vertices())
    EXPECT_EQ(mesh.status(v).locked(), mesh.status(v).feature() && feature_valence(mesh, v) != 2);
}

}  // namespace
