#include "client/fold_repair.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <utility>

#include "common/voxel_grid.hpp"

namespace meshcast::client {

using geometry::Mesh;
using geometry::Point;
using FaceHandle = Mesh::FaceHandle;
using HalfedgeHandle = Mesh::HalfedgeHandle;
using VertexHandle = Mesh::VertexHandle;

namespace {

// What makes a patch a fold worth replacing, from rebuilds of bunny00 in random order (8
// shuffles) and of camel, cow, dino, triceratops and homer in stream and random order. With
// any patch whose sharpest crease got milder, bunny00 came out clean but camel's RMS rose 42%
// in stream order; with only upside-down faces (cos 0) one bunny00 shuffle kept a fin (2.5x). A face standing more than
// 75° off the plane, and creases that sum at least 45° less after, keep every bunny00 shuffle clean and improve or keep
// the rest (camel 0.0277% -> 0.0259%, dino 0.0401% -> 0.0276%; cow in random order 4% worse).
constexpr double kSteepCos = 0.2588;  // cos 75°
constexpr double kMinGainDeg = 45;

// A disk of faces: its boundary as a loop of inner halfedges, and the vertices inside it.
struct Patch {
  std::vector<FaceHandle> faces;  // sorted
  std::vector<HalfedgeHandle> loop;
  std::vector<VertexHandle> interior;
  bool contains(FaceHandle f) const { return std::binary_search(faces.begin(), faces.end(), f); }
};

std::vector<FaceHandle> faces_around(const Mesh& mesh, const std::vector<VertexHandle>& seeds) {
  std::vector<FaceHandle> faces;
  for (auto v : seeds)
    for (auto f : mesh.vf_range(v)) faces.push_back(f);
  std::sort(faces.begin(), faces.end());
  faces.erase(std::unique(faces.begin(), faces.end()), faces.end());
  return faces;
}

// nullopt unless the faces form a disk (one simple boundary loop, Euler characteristic 1)
// away from the mesh's boundary, with no feature edge inside.
std::optional<Patch> make_patch(const Mesh& mesh, std::vector<FaceHandle> faces) {
  Patch patch;
  patch.faces = std::move(faces);
  std::map<VertexHandle, HalfedgeHandle> leaving;  // boundary halfedge by its start
  std::vector<VertexHandle> vertices;
  std::size_t boundary = 0;
  for (auto f : patch.faces)
    for (auto h : mesh.fh_range(f)) {
      vertices.push_back(mesh.to_vertex_handle(h));
      const auto across = mesh.opposite_face_handle(h);
      if (!across.is_valid()) return std::nullopt;
      if (patch.contains(across)) {
        if (mesh.status(mesh.edge_handle(h)).feature()) return std::nullopt;
        continue;
      }
      ++boundary;
      if (!leaving.emplace(mesh.from_vertex_handle(h), h).second) return std::nullopt;  // pinched
    }
  if (leaving.empty()) return std::nullopt;
  std::sort(vertices.begin(), vertices.end());
  vertices.erase(std::unique(vertices.begin(), vertices.end()), vertices.end());
  const std::size_t edges = (3 * patch.faces.size() + boundary) / 2;
  if (vertices.size() + patch.faces.size() != edges + 1) return std::nullopt;
  auto h = leaving.begin()->second;
  do {
    patch.loop.push_back(h);
    const auto next = leaving.find(mesh.to_vertex_handle(h));
    if (next == leaving.end() || patch.loop.size() > boundary) return std::nullopt;
    h = next->second;
  } while (h != patch.loop.front());
  if (patch.loop.size() != boundary) return std::nullopt;  // more than one loop
  for (auto v : vertices)
    if (!leaving.count(v)) patch.interior.push_back(v);
  return patch;
}

struct P2 {
  double x, y;
};

double orient(const P2& a, const P2& b, const P2& c) { return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x); }

// Whether d lies inside the circle through a, b, c (counter-clockwise).
double incircle(const P2& a, const P2& b, const P2& c, const P2& d) {
  const double ax = a.x - d.x, ay = a.y - d.y, bx = b.x - d.x, by = b.y - d.y, cx = c.x - d.x, cy = c.y - d.y;
  return (ax * ax + ay * ay) * (bx * cy - cx * by) - (bx * bx + by * by) * (ax * cy - cx * ay) +
         (cx * cx + cy * cy) * (ax * by - bx * ay);
}

bool segments_meet(const P2& a, const P2& b, const P2& c, const P2& d) {
  const double d1 = orient(a, b, c), d2 = orient(a, b, d), d3 = orient(c, d, a), d4 = orient(c, d, b);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) return true;
  auto on = [](const P2& p, const P2& q, const P2& r) {  // r on segment pq, given collinear
    return std::min(p.x, q.x) <= r.x && r.x <= std::max(p.x, q.x) && std::min(p.y, q.y) <= r.y &&
           r.y <= std::max(p.y, q.y);
  };
  return (d1 == 0 && on(a, b, c)) || (d2 == 0 && on(a, b, d)) || (d3 == 0 && on(c, d, a)) || (d4 == 0 && on(c, d, b));
}

