// meshcast-compare MESH REFERENCE: how far a mesh (a client's snapshot, say) is from a
// reference surface, as one JSON object: symmetric Hausdorff and RMS distances relative
// to the reference's bounding-box diagonal, by dense surface sampling (common/surface_distance).
#include <iostream>
#include <stdexcept>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "common/cli_units.hpp"
#include "common/mesh_io.hpp"
#include "common/surface_distance.hpp"
#include "common/tool_main.hpp"

namespace {

using namespace meshcast;

int compare(int argc, char** argv) {
  CLI::App app{"meshcast-compare: the distance between a mesh and a reference surface, relative to the "
               "reference's diagonal; prints one JSON object",
               "meshcast-compare"};
  std::string mesh_path, reference_path;
  std::size_t samples = 0;
  app.add_option("MESH", mesh_path, "mesh to measure (.off .obj .ply .stl)")->required()->type_name("");
  app.add_option("REFERENCE", reference_path, "reference mesh")->required()->type_name("");
  // 100M face samples take minutes; more would take hours, which no one asks for on purpose.
  app.add_option("--samples", samples,
                 "face samples per direction, about (every vertex is sampled too; default 0: 4 x the larger face "
                 "count, clamped to 50k..1M; at most 100M)")
      ->check(common::unlabelled(CLI::Range(std::size_t{0}, std::size_t{100'000'000})))
      ->type_name("N");
  if (!common::parse_or_help<std::invalid_argument>(app, argc, argv)) return 0;
  const auto mesh = geometry::read_mesh(mesh_path);
  if (!mesh.ok()) throw std::invalid_argument(mesh.error);
  const auto reference = geometry::read_mesh(reference_path);
  if (!reference.ok()) throw std::invalid_argument(reference.error);
  const auto d = geometry::surface_distance(mesh.mesh, reference.mesh, samples);
  nlohmann::json out = {{"hausdorff", d.hausdorff},
                        {"rms", d.rms},
                        {"diagonal", d.diagonal},
                        {"samples", d.samples},
                        {"vertices", mesh.mesh.n_vertices()},
                        {"faces", mesh.mesh.n_faces()},
                        {"reference_vertices", reference.mesh.n_vertices()}};
  std::cout << out.dump() << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return common::run_tool<std::invalid_argument>("meshcast-compare", [&] { return compare(argc, argv); });
}
