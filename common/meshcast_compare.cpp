// meshcast-compare MESH REFERENCE: how far a mesh (a client's snapshot, say) is from a
// reference surface, as one JSON object: symmetric Hausdorff and RMS distances relative
// to the reference's bounding-box diagonal, by dense surface sampling (common/surface_distance).
#include <CLI/CLI.hpp>
#include <iostream>
#include <nlohmann/json.hpp>

#include "common/mesh_io.hpp"
#include "common/surface_distance.hpp"

int main(int argc, char** argv) {
  using namespace meshcast;
  CLI::App app{"Distance between a mesh and a reference surface, relative to the reference's diagonal"};
  std::string mesh_path, reference_path;
  std::size_t samples = 0;
  app.add_option("MESH", mesh_path, "Mesh to measure (OFF, OBJ, PLY, STL)")->required();
  app.add_option("REFERENCE", reference_path, "Reference mesh")->required();
  app.add_option("--samples", samples, "Surface samples per direction (0: from the face counts)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }

  const auto mesh = geometry::read_mesh(mesh_path);
  if (!mesh.ok()) {
    std::cerr << "meshcast-compare: " << mesh.error << "\n";
    return 2;
  }
  const auto reference = geometry::read_mesh(reference_path);
  if (!reference.ok()) {
    std::cerr << "meshcast-compare: " << reference.error << "\n";
    return 2;
  }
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
