// bench/rebuild: the rebuild engine's insertions per second and peak memory per vertex on real
// models and a >= 1M-vertex stream (Loop-subdivided fandisk), beside the floor (bare OpenMesh
// 1-to-3 splits), the kernel (the engine's own splits and flips replayed on bare OpenMesh, and on
// a lean array kernel with the same data) and the unhinted peer (CGAL Advancing Front Surface
// Reconstruction) on the same received points, at 0% and 50% loss. Prints one table with the targets,
// then the 1M stream's lossless quality when it comes in packets of other sizes.
// On a shared, loaded machine single runs vary by 1.5× or more: compare engine/s against the
// floor columns of the same run, and interleave before/after binaries (2026-12-13, load ~11:
// bunny00 0% engine/floor-seq was 1.25–1.54% before the grid pruning and 1.59–1.60% after).
#include <CGAL/Advancing_front_surface_reconstruction.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <malloc.h>
#include <time.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "bench/support/bench_cli.hpp"
#include "bench/support/lean_kernel.hpp"
#include "bench/support/loop_subdivided.hpp"
#include "client/rebuild_engine.hpp"
#include "common/base_mesh.hpp"
#include "common/mesh_io.hpp"
#include "common/surface_distance.hpp"
#include "proto/quantizer.hpp"
#include "proto/vertex_packet.hpp"
#include "server/decompose/decomposer.hpp"

using namespace meshcast;
using geometry::Mesh;
using geometry::Point;