using Triangle = std::array<int, 3>;

// Ear clipping of the counter-clockwise polygon 0..m-1; empty if it finds no ear.
std::vector<Triangle> clip_ears(const std::vector<P2>& p, int m) {
  std::vector<int> left(m);
  for (int i = 0; i < m; ++i) left[i] = i;
  std::vector<Triangle> out;
  while (left.size() > 3) {
    bool clipped = false;
    for (std::size_t i = 0; i < left.size() && !clipped; ++i) {
      const int a = left[(i + left.size() - 1) % left.size()], b = left[i], c = left[(i + 1) % left.size()];
      if (!(orient(p[a], p[b], p[c]) > 0)) continue;
      bool empty = true;
      for (int k : left)
        if (k != a && k != b && k != c && orient(p[a], p[b], p[k]) >= 0 && orient(p[b], p[c], p[k]) >= 0 &&
            orient(p[c], p[a], p[k]) >= 0)
          empty = false;
      if (!empty) continue;
      out.push_back({a, b, c});
      left.erase(left.begin() + static_cast<long>(i));
      clipped = true;
    }
    if (!clipped) return {};
  }
  if (!(orient(p[left[0]], p[left[1]], p[left[2]]) > 0)) return {};
  out.push_back({left[0], left[1], left[2]});
  return out;
}

// The triangle other than `t` with the side b → a, or -1.
int across(const std::vector<Triangle>& tris, int t, int a, int b) {
  for (int s = 0; s < static_cast<int>(tris.size()); ++s) {
    if (s == t) continue;
    for (int k = 0; k < 3; ++k)
      if (tris[s][k] == b && tris[s][(k + 1) % 3] == a) return s;
  }
  return -1;
}

// Adds point q (index qi) to the triangulation: 1-to-3, or 2-to-4 on an inner side.
bool add_point(const std::vector<P2>& p, std::vector<Triangle>& tris, int qi) {
  const P2& q = p[qi];
  for (int t = 0; t < static_cast<int>(tris.size()); ++t) {
    const auto [a, b, c] = tris[t];
    const double o[3] = {orient(p[a], p[b], q), orient(p[b], p[c], q), orient(p[c], p[a], q)};
    if (o[0] < 0 || o[1] < 0 || o[2] < 0) continue;
    const int zeros = (o[0] == 0) + (o[1] == 0) + (o[2] == 0);
    if (zeros == 0) {
      tris[t] = {a, b, qi};
      tris.push_back({b, c, qi});
      tris.push_back({c, a, qi});
      return true;
    }
    if (zeros > 1) return false;  // on a vertex
    const int k = o[0] == 0 ? 0 : o[1] == 0 ? 1 : 2;
    const int u = tris[t][k], v = tris[t][(k + 1) % 3], w = tris[t][(k + 2) % 3];
    const int s = across(tris, t, u, v);
    if (s < 0) return false;  // on the patch's boundary
    int x = -1;
    for (int j = 0; j < 3; ++j)
      if (tris[s][j] != u && tris[s][j] != v) x = tris[s][j];
    tris[t] = {u, qi, w};
    tris.push_back({qi, v, w});
    tris[s] = {v, qi, x};
    tris.push_back({qi, u, x});
    return true;
  }
  return false;
}

