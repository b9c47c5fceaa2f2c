// bench_read: seconds to read a big mesh file with meshcast's readers (common/mesh_formats,
// then mesh_io's checks and the mesh they build) beside OpenMesh's own readers on the same
// file, in each format the tools read: armadillo x Loop^3 (1.66M vertices) written as binary
// PLY, OFF, OBJ and binary STL. The two readers take turns; each figure is the best of three.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>

#include <OpenMesh/Core/IO/MeshIO.hh>

#include "bench/support/bench_cli.hpp"
#include "bench/support/loop_subdivided.hpp"
#include "common/cli_units.hpp"
#include "common/mesh_io.hpp"

using meshcast::geometry::Mesh;
using meshcast::geometry::MeshFormat;

namespace {

namespace fs = std::filesystem;

template <typename Read>
double seconds_of(Read&& read) {
  const auto start = std::chrono::steady_clock::now();
  read();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

int benchmark(int levels) {
  const Mesh model =
      meshcast::bench::loop_subdivided(meshcast::bench::load_mesh(std::string(MESHCAST_TEST_DATA) + "/armadillo.off"),
                                       levels);
  char folder_template[] = "/tmp/bench_read-XXXXXX";
  if (!::mkdtemp(folder_template)) throw std::runtime_error("cannot make a temporary folder");
  const fs::path folder = folder_template;
  struct Cleanup {
    fs::path folder;
    ~Cleanup() { fs::remove_all(folder); }
  } cleanup{folder};
  omlog().disable();  // OpenMesh's readers and writers announce each file
  std::printf("armadillo x Loop^%d: %zu vertices, %zu faces; best of 3 (s)\n", levels, model.n_vertices(),
              model.n_faces());
  std::printf("%-6s %9s %10s %10s %12s %8s\n", "format", "MB", "meshcast", "MB/s", "OpenMesh", "ratio");
  for (auto format : {MeshFormat::ply, MeshFormat::off, MeshFormat::obj, MeshFormat::stl}) {
    const fs::path path = folder / (std::string("model.") + meshcast::geometry::extension(format));
    std::string error;
    if (!meshcast::geometry::write_mesh(model, path.string(), format, &error)) throw std::runtime_error(error);
    double ours = 1e9, theirs = 1e9;
    for (int run = 0; run < 3; ++run) {
      ours = std::min(ours, seconds_of([&] {
                        const auto load = meshcast::geometry::read_mesh(path.string());
                        if (!load.ok() || load.mesh.n_faces() != model.n_faces())
                          throw std::runtime_error("meshcast misread " + path.string() + ": " + load.error);
                      }));
      theirs = std::min(theirs, seconds_of([&] {
                          Mesh mesh;
                          if (!OpenMesh::IO::read_mesh(mesh, path.string()) || mesh.n_faces() != model.n_faces())
                            throw std::runtime_error("OpenMesh misread " + path.string());
                        }));
    }
    const double mb = static_cast<double>(fs::file_size(path)) / 1e6;
    std::printf("%-6s %9.1f %10.2f %10.0f %12.2f %7.2fx\n", meshcast::geometry::extension(format), mb, ours,
                mb / ours, theirs, ours / theirs);
    fs::remove(path);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_read: seconds to read armadillo x Loop^3 (1.66M vertices) as binary PLY, OFF, OBJ and binary "
               "STL with meshcast's readers beside OpenMesh's own, best of three",
               "bench_read"};
  int levels = 3;
  app.add_option("--levels", levels, "Loop subdivisions of armadillo, 0..4 (default 3)")
      ->check(meshcast::common::unlabelled(CLI::Range(0, 4)))
      ->type_name("N");
  return meshcast::bench::run_bench(app, argc, argv, [&] { return benchmark(levels); });
}
