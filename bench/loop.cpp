// bench_loop MESH OUT LEVELS: MESH Loop-subdivided LEVELS times, written to OUT (any format
// mesh_io writes, by its extension). Dense smooth inputs for the Python benchmarks, made the
// way bench_rebuild and bench_prep make theirs.
#include <cstdio>
#include <stdexcept>
#include <string>

#include "bench/support/bench_cli.hpp"
#include "bench/support/loop_subdivided.hpp"
#include "common/cli_units.hpp"
#include "common/mesh_io.hpp"

using namespace meshcast;

int main(int argc, char** argv) {
  CLI::App app{"bench_loop: MESH Loop-subdivided LEVELS times, written to OUT (its format by its extension)",
               "bench_loop"};
  std::string in, out;
  int levels = 1;
  app.add_option("MESH", in, "input mesh (.off .obj .ply .stl)")->required()->type_name("");
  app.add_option("OUT", out, "output mesh (.off .obj .ply .stl)")
      ->required()
      ->check(CLI::Validator(geometry::unwritable_mesh_file, ""))
      ->type_name("");
  app.add_option("LEVELS", levels, "subdivisions, 1..6 (each multiplies the faces by 4)")
      ->required()
      ->check(common::unlabelled(CLI::Range(1, 6)))
      ->type_name("");
  return bench::run_bench(app, argc, argv, [&] {
    const auto mesh = bench::loop_subdivided(bench::load_mesh(in), levels);
    std::string error;
    if (!geometry::write_mesh(mesh, out, *geometry::mesh_format_of(out), &error))
      throw std::runtime_error(out + ": " + error);
    std::printf("%zu vertices, %zu faces\n", mesh.n_vertices(), mesh.n_faces());
    return 0;
  });
}
