// Mesh files in and out: OFF, OBJ, PLY and STL, read by common/mesh_formats and written by OpenMesh IO.
// Reading validates (truncation, bad indices, NaN, non-manifold faces) and cleans up; writing is plain.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

#include "common/mesh.hpp"

namespace meshcast::geometry {

// A triangulated, validated mesh, or one line that names what is wrong with the file.
// Isolated vertices and zero-area triangles are dropped and counted, not errors.
struct MeshLoad {
  Mesh mesh;
  std::size_t dropped_isolated = 0;
  std::size_t dropped_degenerate = 0;
  std::string error;
  bool ok() const { return error.empty(); }
};

// The format comes from the file extension (.off .obj .ply .stl, any case). Polygons are
// fan-triangulated. The result has face normals and no deleted elements.
MeshLoad read_mesh(const std::string& path);

enum class MeshFormat { ply, obj, off, stl };

// "ply", "obj", "off", "stl" (any case, an optional leading dot); nullopt otherwise.
std::optional<MeshFormat> parse_mesh_format(std::string_view name);
// The format a file name's extension names (parse_mesh_format of it).
std::optional<MeshFormat> mesh_format_of(const std::string& path);

// What keeps write_mesh from writing `path`, checked before the work that makes the mesh: a
// name that is no mesh format, or common::unwritable_file's reasons; "" if it can be written.
std::string unwritable_mesh_file(const std::string& path);
// The file extension without the dot: "ply", "obj", "off", "stl".
const char* extension(MeshFormat format);

// PLY and STL binary, OBJ and OFF ascii. The format is given, not taken from `path`, so
// callers can write to a temporary name and rename it into place (this function does not).
// Deleted elements are left out (on a compacted copy). On failure, `error` names why.
bool write_mesh(const Mesh& mesh, const std::string& path, MeshFormat format, std::string* error);

}  // namespace meshcast::geometry