namespace {

double cpu_seconds() {
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

// Heap bytes in use (small chunks plus mmapped ones). Peak RSS growth read 0 here: the engine
// reuses pages that earlier runs (decomposition, other models) freed but glibc kept resident.
std::size_t heap_in_use() {
  const struct mallinfo2 m = mallinfo2();
  return m.uordblks + m.hblkhd;
}

// Models from this many vertices on are the 1M stream, not the real test models.
constexpr std::size_t kBigVertices = 200000;

struct Received {
  std::vector<client::StreamPoint> points;  // stream vertices that arrived, in arrival order
};

// The vertices a 1200-byte datagram holds, as the server sends them.
std::size_t packet_vertices(const proto::Stream& s) { return proto::vertices_per_packet(1200, s.quant_bits); }

Received receive(const proto::Stream& s, double loss, unsigned seed) {
  const proto::Quantizer q(s.box, s.quant_bits);
  const std::size_t per = packet_vertices(s);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  Received r;
  for (std::size_t i = 0; i < s.vertices.size(); i += per) {
    if (u(rng) < loss) continue;
    for (std::size_t k = i; k < std::min(i + per, s.vertices.size()); ++k) {
      const auto p = q.dequantize(s.vertices[k].position);
      r.points.push_back({Point(p[0], p[1], p[2]), s.vertices[k].feature});
    }
  }
  return r;
}

// Packet by packet (of `per` vertices; 0: the server's), as the client would.
void feed(client::RebuildEngine& engine, const proto::Stream& s, const Received& r, std::size_t per = 0) {
  if (per == 0) per = packet_vertices(s);
  for (std::size_t i = 0; i < r.points.size(); i += per)
    engine.insert_batch(std::span(r.points).subspan(i, std::min(per, r.points.size() - i)));
}

struct EngineRun {
  double seconds = 0, bytes_per_vertex = 0, reported_bytes_per_vertex = 0;
  std::size_t inserted = 0, rejected = 0, unfolded = 0;
  Mesh mesh;
};

EngineRun run_engine(const proto::Stream& s, const Received& r, std::size_t per = 0) {
  const proto::Quantizer q(s.box, s.quant_bits);
  Mesh base = geometry::to_mesh(s.base, q);
  const std::size_t before = heap_in_use();
  EngineRun run;
  const double t0 = cpu_seconds();
  client::RebuildEngine engine(std::move(base), s.box, s.flip, s.base.positions.size() + s.vertices.size());
  feed(engine, s, r, per);
  run.seconds = cpu_seconds() - t0;
  run.inserted = engine.stats().inserted;
  run.rejected = engine.stats().rejected;
  run.unfolded = engine.stats().unfolded;
  const double nv = static_cast<double>(engine.mesh().n_vertices());
  // The engine's heap at the end of the stream (it only grows): its mesh, grid and queues.
  run.bytes_per_vertex = static_cast<double>(heap_in_use() - before) / nv;
  run.reported_bytes_per_vertex = static_cast<double>(engine.memory_bytes()) / nv;
  run.mesh = engine.mesh();
  return run;
}

// The floor: as many bare 1-to-3 splits on the base mesh, in random and in sequential face order.
double floor_rate(const proto::Stream& s, const Received& r, bool random_order) {
  const proto::Quantizer q(s.box, s.quant_bits);
  Mesh mesh = geometry::to_mesh(s.base, q);
  const std::size_t n = r.points.size() + mesh.n_vertices();
  mesh.reserve(n, 3 * n, 2 * n);
  std::mt19937 rng(3);
  const double t0 = cpu_seconds();
  for (std::size_t i = 0; i < r.points.size(); ++i) {
    const std::size_t f = random_order ? rng() % mesh.n_faces() : i % mesh.n_faces();
    mesh.split(Mesh::FaceHandle(static_cast<int>(f)), r.points[i].position);
  }
  return static_cast<double>(r.points.size()) / (cpu_seconds() - t0);
}

struct KernelRates {
  double openmesh = 0, lean = 0;
};

// The kernel floors: the engine's own splits and flips, replayed in its order on a bare copy of
// the base mesh (no location, no criterion, no grid, no normals), on OpenMesh (what OpenMesh
// alone costs) and on the lean kernel (what any kernel with the same data costs, about).
KernelRates kernel_rates(const proto::Stream& s, const Received& r, const Mesh& engine_mesh) {
  const proto::Quantizer q(s.box, s.quant_bits);
  std::vector<client::MeshOp> ops;
  {
    // A run of its own: logging in the timed run would add the log to its heap and its time.
    client::RebuildEngine engine(geometry::to_mesh(s.base, q), s.box, s.flip,
                                 s.base.positions.size() + s.vertices.size());
    engine.record_ops(&ops);
    feed(engine, s, r);
  }
  Mesh mesh = geometry::to_mesh(s.base, q);
  const std::size_t n = s.base.positions.size() + s.vertices.size();
  mesh.reserve(n, 3 * n + 16, 2 * n + 16);
  const double t0 = cpu_seconds();
  client::replay(ops, mesh);
  const double seconds = cpu_seconds() - t0;
  // Each replay must have rebuilt the engine's mesh, face for face, or its time means nothing.
  bool same = mesh.n_faces() == engine_mesh.n_faces();
  for (std::size_t f = 0; same && f < mesh.n_faces(); ++f)
    same = geometry::face_corners(mesh, Mesh::FaceHandle(int(f))) ==
           geometry::face_corners(engine_mesh, Mesh::FaceHandle(int(f)));
  const auto repairs = bench::fold_repairs(ops, geometry::to_mesh(s.base, q));
  double lean_seconds[2];
  for (bool touch : {false, true}) {
    bench::LeanKernel lean(geometry::to_mesh(s.base, q), n, touch);
    const double t1 = cpu_seconds();
    bench::replay(ops, repairs, lean);
    lean_seconds[touch] = cpu_seconds() - t1;
    same = same && bench::same_mesh(lean, mesh);
  }
  if (!same) {
    std::fprintf(stderr, "a kernel replay did not rebuild the engine's mesh\n");
    std::exit(1);
  }
  const std::size_t inserted = mesh.n_vertices() - s.base.positions.size();
  std::fprintf(stderr,
               "  kernel replay: %zu splits, %zu flips (%.2f per split), %zu fold repairs; lean kernel %.0f/s, on "
               "memory touched beforehand %.0f/s\n",
               inserted, ops.size() - inserted, double(ops.size() - inserted) / double(inserted), repairs.size(),
               inserted / lean_seconds[0], inserted / lean_seconds[1]);
  return {inserted / seconds, inserted / lean_seconds[0]};
}

struct PeerRun {
  double seconds = 0;
  Mesh mesh;
};

// CGAL's Advancing Front Surface Reconstruction on the same points (base vertices + received).
PeerRun run_peer(const proto::Stream& s, const Received& r) {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  const proto::Quantizer q(s.box, s.quant_bits);
  std::vector<K::Point_3> points;
  for (const auto& b : s.base.positions) {
    const auto p = q.dequantize(b);
    points.emplace_back(p[0], p[1], p[2]);
  }
  for (const auto& p : r.points) points.emplace_back(p.position[0], p.position[1], p.position[2]);
  std::vector<std::array<std::size_t, 3>> facets;
  PeerRun run;
  const double t0 = cpu_seconds();
  CGAL::advancing_front_surface_reconstruction(points.begin(), points.end(), std::back_inserter(facets));
  run.seconds = cpu_seconds() - t0;
  std::vector<Mesh::VertexHandle> v;
  for (const auto& p : points) v.push_back(run.mesh.add_vertex(Point(p.x(), p.y(), p.z())));
  for (const auto& f : facets) run.mesh.add_face(v[f[0]], v[f[1]], v[f[2]]);  // non-manifold ones are skipped
  return run;
}

// The lossless rebuild of the same stream cut into packets of other sizes. The engine's result
// depends on its insertion order: on fandisk Loop⁴ (no feature edges, as subdivision rounds
// every crease), with the normal-variation threshold at 90°, packets of 125, 150 or 175 vertices
// left a fan of slivers 0.18 long at one base vertex (valence 142 at the end) that neither the
// flips nor the fold repair undo, Hausdorff 5.3%, where 120, 155, 170 and the server's 188 gave
// 0.0044% (2026-12-20; at 120° all give 0.0044%). Printed so that a return of it shows; not a target.
void print_packet_sizes(const proto::Stream& s, const Mesh& reference, const std::string& name) {
  const Received r = receive(s, 0, 17);
  std::printf("\nlossless %s by packet size (the server's: %zu vertices):\n%-14s %7s %9s %10s %9s %9s\n", name.c_str(),
              packet_vertices(s), "model", "packet", "H engine", "RMS eng", "rejected", "unfolded");
  for (std::size_t per : {packet_vertices(s), std::size_t{125}, std::size_t{150}, std::size_t{175}}) {
    const EngineRun run = run_engine(s, r, per);
    const auto d = geometry::surface_distance(run.mesh, reference);
    std::printf("%-14s %7zu %8.3f%% %9.5f%% %9zu %9zu\n", name.c_str(), per, 100 * d.hausdorff, 100 * d.rms,
                run.rejected, run.unfolded);
    std::fflush(stdout);
  }
}

int benchmark(const std::string& data, bool small, bool big) {
  struct Case {
    std::string name;
    Mesh mesh;
  };
  std::vector<Case> cases;
  if (small)
    for (const char* name : {"elephant", "bunny00"})
      cases.push_back({name, bench::load_mesh(data + "/" + name + ".off")});
  if (big) cases.push_back({"fandisk-loop4", bench::loop_subdivided(bench::load_mesh(data + "/fandisk.off"), 4)});

  std::printf("%-14s %5s %9s %11s %11s %11s %11s %11s %9s %9s %11s %9s %9s %10s %10s\n", "model", "loss", "points",
              "engine/s", "kernel/s", "lean/s", "floor-rnd/s", "floor-seq/s", "B/vertex", "B/v(own)", "peer/s",
              "H engine", "H peer", "RMS eng", "RMS peer");
  // The 1M stream and its model, for the packet-size table.
  struct Big {
    proto::Stream stream;
    const Case* model;
  };
  std::optional<Big> big_run;
  for (auto& c : cases) {
    server::DecomposeOptions options;
    options.model_name = c.name;
    const double t0 = cpu_seconds();
    const auto dec = server::decompose(c.mesh, options);
    std::fprintf(stderr, "%s: %zu vertices, base %zu, stream %zu, decomposed in %.1f s\n", c.name.c_str(),
                 c.mesh.n_vertices(), dec.summary.base_vertices, dec.summary.stream_vertices, cpu_seconds() - t0);
    const auto& s = dec.stream;
    if (c.mesh.n_vertices() >= kBigVertices) big_run = Big{s, &c};
    for (double loss : {0.0, 0.5}) {
      const Received r = receive(s, loss, 17);
      double mark = cpu_seconds();
      // Each phase's CPU time on stderr, so a slow row shows where its time went.
      auto phase = [&](const char* what) {
        const double now = cpu_seconds();
        std::fprintf(stderr, "  %s %.0f%%: %s %.1f s\n", c.name.c_str(), 100 * loss, what, now - mark);
        mark = now;
      };
      const EngineRun engine = run_engine(s, r);
      phase("engine");
      const double floor_random = floor_rate(s, r, true), floor_seq = floor_rate(s, r, false);
      const KernelRates kernel = kernel_rates(s, r, engine.mesh);
      phase("floors and kernel replay");
      // The peer runs on every model, the 1M stream too (issue 4 asks for it at 0% and 50%);
      // MESHCAST_BENCH_NO_PEER_BIG skips it there for a quick engine-only run.
      const bool with_peer = c.mesh.n_vertices() < kBigVertices || !std::getenv("MESHCAST_BENCH_NO_PEER_BIG");
      PeerRun peer;
      geometry::SurfaceDistance dp{};
      if (with_peer) {
        peer = run_peer(s, r);
        phase("peer (reconstruction and mesh)");
        dp = geometry::surface_distance(peer.mesh, c.mesh);
        phase("peer's surface distance");
      }
      const auto de = geometry::surface_distance(engine.mesh, c.mesh);
      phase("engine's surface distance");
      const double n = static_cast<double>(r.points.size());
      std::printf(
          "%-14s %4.0f%% %9zu %11.0f %11.0f %11.0f %11.0f %11.0f %9.0f %9.0f %11.0f %8.3f%% %8.3f%% %9.5f%% %9.5f%%\n",
          c.name.c_str(), 100 * loss, r.points.size(), engine.inserted / engine.seconds, kernel.openmesh, kernel.lean,
          floor_random, floor_seq, engine.bytes_per_vertex, engine.reported_bytes_per_vertex,
          with_peer ? n / peer.seconds : 0.0, 100 * de.hausdorff, 100 * dp.hausdorff, 100 * de.rms, 100 * dp.rms);
      std::fflush(stdout);
    }
  }
  std::printf(
      "\ntargets: engine >= 1,000,000 insertions/s on the 1M stream; <= 300 B/vertex (engine heap / final vertices);\n"
      "         engine/s >= 10x peer/s; at 50%% loss, H and RMS of the engine <= the peer's on the same points.\n"
      "floor: bare OpenMesh 1-to-3 splits of the base mesh (random / sequential face), no location, no flips.\n"
      "kernel: the engine's own splits and flips replayed on bare OpenMesh (no location, criterion or grid);\n"
      "lean: the same on a minimal array kernel with the same data (bench/support/lean_kernel.hpp).\n");
  if (big_run) print_packet_sizes(big_run->stream, big_run->model->mesh, big_run->model->name);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_rebuild: insertions/s and bytes/vertex of the rebuild engine on elephant, bunny00 and "
               "fandisk x Loop^4 (1.65M points), at 0% and 50% loss, beside the bare-split floor and CGAL's "
               "Advancing Front peer",
               "bench_rebuild"};
  std::string data = MESHCAST_TEST_DATA;
  bool small_only = false, big_only = false;
  app.add_option("DATA", data, "folder of the libcgal-demo models (default: the build's test-data)")->type_name("");
  auto* small = app.add_flag("--small", small_only, "the two real models only");
  app.add_flag("--big", big_only, "the 1.65M stream only")->excludes(small);
  return bench::run_bench(app, argc, argv, [&] { return benchmark(data, !big_only, !small_only); });
}
