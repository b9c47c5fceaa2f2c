// The four mesh file formats, parsed by meshcast itself: OpenMesh's readers crash on
// malformed PLY headers, flood the log on broken STL and misread OFF face colours (fuzz_mesh_file).
// Each reader turns a file's bytes into a polygon soup or one line naming what is wrong;
// common/mesh_io builds and checks the mesh from the soup.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "common/mesh.hpp"

namespace meshcast::geometry {

// Points, and polygons as runs of indices into them (not checked against points.size():
// mesh_io does that once for every format).
struct PolygonSoup {
  std::vector<Point> points;
  std::vector<std::uint32_t> sizes;   // corners per polygon, in order
  std::vector<std::int64_t> corners;  // every polygon's corners, one run after another
  // The number the file gives its first vertex and face, for messages: 1 in OBJ, 0 in OFF and PLY.
  std::int64_t first_number = 0;
  void add_polygon(const std::vector<std::int64_t>& polygon) {
    sizes.push_back(static_cast<std::uint32_t>(polygon.size()));
    corners.insert(corners.end(), polygon.begin(), polygon.end());
  }
};

// Each returns "" and fills *soup, or returns why the bytes are not such a file. Values a
// reader does not need (colours, normals, texture coordinates, other elements) are skipped.
std::string read_off(std::string_view bytes, PolygonSoup* soup);
std::string read_ply(std::string_view bytes, PolygonSoup* soup);
std::string read_obj(std::string_view bytes, PolygonSoup* soup);
std::string read_stl(std::string_view bytes, PolygonSoup* soup);

}  // namespace meshcast::geometry
