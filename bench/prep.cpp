// bench_prep: decomposition speed (vertices removed per second) beside plain OpenMesh quadric
// decimation (ModQuadricT alone) to the same face target, measured in the same run (issue 3).
// Targets: prep within 3x of plain; a >= 1M-vertex mesh prepared in under 60 s. Each model is
// prepared twice: decomposed alone (meshcast-prep --rebuild-tolerance 0), and as meshcast-prep
// does by default, its decomposition checked by simulated lossless rebuilds and redone with
// the vertices they name kept (checked_decomposition.hpp), beside the same goals.
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <stdexcept>
#include <string>
#include <vector>

#include <OpenMesh/Tools/Decimater/DecimaterT.hh>
#include <OpenMesh/Tools/Decimater/ModQuadricT.hh>
#include <spdlog/spdlog.h>

#include "bench/support/bench_cli.hpp"
#include "bench/support/loop_subdivided.hpp"
#include "client/lossless_check.hpp"
#include "common/mesh_io.hpp"
#include "server/decompose/checked_decomposition.hpp"

using meshcast::geometry::Mesh;

namespace {

constexpr std::size_t kBaseFaces = 1000;

struct Row {
  std::string model;
  std::size_t vertices = 0;
  std::size_t prep_removed = 0, plain_removed = 0;
  double prep_seconds = 0, plain_seconds = 0;
  double prep_cpu = 0, plain_cpu = 0;  // this process's CPU time: the machine may be shared
  std::size_t prep_faces = 0;
  // The default, checked preparation: seconds, decompositions, base faces, lossless Hausdorff.
  double checked_seconds = 0, checked_cpu = 0, checked_hausdorff = 0;
  int decompositions = 0;
  std::size_t checked_faces = 0;
};

Row measure(const std::string& name, const Mesh& mesh) {
  Row row;
  row.model = name;
  row.vertices = mesh.n_vertices();
  meshcast::server::DecomposeOptions options;
  options.base_faces = kBaseFaces;
  {
    const auto cpu = std::clock();
    const auto d = meshcast::server::decompose(mesh, options);
    row.prep_cpu = double(std::clock() - cpu) / CLOCKS_PER_SEC;
    row.prep_seconds = d.summary.seconds;
    row.prep_removed = d.summary.stream_vertices;
    row.prep_faces = d.summary.base_faces;
  }
  {
    const auto cpu = std::clock();
    const auto d = meshcast::server::decompose_checked(mesh, options, meshcast::client::check_lossless,
                                                       meshcast::server::CheckOptions{});
    row.checked_cpu = double(std::clock() - cpu) / CLOCKS_PER_SEC;
    row.checked_seconds = d.summary.seconds;
    row.checked_faces = d.summary.base_faces;
    row.decompositions = d.summary.decompositions;
    row.checked_hausdorff = d.summary.lossless_hausdorff.value_or(0);
  }
  {
    Mesh plain = mesh;
    const auto start = std::chrono::steady_clock::now();
    const auto cpu = std::clock();
    OpenMesh::Decimater::DecimaterT<Mesh> decimater(plain);
    OpenMesh::Decimater::ModQuadricT<Mesh>::Handle quadric;
    decimater.add(quadric);
    decimater.initialize();
    row.plain_removed = decimater.decimate_to_faces(0, kBaseFaces);
    plain.garbage_collection();
    row.plain_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    row.plain_cpu = double(std::clock() - cpu) / CLOCKS_PER_SEC;
  }
  return row;
}

int benchmark(bool quick) {
  spdlog::set_level(spdlog::level::warn);
  const std::string data = MESHCAST_TEST_DATA;
  std::vector<Row> rows;
  rows.push_back(measure("elephant.off", meshcast::bench::load_mesh(data + "/elephant.off")));
  rows.push_back(measure("bunny00.off", meshcast::bench::load_mesh(data + "/bunny00.off")));
  if (!quick) {
    // Large inputs: Loop subdivision of real models, as DESIGN.md asks: armadillo (26k -> 1.66M
    // vertices, smooth) and man (17k -> 1.12M, with creases and locked vertices).
    for (const char* name : {"armadillo.off", "man.off"}) {
      const Mesh big = meshcast::bench::loop_subdivided(meshcast::bench::load_mesh(data + "/" + name), 3);
      rows.push_back(measure(std::string(name) + " x Loop^3", big));
    }
  }

  std::printf("target: %zu base faces; goal: prep <= 3.0x plain time, >= 1M vertices in < 60 s\n", kBaseFaces);
  std::printf("times are wall (cpu) seconds; ratio = prep/plain wall (cpu)\n");
  auto goal_of = [](double seconds, double plain, std::size_t vertices) {
    std::string goal = seconds / plain <= 3.0 ? "ratio ok" : "ratio MISSED";
    if (vertices >= 1000000) goal += seconds < 60 ? ", <60 s ok" : ", <60 s MISSED (wall)";
    return goal;
  };
  std::printf("\ndecomposed alone (--rebuild-tolerance 0):\n");
  std::printf("%-24s %9s %6s %9s %17s %10s %17s %10s %15s %s\n", "model", "vertices", "faces", "removed", "prep s",
              "prep v/s", "plain s", "plain v/s", "ratio", "goal");
  for (const auto& r : rows) {
    const double ratio = r.prep_seconds / r.plain_seconds, cpu_ratio = r.prep_cpu / r.plain_cpu;
    const std::string goal = goal_of(r.prep_seconds, r.plain_seconds, r.vertices);
    std::printf("%-24s %9zu %6zu %9zu %8.2f (%6.2f) %10.0f %8.2f (%6.2f) %10.0f %6.2fx (%5.2fx) %s\n", r.model.c_str(),
                r.vertices, r.prep_faces, r.prep_removed, r.prep_seconds, r.prep_cpu, r.prep_removed / r.prep_seconds,
                r.plain_seconds, r.plain_cpu, r.plain_removed / r.plain_seconds, ratio, cpu_ratio, goal.c_str());
  }
  std::printf("\nchecked, as meshcast-prep by default (cpu counts both threads of the check):\n");
  std::printf("%-24s %6s %8s %17s %15s %9s %s\n", "model", "faces", "decomps", "prep s", "ratio", "lossless",
              "goal");
  for (const auto& r : rows) {
    const double ratio = r.checked_seconds / r.plain_seconds, cpu_ratio = r.checked_cpu / r.plain_cpu;
    std::printf("%-24s %6zu %8d %8.2f (%6.2f) %6.2fx (%5.2fx) %8.3f%% %s\n", r.model.c_str(), r.checked_faces,
                r.decompositions, r.checked_seconds, r.checked_cpu, ratio, cpu_ratio, 100 * r.checked_hausdorff,
                goal_of(r.checked_seconds, r.plain_seconds, r.vertices).c_str());
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_prep: decomposition speed beside plain ModQuadricT decimation to the same face target, on "
               "elephant, bunny00 and armadillo and man x Loop^3 (1.66M and 1.12M vertices), decomposed alone and "
               "checked as meshcast-prep does by default",
               "bench_prep"};
  bool quick = false;
  app.add_flag("--quick", quick, "skip the two Loop-subdivided meshes");
  return meshcast::bench::run_bench(app, argc, argv, [&] { return benchmark(quick); });
}
