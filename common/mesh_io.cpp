#include "common/mesh_io.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <vector>

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/IO/importer/ImporterT.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>

namespace meshcast::geometry {

namespace {

struct PolyTraits : public OpenMesh::DefaultTraits {
  using Point = OpenMesh::Vec3d;
  VertexAttributes(OpenMesh::Attributes::Status);
  EdgeAttributes(OpenMesh::Attributes::Status);
  FaceAttributes(OpenMesh::Attributes::Status);
};
// Read into polygons first: the file's own face count can then be checked before triangulation.
using PolyMesh = OpenMesh::PolyMesh_ArrayKernelT<PolyTraits>;

std::string lower(std::string_view s) {
  std::string out(s);
  for (auto& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// OpenMesh reports what it skipped only on its error stream omerr(), which writes to std::cerr.
// During a read, std::cerr's buffer is swapped for a string so the complaints become our one
// clear line instead of noise. (omerr's own connect/disconnect leaks a target per call.)
class OmerrCapture {
 public:
  OmerrCapture() {
    omerr().flush();
    previous_ = std::cerr.rdbuf(captured_.rdbuf());
  }
  ~OmerrCapture() {
    omerr().flush();
    std::cerr.rdbuf(previous_);
  }
  OmerrCapture(const OmerrCapture&) = delete;
  OmerrCapture& operator=(const OmerrCapture&) = delete;

  std::size_t count(std::string_view needle) {
    omerr().flush();
    const std::string text = captured_.str();
    std::size_t n = 0;
    for (auto pos = text.find(needle); pos != std::string::npos; pos = text.find(needle, pos + needle.size())) ++n;
    return n;
  }

 private:
  std::ostringstream captured_;
  std::streambuf* previous_ = nullptr;
};

// What the file says it holds, where its format declares it.
struct Declared {
  std::optional<std::size_t> vertices;
  std::optional<std::size_t> faces;
};

// Streams turn a failed allocation into a quiet end of input, which the checks below would
// report as a truncated file: the text is read in one piece, and split into lines by Lines,
// so that running out of memory throws std::bad_alloc instead.
bool read_file(const std::string& path, std::string* text) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return false;
  const std::streamoff size = in.tellg();
  if (size < 0) return false;
  text->resize(static_cast<std::size_t>(size));
  in.seekg(0);
  return static_cast<bool>(in.read(text->data(), size));
}

// The lines of a text, one at a time, as views into it (std::getline's splitting).
class Lines {
 public:
  explicit Lines(std::string_view text) : rest_(text) {}
  bool next(std::string_view* line) {
    if (rest_.empty()) return false;
    const std::size_t end = rest_.find('\n');
    *line = rest_.substr(0, end);
    rest_ = end == std::string_view::npos ? std::string_view{} : rest_.substr(end + 1);
    return true;
  }

 private:
  std::string_view rest_;
};

// Splits a line into whitespace-separated tokens, stopping at a '#' comment.
std::vector<std::string_view> tokens(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    if (i >= line.size() || line[i] == '#') break;
    std::size_t j = i;
    while (j < line.size() && !std::isspace(static_cast<unsigned char>(line[j])) && line[j] != '#') ++j;
    out.push_back(line.substr(i, j - i));
    i = j;
  }
  return out;
}

bool parse_double(std::string_view token, double* value) {
  std::string s(token);
  char* end = nullptr;
  *value = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && !s.empty();
}

bool parse_long(std::string_view token, long long* value) {
  std::string s(token);
  char* end = nullptr;
  *value = std::strtoll(s.c_str(), &end, 10);
  return end == s.c_str() + s.size() && !s.empty();
}

// OpenMesh's ascii OFF reader accepts truncated files and stale values silently, fails on
// comments (CGAL's OFF writer puts them before the header and between the blocks), and reads
// a face's colour after its indices only under a COFF header (quint_tris.off has them under
// OFF: it read 1 of its 20 faces). So the text variants are read here, one element per line as
// every OFF writer does, into `poly` through OpenMesh's own importer (which separates and marks
// non-manifold faces as its file reader does). Values after a vertex's three coordinates
// (colour, normal, texture coordinates) and after a face's indices (colour) are skipped.
// *parsed stays false for the variants left to OpenMesh (binary, 4OFF, nOFF).
std::string read_text_off(const std::string& text, Declared* declared, PolyMesh* poly, bool* parsed) {
  *parsed = false;
  Lines in(text);
  std::string_view line;
  std::size_t line_no = 0;
  auto next_line = [&](std::vector<std::string_view>* toks) {
    while (in.next(&line)) {
      ++line_no;
      *toks = tokens(line);
      if (!toks->empty()) return true;
    }
    return false;
  };
  std::vector<std::string_view> toks;
  if (!next_line(&toks)) return "empty file";
  const std::string magic = lower(toks[0]);
  if (magic.size() < 3 || magic.substr(magic.size() - 3) != "off") return "not an OFF file (no OFF header)";
  if (magic != "off" && magic != "coff" && magic != "noff" && magic != "cnoff" && magic != "stoff") return {};
  if (toks.size() > 1 && lower(toks[1]) == "binary") return {};
  std::vector<std::string_view> counts(toks.begin() + 1, toks.end());
  if (counts.empty()) {
    if (!next_line(&toks)) return "file ends before the vertex and face counts";
    counts = toks;
  }
  long long nv = 0, nf = 0;
  if (counts.size() < 2 || !parse_long(counts[0], &nv) || !parse_long(counts[1], &nf) || nv < 0 || nf < 0)
    return "line " + std::to_string(line_no) + ": bad vertex/face counts";
  declared->vertices = static_cast<std::size_t>(nv);
  declared->faces = static_cast<std::size_t>(nf);
  OpenMesh::IO::ImporterT<PolyMesh> importer(*poly);
  for (long long v = 0; v < nv; ++v) {
    if (!next_line(&toks))
      return "file ends after " + std::to_string(v) + " of " + std::to_string(nv) + " vertices (truncated)";
    OpenMesh::Vec3d c;
    if (toks.size() < 3 || !parse_double(toks[0], &c[0]) || !parse_double(toks[1], &c[1]) ||
        !parse_double(toks[2], &c[2]))
      return "line " + std::to_string(line_no) + ": vertex " + std::to_string(v) + " is not three numbers";
    if (!std::isfinite(c[0]) || !std::isfinite(c[1]) || !std::isfinite(c[2]))
      return "line " + std::to_string(line_no) + ": vertex " + std::to_string(v) + " has a non-finite coordinate";
    importer.add_vertex(c);
  }
  OpenMesh::IO::BaseImporter::VHandles corners;
  for (long long f = 0; f < nf; ++f) {
    if (!next_line(&toks))
      return "file ends after " + std::to_string(f) + " of " + std::to_string(nf) + " faces (truncated)";
    long long k = 0;
    if (!parse_long(toks[0], &k) || k < 3)
      return "line " + std::to_string(line_no) + ": face " + std::to_string(f) + " has no vertex count >= 3";
    if (static_cast<long long>(toks.size()) < k + 1)
      return "line " + std::to_string(line_no) + ": face " + std::to_string(f) + " lists fewer than " +
             std::to_string(k) + " vertices (truncated)";
    corners.clear();
    for (long long i = 1; i <= k; ++i) {
      long long idx = 0;
      if (!parse_long(toks[static_cast<std::size_t>(i)], &idx))
        return "line " + std::to_string(line_no) + ": face " + std::to_string(f) + " has a non-integer index";
      if (idx < 0 || idx >= nv)
        return "line " + std::to_string(line_no) + ": face " + std::to_string(f) + " references vertex " +
               std::to_string(idx) + " but the file has " + std::to_string(nv) + " vertices";
      corners.push_back(PolyMesh::VertexHandle(static_cast<int>(idx)));
    }
    importer.add_face(corners);
  }
  *parsed = true;
  return {};
}

// PLY declares its element counts in the header.
Declared ply_declared(const std::string& text) {
  Declared d;
  Lines in(text);
  std::string_view line;
  while (in.next(&line)) {
    const auto toks = tokens(line);
    if (toks.empty()) continue;
    if (toks[0] == "end_header") break;
    long long n = 0;
    if (toks.size() >= 3 && toks[0] == "element" && parse_long(toks[2], &n) && n >= 0) {
      if (toks[1] == "vertex") d.vertices = static_cast<std::size_t>(n);
      if (toks[1] == "face") d.faces = static_cast<std::size_t>(n);
    }
  }
  return d;
}

// OBJ has no header: count its "v" and "f" records.
Declared obj_declared(const std::string& text) {
  Declared d{0, 0};
  Lines in(text);
  std::string_view line;
  while (in.next(&line)) {
    const auto toks = tokens(line);
    if (toks.empty()) continue;
    if (toks[0] == "v") ++*d.vertices;
    if (toks[0] == "f") ++*d.faces;
  }
  return d;
}

bool zero_area(const Point& a, const Point& b, const Point& c) {
  const double longest = std::max({(b - a).sqrnorm(), (c - b).sqrnorm(), (a - c).sqrnorm()});
  const double twice_area = OpenMesh::cross(b - a, c - a).norm();
  // Relative to the longest edge: a needle whose height is 1e-12 of its length is no triangle.
  return !(longest > 0) || twice_area <= 1e-12 * longest;
}

// "1 face", "2 faces", "2 vertices".
std::string plural(std::size_t n, const std::string& what) {
  if (n == 1) return "1 " + what;
  return std::to_string(n) + " " + (what == "vertex" ? std::string("vertices") : what + "s");
}

// The verb after plural(n, ...): "1 face is", "2 faces are".
const char* is_are(std::size_t n) { return n == 1 ? " is" : " are"; }

}  // namespace

std::optional<MeshFormat> parse_mesh_format(std::string_view name) {
  std::string s = lower(name);
  if (!s.empty() && s[0] == '.') s.erase(0, 1);
  if (s == "ply") return MeshFormat::ply;
  if (s == "obj") return MeshFormat::obj;
  if (s == "off") return MeshFormat::off;
  if (s == "stl") return MeshFormat::stl;
  return std::nullopt;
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

MeshLoad read_mesh(const std::string& path) {
  MeshLoad load;
  const auto fail = [&](const std::string& why) {
    load.error = path + ": " + why;
    load.mesh = Mesh();
    return std::move(load);
  };
  const auto format = parse_mesh_format(std::filesystem::path(path).extension().string());
  if (!format) return fail("unknown mesh format (expected .off, .obj, .ply or .stl)");
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return fail("no such file");
  std::string text;
  if (!read_file(path, &text)) return fail("cannot open file");
  if (text.empty()) return fail("empty file");

  Declared declared;
  PolyMesh poly;
  std::size_t invalid_index = 0, repeated_index = 0;
  {
    OmerrCapture capture;  // OpenMesh's importer complains here of the faces it skips or separates
    bool parsed = false;
    if (*format == MeshFormat::off) {
      if (auto why = read_text_off(text, &declared, &poly, &parsed); !why.empty()) return fail(why);
    } else if (*format == MeshFormat::ply) {
      declared = ply_declared(text);
    } else if (*format == MeshFormat::obj) {
      declared = obj_declared(text);
    }
    text.clear();
    text.shrink_to_fit();
    OpenMesh::IO::Options options;
    if (!parsed && !OpenMesh::IO::read_mesh(poly, path, options))
      return fail("not a readable " + lower(extension(*format)) + " file");
    invalid_index = capture.count("invalid vertex index");
    repeated_index = capture.count("equal vertices");
  }
  if (invalid_index > 0)
    return fail(plural(invalid_index, "face") + (invalid_index == 1 ? " references" : " reference") +
                " vertex indices out of range");
  std::size_t non_manifold = 0;
  for (auto f : poly.faces())
    if (poly.status(f).fixed_nonmanifold()) ++non_manifold;
  if (non_manifold > 0)
    return fail(plural(non_manifold, "face") + is_are(non_manifold) +
                " non-manifold (an edge with more than two faces, or inconsistent orientation); the reader had to "
                "drop them");
  if (declared.vertices && poly.n_vertices() < *declared.vertices)
    return fail("declares " + plural(*declared.vertices, "vertex") + " but only " +
                std::to_string(poly.n_vertices()) + " could be read (truncated?)");
  if (declared.faces && poly.n_faces() + repeated_index < *declared.faces)
    return fail("declares " + plural(*declared.faces, "face") + " but only " + std::to_string(poly.n_faces()) +
                " could be read (truncated?)");
  for (auto v : poly.vertices()) {
    const auto& p = poly.point(v);
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
      return fail("vertex " + std::to_string(v.idx()) + " has a non-finite coordinate");
  }
  if (poly.n_faces() == 0) return fail("no faces (not a surface mesh)");

  // Fan-triangulate, dropping zero-area triangles; then keep only the vertices still in use.
  std::vector<std::array<int, 3>> triangles;
  triangles.reserve(poly.n_faces() * 2);
  load.dropped_degenerate = repeated_index;
  for (auto f : poly.faces()) {
    std::vector<int> ring;
    for (auto v : poly.fv_range(f)) ring.push_back(v.idx());
    for (std::size_t i = 1; i + 1 < ring.size(); ++i) {
      const std::array<int, 3> t{ring[0], ring[i], ring[i + 1]};
      if (zero_area(poly.point(PolyMesh::VertexHandle(t[0])), poly.point(PolyMesh::VertexHandle(t[1])),
                    poly.point(PolyMesh::VertexHandle(t[2])))) {
        ++load.dropped_degenerate;
        continue;
      }
      triangles.push_back(t);
    }
  }
  std::vector<int> new_index(poly.n_vertices(), -1);
  for (const auto& t : triangles)
    for (int v : t) new_index[static_cast<std::size_t>(v)] = 0;
  std::vector<Mesh::VertexHandle> handles(poly.n_vertices());
  load.mesh.reserve(poly.n_vertices(), poly.n_edges(), triangles.size());
  for (auto v : poly.vertices()) {
    if (new_index[static_cast<std::size_t>(v.idx())] < 0) {
      ++load.dropped_isolated;
      continue;
    }
    handles[static_cast<std::size_t>(v.idx())] = load.mesh.add_vertex(poly.point(v));
  }
  std::size_t rejected = 0;
  {
    OmerrCapture capture;  // add_face complains on omerr for each rejected face
    for (const auto& t : triangles)
      if (!load.mesh.add_face(handles[static_cast<std::size_t>(t[0])], handles[static_cast<std::size_t>(t[1])],
                              handles[static_cast<std::size_t>(t[2])]).is_valid())
        ++rejected;
  }
  if (rejected > 0)
    return fail(plural(rejected, "triangle") + is_are(rejected) +
                " non-manifold after triangulation; the reader had to drop them");
  if (load.mesh.n_faces() == 0) return fail("no triangle with non-zero area");
  load.mesh.update_face_normals();
  return load;
}

bool write_mesh(const Mesh& mesh, const std::string& path, MeshFormat format, std::string* error) {
  OpenMesh::IO::Options options;
  if (format == MeshFormat::ply || format == MeshFormat::stl) options += OpenMesh::IO::Options::Binary;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) {
    if (error) *error = path + ": cannot open for writing";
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
  {
    OmerrCapture capture;
    // Ascii precision 10: dequantized 24-bit positions keep their value.
    ok = OpenMesh::IO::write_mesh(compact ? *compact : mesh, out, std::string(".") + extension(format), options, 10);
  }
  out.flush();
  if (!ok || !out) {
    if (error) *error = path + ": writing the " + extension(format) + " file failed";
    return false;
  }
  return true;
}

}  // namespace meshcast::geometry