// Lawson flips to the Delaunay triangulation constrained by the polygon's sides.
void make_delaunay(const std::vector<P2>& p, std::vector<Triangle>& tris, double scale4) {
  const std::size_t cap = 20 * tris.size() + 100;
  std::size_t flips = 0;
  for (bool changed = true; changed && flips < cap;) {
    changed = false;
    for (int t = 0; t < static_cast<int>(tris.size()) && flips < cap; ++t)
      for (int k = 0; k < 3; ++k) {
        const int a = tris[t][k], b = tris[t][(k + 1) % 3], c = tris[t][(k + 2) % 3];
        const int s = across(tris, t, a, b);
        if (s < 0) continue;
        int d = -1;
        for (int j = 0; j < 3; ++j)
          if (tris[s][j] != a && tris[s][j] != b) d = tris[s][j];
        if (!(incircle(p[a], p[b], p[c], p[d]) > 1e-12 * scale4)) continue;
        if (!(orient(p[a], p[d], p[c]) > 0) || !(orient(p[d], p[b], p[c]) > 0)) continue;
        tris[t] = {a, d, c};
        tris[s] = {d, b, c};
        ++flips;
        changed = true;
        break;
      }
  }
}

Point cross_of(const Mesh& mesh, VertexHandle a, VertexHandle b, VertexHandle c) {
  return (mesh.point(b) - mesh.point(a)) % (mesh.point(c) - mesh.point(a));
}

Point unit(const Point& v) {
  const double n = v.norm();
  return n > 0 ? v / n : Point(0, 0, 0);
}

Point face_normal(const Mesh& mesh, FaceHandle f) {
  const auto v = geometry::face_corners(mesh, f);
  return unit(cross_of(mesh, v[0], v[1], v[2]));
}

// How sharply neighbouring faces meet: the smallest cosine, and the sum of the angles.
struct Creases {
  double sharpest_cos = 1, total_deg = 0;
  void add(double cos) {
    sharpest_cos = std::min(sharpest_cos, cos);
    total_deg += std::acos(std::clamp(cos, -1.0, 1.0)) * (180 / M_PI);
  }
};

// Over the patch's inner edges and its boundary (against the faces outside).
Creases creases_now(const Mesh& mesh, const Patch& patch) {
  Creases c;
  for (auto f : patch.faces)
    for (auto h : mesh.fh_range(f)) {
      const auto g = mesh.opposite_face_handle(h);
      if (patch.contains(g) && h.idx() > mesh.opposite_halfedge_handle(h).idx()) continue;
      c.add(face_normal(mesh, f) | face_normal(mesh, g));
    }
  return c;
}

