// libFuzzer target: the mesh file reader, as meshcast-prep and meshcast-server read a user's
// model. Input: [format u8][file bytes]; the first byte picks .off, .ply, .obj or .stl. Checked:
// no crash and bounded memory, an error is one line, and a mesh that reads is consistent
// (OpenMesh's checker) with every point finite and at least one face.
#include <unistd.h>

#include <OpenMesh/Tools/Utils/MeshCheckerT.hh>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "common/mesh_io.hpp"

using meshcast::geometry::Mesh;

namespace {

void check(bool ok) {
  if (!ok) std::abort();
}

// One directory per fuzzing process, removed at exit.
const std::filesystem::path& scratch() {
  static const std::filesystem::path dir = [] {
    std::string pattern = (std::filesystem::temp_directory_path() / "fuzz-mesh-file-XXXXXX").string();
    check(::mkdtemp(pattern.data()) != nullptr);
    std::atexit([] { std::filesystem::remove_all(scratch()); });
    return std::filesystem::path(pattern);
  }();
  return dir;
}

bool consistent(const Mesh& mesh) {
  std::ostringstream sink;
  return OpenMesh::Utils::MeshCheckerT<Mesh>(mesh).check(OpenMesh::Utils::MeshCheckerT<Mesh>::CHECK_ALL, sink);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  static const char* const kExtensions[] = {"off", "ply", "obj", "stl"};
  const auto path = (scratch() / (std::string("input.") + kExtensions[data[0] % 4])).string();
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data + 1), static_cast<std::streamsize>(size - 1));
    check(static_cast<bool>(out));
  }
  const auto load = meshcast::geometry::read_mesh(path);
  if (!load.ok()) {
    check(load.error.find('\n') == std::string::npos);
    return 0;
  }
  check(load.mesh.n_faces() > 0);
  for (auto v : load.mesh.vertices()) {
    const auto& p = load.mesh.point(v);
    check(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]));
  }
  check(consistent(load.mesh));
  return 0;
}
