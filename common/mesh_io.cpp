#include "common/mesh_io.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <span>
#include <vector>

#include <OpenMesh/Core/IO/MeshIO.hh>

#include "common/atomic_file.hpp"
#include "common/mesh_formats/polygon_soup.hpp"
#include "common/mesh_formats/text_tokens.hpp"
#include "common/openmesh_quiet.hpp"
#include "common/read_file.hpp"

namespace meshcast::geometry {

namespace {

bool zero_area(const Point& a, const Point& b, const Point& c) {
  const double longest = std::max({(b - a).sqrnorm(), (c - b).sqrnorm(), (a - c).sqrnorm()});
  const double twice_area = OpenMesh::cross(b - a, c - a).norm();
  // Relative to the longest edge: a needle whose height is 1e-12 of its length is no triangle.
  return !(longest > 0) || twice_area <= 1e-12 * longest;
}

// Whether a polygon names a vertex twice (sorted copy: a hostile polygon may be huge).
bool repeats_a_corner(std::span<const std::int64_t> polygon, std::vector<std::int64_t>& scratch) {
  scratch.assign(polygon.begin(), polygon.end());
  std::sort(scratch.begin(), scratch.end());
  return std::adjacent_find(scratch.begin(), scratch.end()) != scratch.end();
}

// "1 face", "2 faces", "2 vertices".
std::string plural(std::size_t n, const std::string& what) {
  if (n == 1) return "1 " + what;
  return std::to_string(n) + " " + (what == "vertex" ? std::string("vertices") : what + "s");
}

// The verb after plural(n, ...): "1 face is", "2 faces are".
const char* is_are(std::size_t n) { return n == 1 ? " is" : " are"; }

std::string parse(MeshFormat format, std::string_view bytes, PolygonSoup* soup) {
  switch (format) {
    case MeshFormat::off: return read_off(bytes, soup);
    case MeshFormat::ply: return read_ply(bytes, soup);
    case MeshFormat::obj: return read_obj(bytes, soup);
    case MeshFormat::stl: return read_stl(bytes, soup);
  }
  return "unknown mesh format";
}

// The soup's polygons, fan-triangulated, as a mesh: isolated vertices, polygons that repeat
// a corner and zero-area triangles are dropped and counted; a polygon OpenMesh cannot add
// (an edge with more than two faces, inconsistent orientation, or a vertex where two
// surfaces touch) is an error.
// Coordinates are floats, as OpenMesh's readers made them (the text readers parse them as
// floats; a double property is rounded here): reading OFF text as doubles instead (a change
// of about 1e-8 of the diagonal) moved decompositions enough to take homer's unchecked rebuild
// from Hausdorff 0.88% to 1.11% and fandisk_large's from 0.38% to 1.35% (bench/models), and
// every figure measured so far was measured on floats.
std::string build(PolygonSoup& soup, MeshLoad* load) {
  const std::size_t n = soup.points.size();
  // Vertices and faces as the file numbers them: OBJ users count from 1.
  const auto number = [&](std::int64_t i) { return std::to_string(i + soup.first_number); };
  for (std::size_t v = 0; v < n; ++v) {
    auto& p = soup.points[v];
    p = Point(OpenMesh::Vec3f(p));
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
      return "vertex " + number(static_cast<std::int64_t>(v)) + " has a non-finite coordinate";
  }
  if (soup.sizes.empty()) return "no faces (not a surface mesh)";
  std::vector<std::array<std::uint32_t, 3>> triangles;
  std::vector<std::size_t> polygon_of;  // the polygon each triangle comes from
  std::vector<std::int64_t> scratch;
  std::size_t start = 0;
  for (std::size_t f = 0; f < soup.sizes.size(); ++f) {
    const std::span<const std::int64_t> polygon(soup.corners.data() + start, soup.sizes[f]);
    start += soup.sizes[f];
    for (const std::int64_t i : polygon)
      if (i < 0 || static_cast<std::uint64_t>(i) >= n)
        return "face " + number(static_cast<std::int64_t>(f)) + " references vertex " + number(i) +
               " but the file has " + plural(n, "vertex");
    if (repeats_a_corner(polygon, scratch)) {
      ++load->dropped_degenerate;
      continue;
    }
    for (std::size_t i = 1; i + 1 < polygon.size(); ++i) {
      const std::array<std::uint32_t, 3> t{static_cast<std::uint32_t>(polygon[0]),
                                           static_cast<std::uint32_t>(polygon[i]),
                                           static_cast<std::uint32_t>(polygon[i + 1])};
      if (zero_area(soup.points[t[0]], soup.points[t[1]], soup.points[t[2]])) {
        ++load->dropped_degenerate;
        continue;
      }
      triangles.push_back(t);
      polygon_of.push_back(f);
    }
  }
  std::vector<Mesh::VertexHandle> handles(n);
  std::vector<bool> used(n, false);
  for (const auto& t : triangles)
    for (auto v : t) used[v] = true;
  load->mesh.reserve(n, 3 * n, triangles.size());
  for (std::size_t v = 0; v < n; ++v) {
    if (used[v])
      handles[v] = load->mesh.add_vertex(soup.points[v]);
    else
      ++load->dropped_isolated;
  }
  std::size_t non_manifold = 0, last_refused = SIZE_MAX;
  {
    OpenMeshQuiet quiet;  // add_face complains on omerr of each face it refuses
    for (std::size_t k = 0; k < triangles.size(); ++k) {
      const auto& t = triangles[k];
      if (load->mesh.add_face(handles[t[0]], handles[t[1]], handles[t[2]]).is_valid()) continue;
      if (polygon_of[k] != last_refused) ++non_manifold;
      last_refused = polygon_of[k];
    }
  }
  if (non_manifold > 0)
    return plural(non_manifold, "face") + is_are(non_manifold) +
           " non-manifold (an edge with more than two faces, inconsistent orientation, or a vertex where two "
           "surfaces touch), so the mesh is refused";
  if (load->mesh.n_faces() == 0) return "no triangle with non-zero area";
  load->mesh.update_face_normals();
  return {};
}

// Why `path` cannot be read as a mesh, or "" with load->mesh built.
std::string read_into(const std::string& path, MeshLoad* load) {
  const auto format = mesh_format_of(path);
  if (!format) return "unknown mesh format (expected .off, .obj, .ply or .stl)";
  if (auto why = common::unreadable_file(path); !why.empty()) return why;
  std::string bytes;
  if (!common::read_file(path, &bytes)) return "cannot open file";
  if (bytes.empty()) return "empty file";
  // An editor's UTF-8 byte order mark before a text format: OBJ's first vertex line went
  // unread with it, and every face then named the wrong vertices. (STL's reader sees to its
  // own: a binary STL's header is any 80 bytes.)
  const std::string_view content =
      *format == MeshFormat::stl ? std::string_view(bytes) : text::without_byte_order_mark(bytes);
  PolygonSoup soup;
  if (auto why = parse(*format, content, &soup); !why.empty()) return why;
  bytes = std::string();
  return build(soup, load);
}

}  // namespace

std::optional<MeshFormat> parse_mesh_format(std::string_view name) {
  std::string s = text::lower(name);
  if (!s.empty() && s[0] == '.') s.erase(0, 1);
  if (s == "ply") return MeshFormat::ply;
  if (s == "obj") return MeshFormat::obj;
  if (s == "off") return MeshFormat::off;
  if (s == "stl") return MeshFormat::stl;
  return std::nullopt;
}

std::optional<MeshFormat> mesh_format_of(const std::string& path) {
  return parse_mesh_format(std::filesystem::path(path).extension().string());
}

const char* extension(MeshFormat format) {
  switch (format) {
    case MeshFormat::ply: return "ply";
    case MeshFormat::obj: return "obj";
    case MeshFormat::off: return "off";
    case MeshFormat::stl: return "stl";
  }
  return "ply";
}

// One return of one named MeshLoad: OpenMesh's meshes have no move constructor (a virtual
// destructor), so any other return copies the mesh (1.4 s and twice the memory for 1.66M vertices).
MeshLoad read_mesh(const std::string& path) {
  MeshLoad load;
  if (auto why = read_into(path, &load); !why.empty()) {
    load.error = path + ": " + why;
    load.mesh = Mesh();
  }
  return load;
}

std::string unwritable_mesh_file(const std::string& path) {
  if (!mesh_format_of(path)) return "the output must end in .ply, .obj, .off or .stl: " + path;
  return common::unwritable_file(path);
}

bool write_mesh(const Mesh& mesh, const std::string& path, MeshFormat format, std::string* error) {
  OpenMesh::IO::Options options;
  if (format == MeshFormat::ply || format == MeshFormat::stl) options += OpenMesh::IO::Options::Binary;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) {
    if (error) *error = path + ": cannot open for writing: " + std::strerror(errno);
    return false;
  }
  // OpenMesh's exporters index vertices by handle, so deleted elements must go first.
  const auto has_deleted = [&] {
    if (!mesh.has_vertex_status() || !mesh.has_face_status()) return false;
    for (auto v : mesh.all_vertices())
      if (mesh.status(v).deleted()) return true;
    for (auto f : mesh.all_faces())
      if (mesh.status(f).deleted()) return true;
    return false;
  };
  std::optional<Mesh> compact;
  if (has_deleted()) {
    compact.emplace(mesh);
    compact->garbage_collection();
  }
  bool ok = false;
  errno = 0;
  {
    OpenMeshQuiet quiet;
    // Ascii precision 10: dequantized 24-bit positions keep their value.
    ok = OpenMesh::IO::write_mesh(compact ? *compact : mesh, out, std::string(".") + extension(format), options, 10);
  }
  out.flush();
  if (!ok || !out) {
    // A stream that failed has errno from its write (a full disk, say).
    const std::string why = !out && errno != 0 ? std::string(": ") + std::strerror(errno) : "";
    if (error) *error = path + ": writing the " + extension(format) + " file failed" + why;
    return false;
  }
  return true;
}

}  // namespace meshcast::geometry