std::optional<PatchRetriangulation> triangulate(const Mesh& mesh, const Patch& patch) {
  const int m = static_cast<int>(patch.loop.size());
  std::vector<VertexHandle> ids;
  for (auto h : patch.loop) ids.push_back(mesh.from_vertex_handle(h));
  ids.insert(ids.end(), patch.interior.begin(), patch.interior.end());

  // The plane: through the loop's centroid, normal to its vector area (which faces the way
  // the patch does, so the loop runs counter-clockwise on it).
  Point centre(0, 0, 0), area(0, 0, 0);
  for (int i = 0; i < m; ++i) centre += mesh.point(ids[i]);
  centre /= m;
  for (int i = 0; i < m; ++i) area += (mesh.point(ids[i]) - centre) % (mesh.point(ids[(i + 1) % m]) - centre);
  const Point n = unit(area);
  if (n.sqrnorm() == 0) return std::nullopt;
  const Point u = unit(std::abs(n[0]) < 0.9 ? Point(1, 0, 0) % n : Point(0, 1, 0) % n), v = n % u;
  std::vector<P2> p;
  double extent = 0;
  for (auto id : ids) {
    const Point d = mesh.point(id) - centre;
    p.push_back({d | u, d | v});
    extent = std::max({extent, std::abs(p.back().x), std::abs(p.back().y)});
  }
  // Only a fold or a fin: some face of the patch must stand steeply on the plane. A ridge
  // seen from its plane has every face tilted less, and the flips or the features handle it.
  if (std::none_of(patch.faces.begin(), patch.faces.end(),
                   [&](FaceHandle f) { return (face_normal(mesh, f) | n) < kSteepCos; }))
    return std::nullopt;
  for (int i = 0; i < m; ++i) {  // a spike: the loop turns straight back
    const P2 &a = p[(i + m - 1) % m], &b = p[i], &c = p[(i + 1) % m];
    if (orient(a, b, c) == 0 && (a.x - b.x) * (c.x - b.x) + (a.y - b.y) * (c.y - b.y) >= 0) return std::nullopt;
  }
  for (int i = 0; i < m; ++i)
    for (int j = i + 2; j < m; ++j)
      if ((j + 1) % m != i && segments_meet(p[i], p[(i + 1) % m], p[j], p[(j + 1) % m])) return std::nullopt;

  auto tris = clip_ears(p, m);
  if (tris.empty()) return std::nullopt;
  for (int i = m; i < static_cast<int>(ids.size()); ++i)
    if (!add_point(p, tris, i)) return std::nullopt;
  if (tris.size() != patch.faces.size()) return std::nullopt;
  make_delaunay(p, tris, extent * extent * extent * extent);

  // In 3D: every triangle faces along n with a real area, no new edge joins two boundary
  // vertices that an edge outside already joins, the sharpest crease gets milder and the
  // creases sum at least kMinGainDeg less.
  PatchRetriangulation plan;
  plan.faces = patch.faces;
  std::map<std::pair<int, int>, Point> normal_by_side;
  for (const auto& t : tris) {
    const auto a = ids[t[0]], b = ids[t[1]], c = ids[t[2]];
    const Point cross = cross_of(mesh, a, b, c);
    const double longest =
        std::max({(mesh.point(b) - mesh.point(a)).sqrnorm(), (mesh.point(c) - mesh.point(b)).sqrnorm(),
                  (mesh.point(a) - mesh.point(c)).sqrnorm()});
    if (!((cross | n) > 0) || !geometry::has_real_area(cross.norm(), longest)) return std::nullopt;
    plan.triangles.push_back({a, b, c});
    for (int k = 0; k < 3; ++k) normal_by_side[{t[k], t[(k + 1) % 3]}] = unit(cross);
  }
  // Each boundary side once, in its direction; each inner side both ways.
  if (normal_by_side.size() != 3 * tris.size()) return std::nullopt;
  for (int i = 0; i < m; ++i)
    if (!normal_by_side.count({i, (i + 1) % m}) || normal_by_side.count({(i + 1) % m, i})) return std::nullopt;
  Creases after;
  for (const auto& [side, normal] : normal_by_side) {
    const auto [i, j] = side;
    if (i < m && j == (i + 1) % m) {
      after.add(normal | face_normal(mesh, mesh.opposite_face_handle(patch.loop[i])));
      continue;
    }
    if (i < m && j < m) {
      const auto h = mesh.find_halfedge(ids[i], ids[j]);
      if (h.is_valid() && !(patch.contains(mesh.face_handle(h)) && patch.contains(mesh.opposite_face_handle(h))))
        return std::nullopt;
    }
    const auto back = normal_by_side.find({j, i});
    if (back == normal_by_side.end()) return std::nullopt;
    if (i < j) after.add(normal | back->second);
  }
  const Creases before = creases_now(mesh, patch);
  if (!(after.sharpest_cos > before.sharpest_cos + 1e-9) || !(after.total_deg < before.total_deg - kMinGainDeg))
    return std::nullopt;
  return plan;
}

}  // namespace

