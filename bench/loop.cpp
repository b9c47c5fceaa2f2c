// bench_loop MESH OUT LEVELS: MESH Loop-subdivided LEVELS times, written to OUT (any format
// mesh_io writes, by its extension). Dense smooth inputs for the Python benchmarks, made the
// way bench_rebuild and bench_prep make theirs.
#include <cstdio>
#include <cstdlib>
#include <string>

#include "bench/support/loop_subdivided.hpp"
#include "common/mesh_io.hpp"

using namespace meshcast;

int main(int argc, char** argv) {
  if (argc != 4 || std::atoi(argv[3]) < 1) {
    std::fprintf(stderr, "usage: bench_loop MESH OUT LEVELS (LEVELS >= 1)\n");
    return 2;
  }
  auto load = geometry::read_mesh(argv[1]);
  if (!load.ok()) {
    std::fprintf(stderr, "bench_loop: %s\n", load.error.c_str());
    return 1;
  }
  const std::string out = argv[2];
  const auto format = geometry::mesh_format_of(out);
  std::string error;
  const auto mesh = bench::loop_subdivided(std::move(load.mesh), std::atoi(argv[3]));
  if (!format || !geometry::write_mesh(mesh, out, *format, &error)) {
    std::fprintf(stderr, "bench_loop: %s: %s\n", out.c_str(), format ? error.c_str() : "unknown mesh format");
    return 1;
  }
  std::printf("%zu vertices, %zu faces\n", mesh.n_vertices(), mesh.n_faces());
}
