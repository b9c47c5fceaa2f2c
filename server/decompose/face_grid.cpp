#include "server/decompose/face_grid.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace meshcast::server {

using geometry::Mesh;
using geometry::Point;

namespace {
constexpr std::uint64_t kEmpty = std::numeric_limits<std::uint64_t>::max();
constexpr int kMaxCell = (1 << 20) - 1;

std::uint64_t mix(std::uint64_t x) {  // splitmix64 finaliser
  x ^= x >> 30;
  x *= 0xbf58476d1ce4e5b9ULL;
  x ^= x >> 27;
  x *= 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}
}  // namespace

void FaceGrid::build(const Mesh& mesh, double cell) {
  cell_ = cell > 0 ? cell : 1.0;
  Point lo(std::numeric_limits<double>::max()), hi(std::numeric_limits<double>::lowest());
  for (auto v : mesh.vertices()) {
    if (mesh.status(v).deleted()) continue;
    lo.minimize(mesh.point(v));
    hi.maximize(mesh.point(v));
  }
  origin_ = lo;
  keys_.assign(1024, kEmpty);
  slots_.assign(keys_.size(), 0);
  buckets_.clear();
  bucket_cells_.clear();
  ranges_.assign(mesh.n_faces(), Range{});
  boxes_.assign(mesh.n_faces(), {});
  stamp_.assign(mesh.n_faces(), 0);
  query_ = 0;
  listed_ = 0;
  for (auto f : mesh.faces())
    if (!mesh.status(f).deleted()) insert(mesh, f);
}

FaceGrid::Cell FaceGrid::cell_of(const Point& p) const {
  Cell c;
  for (int a = 0; a < 3; ++a) {
    const double t = std::floor((p[a] - origin_[a]) / cell_);
    c[a] = static_cast<int>(std::clamp(t, 0.0, double(kMaxCell)));
  }
  return c;
}

std::uint64_t FaceGrid::key(const Cell& c) {
  return (std::uint64_t(c[0]) << 42) | (std::uint64_t(c[1]) << 21) | std::uint64_t(c[2]);
}

void FaceGrid::grow() {
  std::vector<std::uint64_t> keys(keys_.size() * 2, kEmpty);
  std::vector<std::uint32_t> slots(keys.size(), 0);
  const std::size_t mask = keys.size() - 1;
  for (std::size_t i = 0; i < keys_.size(); ++i) {
    if (keys_[i] == kEmpty) continue;
    std::size_t s = mix(keys_[i]) & mask;
    while (keys[s] != kEmpty) s = (s + 1) & mask;
    keys[s] = keys_[i];
    slots[s] = slots_[i];
  }
  keys_.swap(keys);
  slots_.swap(slots);
}

std::int64_t FaceGrid::bucket(const Cell& c, bool create) {
  const std::uint64_t k = key(c);
  const std::size_t mask = keys_.size() - 1;
  std::size_t s = mix(k) & mask;
  while (keys_[s] != kEmpty) {
    if (keys_[s] == k) return slots_[s];
    s = (s + 1) & mask;
  }
  if (!create) return -1;
  keys_[s] = k;
  slots_[s] = static_cast<std::uint32_t>(buckets_.size());
  buckets_.emplace_back();
  bucket_cells_.push_back(c);
  if (buckets_.size() * 2 > keys_.size()) grow();
  return static_cast<std::int64_t>(buckets_.size() - 1);
}

void FaceGrid::insert(const Mesh& mesh, Mesh::FaceHandle f) {
  remove(f);
  auto h = mesh.halfedge_handle(f);
  const Point& a = mesh.point(mesh.to_vertex_handle(h));
  h = mesh.next_halfedge_handle(h);
  const Point& b = mesh.point(mesh.to_vertex_handle(h));
  h = mesh.next_halfedge_handle(h);
  const Point& c = mesh.point(mesh.to_vertex_handle(h));
  Point lo = a, hi = a;
  lo.minimize(b);
  lo.minimize(c);
  hi.maximize(b);
  hi.maximize(c);
  auto& box = boxes_[static_cast<std::size_t>(f.idx())];
  for (int a = 0; a < 3; ++a) {
    box[a] = std::nextafter(static_cast<float>(lo[a]), -std::numeric_limits<float>::infinity());
    box[3 + a] = std::nextafter(static_cast<float>(hi[a]), std::numeric_limits<float>::infinity());
  }
  Range& r = ranges_[static_cast<std::size_t>(f.idx())];
  r.lo = cell_of(lo);
  r.hi = cell_of(hi);
  r.listed = true;
  ++listed_;
  for (int x = r.lo[0]; x <= r.hi[0]; ++x)
    for (int y = r.lo[1]; y <= r.hi[1]; ++y)
      for (int z = r.lo[2]; z <= r.hi[2]; ++z)
        buckets_[static_cast<std::size_t>(bucket({x, y, z}, true))].push_back(static_cast<std::uint32_t>(f.idx()));
}

void FaceGrid::remove(Mesh::FaceHandle f) {
  Range& r = ranges_[static_cast<std::size_t>(f.idx())];
  if (!r.listed) return;
  r.listed = false;
  --listed_;
  const auto id = static_cast<std::uint32_t>(f.idx());
  for (int x = r.lo[0]; x <= r.hi[0]; ++x)
    for (int y = r.lo[1]; y <= r.hi[1]; ++y)
      for (int z = r.lo[2]; z <= r.hi[2]; ++z) {
        const auto i = bucket({x, y, z}, false);
        if (i < 0) continue;
        auto& list = buckets_[static_cast<std::size_t>(i)];
        const auto it = std::find(list.begin(), list.end(), id);
        if (it != list.end()) {
          *it = list.back();
          list.pop_back();
        }
      }
}

}  // namespace meshcast::server
