// Guards the mesh file parsers: each format reads what its writers produce (other properties,
// elements and records skipped), and broken or hostile bytes give one clear error, fast and
// without allocating what a header merely declares.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <string>

#include "common/mesh_formats/polygon_soup.hpp"

namespace {

using meshcast::geometry::Point;
using meshcast::geometry::PolygonSoup;

template <typename T>
void append(std::string& out, T value, bool big_endian = false) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  if (big_endian) std::reverse(bytes, bytes + sizeof(T));
  out.append(bytes, sizeof(T));
}

const char* kPlyHeader =
    "element vertex 4\nproperty double x\nproperty double y\nproperty double z\nproperty uchar red\n"
    "element face 2\nproperty list uchar int vertex_indices\nproperty list uchar float texcoord\n"
    "element edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n";

std::string binary_ply(bool big_endian) {
  std::string out = std::string("ply\nformat ") + (big_endian ? "binary_big_endian" : "binary_little_endian") +
                    " 1.0\ncomment a square\n" + kPlyHeader;
  for (int v = 0; v < 4; ++v) {
    for (double c : {double(v % 2), double(v / 2), 0.5}) append(out, c, big_endian);
    out.push_back(static_cast<char>(200));
  }
  for (const auto& face : {std::array<int, 3>{0, 1, 2}, std::array<int, 3>{1, 3, 2}}) {
    out.push_back(3);
    for (int v : face) append(out, v, big_endian);
    out.push_back(1);
    append(out, 0.25f, big_endian);
  }
  append(out, 0, big_endian);
  append(out, 1, big_endian);
  return out;
}

void expect_square(const PolygonSoup& soup) {
  ASSERT_EQ(soup.points.size(), 4u);
  EXPECT_EQ(soup.points[3], Point(1, 1, 0.5));
  ASSERT_EQ(soup.sizes.size(), 2u);
  EXPECT_EQ(soup.corners, (std::vector<std::int64_t>{0, 1, 2, 1, 3, 2}));
}

TEST(MeshFormats, PlyInEveryEncoding) {
  const std::string text = std::string("ply\nformat ascii 1.0\n") + kPlyHeader +
                           "0 0 0.5 200\n1 0 0.5 200\n0 1 0.5 200\n1 1 0.5 200\n3 0 1 2 1 0.25\n3 1 3 2 1 0.25\n0 1\n";
  for (const std::string& bytes : {text, binary_ply(false), binary_ply(true)}) {
    PolygonSoup soup;
    ASSERT_EQ(meshcast::geometry::read_ply(bytes, &soup), "");
    expect_square(soup);
  }
}

// fuzz_mesh_file's first finding crashed OpenMesh's reader: a property before any element.
TEST(MeshFormats, PlyRefusesBrokenHeadersAndBodies) {
  auto error = [](const std::string& bytes) {
    PolygonSoup soup;
    return meshcast::geometry::read_ply(bytes, &soup);
  };
  EXPECT_NE(error("ply\nformat ascii 1.0\nproperty float x\nend_header\n").find("before any element"),
            std::string::npos);
  EXPECT_NE(error("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n").find("no end_header"),
            std::string::npos);
  EXPECT_NE(error("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n").find("x, y and z"),
            std::string::npos);
  // Declared counts far beyond what the bytes can hold: an error, not an allocation.
  const std::string huge =
      "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\n"
      "property float y\nproperty float z\nend_header\n0000";
  EXPECT_NE(error(huge).find("truncated"), std::string::npos) << error(huge);
  std::string truncated = binary_ply(false);
  truncated.resize(truncated.size() - 9);
  EXPECT_NE(error(truncated).find("truncated"), std::string::npos) << error(truncated);
  std::string long_list =
      "ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list int int vertex_indices\nend_header\n";
  append(long_list, 2000000000);
  EXPECT_NE(error(long_list).find("bad list length"), std::string::npos) << error(long_list);
  // Counts and indices beyond any integer (converting them would be undefined).
  const std::string text_face =
      "ply\nformat ascii 1.0\nelement face 1\nproperty list double double vertex_indices\n"
      "end_header\n";
  EXPECT_NE(error(text_face + "1e300 0 1 2\n").find("bad list length"), std::string::npos);
  EXPECT_NE(error(text_face + "3 0 1e300 2\n").find("non-integer index"), std::string::npos);
  EXPECT_NE(error("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
                  "end_header\n0 zero 0\n")
                .find("not a number"),
            std::string::npos);
}