std::optional<PatchRetriangulation> plan_unfolding(const Mesh& mesh, Mesh::EdgeHandle fold, std::size_t max_faces) {
  const auto h = mesh.halfedge_handle(fold, 0);
  std::vector<VertexHandle> seeds = {mesh.from_vertex_handle(h), mesh.to_vertex_handle(h)};
  for (int ring = 0; ring < 2; ++ring) {
    auto faces = faces_around(mesh, seeds);
    if (faces.size() > max_faces) break;
    if (auto patch = make_patch(mesh, faces))
      if (auto plan = triangulate(mesh, *patch)) return plan;
    seeds.clear();
    for (auto f : faces)
      for (auto v : mesh.fv_range(f)) seeds.push_back(v);
    std::sort(seeds.begin(), seeds.end());
    seeds.erase(std::unique(seeds.begin(), seeds.end()), seeds.end());
  }
  return std::nullopt;
}

void rewire(Mesh& mesh, const PatchRetriangulation& plan) {
  auto sorted = plan.faces;
  std::sort(sorted.begin(), sorted.end());
  const auto patch = make_patch(mesh, sorted);
  if (!patch || plan.triangles.size() != plan.faces.size()) throw std::logic_error("rewire: not a planned patch");
  // Halfedges by their ends: the loop's, then each new inner one as it is assigned.
  std::map<std::pair<VertexHandle, VertexHandle>, HalfedgeHandle> side;
  for (auto h : patch->loop) side[{mesh.from_vertex_handle(h), mesh.to_vertex_handle(h)}] = h;
  std::vector<Mesh::EdgeHandle> pool;  // the inner edges, to be reused: each once, by its halfedge 0
  for (auto f : patch->faces)
    for (auto h : mesh.fh_range(f))
      if (h == mesh.halfedge_handle(mesh.edge_handle(h), 0) &&
          !side.count({mesh.from_vertex_handle(h), mesh.to_vertex_handle(h)}))
        pool.push_back(mesh.edge_handle(h));
  std::size_t used = 0;
  for (std::size_t i = 0; i < plan.faces.size(); ++i) {
    const auto f = plan.faces[i];
    const auto& t = plan.triangles[i];
    HalfedgeHandle hs[3];
    for (int k = 0; k < 3; ++k) {
      const auto x = t[k], y = t[(k + 1) % 3];
      if (auto it = side.find({x, y}); it != side.end()) {
        hs[k] = it->second;
        continue;
      }
      if (used == pool.size()) throw std::logic_error("rewire: more inner edges than the patch has");
      const auto e = pool[used++];
      const auto h0 = mesh.halfedge_handle(e, 0), h1 = mesh.halfedge_handle(e, 1);
      mesh.set_vertex_handle(h0, y);
      mesh.set_vertex_handle(h1, x);
      side[{x, y}] = h0;
      side[{y, x}] = h1;
      hs[k] = h0;
    }
    for (int k = 0; k < 3; ++k) {
      mesh.set_face_handle(hs[k], f);
      mesh.set_next_halfedge_handle(hs[k], hs[(k + 1) % 3]);
    }
    mesh.set_halfedge_handle(f, hs[0]);
  }
  if (used != pool.size()) throw std::logic_error("rewire: fewer inner edges than the patch has");
  // A vertex inside leaves by a new inner halfedge. One on the loop keeps its own unless that
  // was an inner one (a vertex on the mesh's boundary must keep its boundary halfedge).
  for (const auto& [ends, h] : side)
    if (std::binary_search(patch->interior.begin(), patch->interior.end(), ends.first))
      mesh.set_halfedge_handle(ends.first, h);
  for (auto h : patch->loop) {
    const auto v = mesh.from_vertex_handle(h);
    if (std::find(pool.begin(), pool.end(), mesh.edge_handle(mesh.halfedge_handle(v))) != pool.end())
      mesh.set_halfedge_handle(v, h);
  }
}

}  // namespace meshcast::client