TEST(MeshFormats, StlBinaryAndTextWeldCorners) {
  std::string binary = "solid but binary" + std::string(64, ' ');  // binary files may start with "solid"
  append(binary, std::uint32_t{2});
  for (const auto& t :
       {std::array<float, 9>{0, 0, .5f, 1, 0, .5f, 0, 1, .5f}, std::array<float, 9>{1, 0, .5f, 1, 1, .5f, 0, 1, .5f}}) {
    for (float n : {0.f, 0.f, 1.f}) append(binary, n);
    for (float c : t) append(binary, c);
    append(binary, std::uint16_t{0});
  }
  const std::string text =
      "solid square\n  facet normal 0 0 1\n    outer loop\n      vertex 0 0 0.5\n      vertex 1 0 0.5\n"
      "      vertex 0 1 0.5\n    endloop\n  endfacet\n  facet normal 0 0 1\n    outer loop\n      vertex 1 0 0.5\n"
      "      vertex 1 1 0.5\n      vertex 0 1 0.5\n    endloop\n  endfacet\nendsolid square\n";
  for (const std::string& bytes : {binary, text}) {
    PolygonSoup soup;
    ASSERT_EQ(meshcast::geometry::read_stl(bytes, &soup), "");
    expect_square(soup);
  }
  // Two solids, one triangle each, make one soup.
  const std::size_t second = text.find("  facet", text.find("endfacet"));
  const std::string two_solids = text.substr(0, second) + "endsolid a\nsolid b\n" + text.substr(second);
  PolygonSoup soup;
  ASSERT_EQ(meshcast::geometry::read_stl(two_solids, &soup), "");
  expect_square(soup);
  EXPECT_NE(meshcast::geometry::read_stl(binary.substr(0, binary.size() - 1), &soup).find("truncated"),
            std::string::npos);
  // A count below the triangles there are: reading only the count left a hole, quietly. Less
  // than a triangle past them may be a writer's padding.
  std::string undercounted = std::string(80, ' ');
  append(undercounted, std::uint32_t{1});
  undercounted += binary.substr(84);
  EXPECT_EQ(meshcast::geometry::read_stl(undercounted, &soup),
            "binary STL declares 1 triangles, but the file holds 1 more after them (a wrong count)");
  PolygonSoup padded;
  EXPECT_EQ(meshcast::geometry::read_stl(undercounted.substr(0, undercounted.size() - 1), &padded), "");
  EXPECT_EQ(padded.sizes.size(), 1u);
  // Garbage inside a facet: one clear error (OpenMesh read such a file as one with no faces).
  EXPECT_NE(meshcast::geometry::read_stl("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
                                         "\x01\x02 junk\n",
                                         &soup)
                .find("three vertices"),
            std::string::npos);
  for (std::size_t cut : {text.find("endloop"), text.find("vertex 1 1") + 9, text.find("endsolid")})
    EXPECT_NE(meshcast::geometry::read_stl(text.substr(0, cut), &soup).find("truncated"), std::string::npos) << cut;
}

TEST(MeshFormats, ObjIndicesCountFromOneOrBackFromTheEnd) {
  PolygonSoup soup;
  ASSERT_EQ(meshcast::geometry::read_obj("# square\nmtllib x.mtl\nv 0 0 0.5\nv 1 0 0.5\nv 0 1 0.5\nv 1 1 0.5 1.0\n"
                                         "vt 0 0\nvn 0 0 1\ng square\nf 1/1/1 2//1 3\nf -3 -1 -2\n",
                                         &soup),
            "");
  expect_square(soup);
  EXPECT_NE(meshcast::geometry::read_obj("v 0 0 0\nf 1 2\n", &soup).find("fewer than 3"), std::string::npos);
  EXPECT_NE(meshcast::geometry::read_obj("v 0 0 0\nf 1 0 2\n", &soup).find("bad vertex index"), std::string::npos);
  EXPECT_NE(meshcast::geometry::read_obj("v 0 0\n", &soup).find("three numbers"), std::string::npos);
}

TEST(MeshFormats, OffVariantsAndErrors) {
  PolygonSoup soup;
  ASSERT_EQ(meshcast::geometry::read_off("STOFF\n4 2 0\n0 0 0.5 0 0\n1 0 0.5 1 0\n0 1 0.5 0 1\n1 1 0.5 1 1\n"
                                         "3 0 1 2\n3 1 3 2 255 0 0\n",
                                         &soup),
            "");
  expect_square(soup);
  EXPECT_NE(meshcast::geometry::read_off("OFF BINARY\n", &soup).find("not supported"), std::string::npos);
  EXPECT_NE(meshcast::geometry::read_off("4OFF\n", &soup).find("not supported"), std::string::npos);
  EXPECT_NE(meshcast::geometry::read_off("PLY\n", &soup).find("no OFF header"), std::string::npos);
}

}  // namespace
