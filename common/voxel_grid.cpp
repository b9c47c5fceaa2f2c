#include "common/voxel_grid.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/point_distance.hpp"
#include "common/triangle_box.hpp"

namespace meshcast::geometry {

namespace {

// Only voxels that list something take memory (VoxelGrid::slots_), so the ceilings are on the
// surface's voxels (A / h²: a base mesh's faces are listed in about that many) and, for the
// 64-bit voxel index, on the box's.
constexpr double kMaxSurfaceVoxels = 67108864.0;  // 2^26
constexpr double kMaxVoxels = 1099511627776.0;    // 2^40

bool finite_box(const proto::Box& box) {
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(box.min[a]) || !std::isfinite(box.max[a]) || box.max[a] < box.min[a]) return false;
  return true;
}

proto::Box sane_box(const proto::Box& box) {
  if (finite_box(box)) return box;
  proto::Box unit;
  unit.max = {1, 1, 1};
  return unit;
}

double voxel_count(const proto::Box& box, double h) {
  double n = 1;
  for (int a = 0; a < 3; ++a) n *= std::max(1.0, std::ceil((box.max[a] - box.min[a]) / h));
  return n;
}

double diagonal(const proto::Box& box) {
  double d2 = 0;
  for (int a = 0; a < 3; ++a) d2 += (box.max[a] - box.min[a]) * (box.max[a] - box.min[a]);
  return std::sqrt(d2);
}

// Grows h until the voxel count fits `cap`.
double cap_cell(const proto::Box& box, double h, double cap) {
  const double diag = diagonal(box);
  if (!(h > 0) || !std::isfinite(h)) h = diag > 0 ? diag : 1.0;
  if (diag > 0) h = std::max(h, diag * 1e-7);  // below this the float grid math loses meaning
  while (voxel_count(box, h) > cap) h *= 1.1;
  return h;
}

}  // namespace

std::array<Mesh::VertexHandle, 3> face_corners(const Mesh& mesh, Mesh::FaceHandle f) {
  // In a triangle to(next(next(h0))) = from(h0) = to(opposite(h0)); the opposite halfedge
  // sits beside h0 in the kernel's edge array, so the loads are one level less deep (the
  // nearest-face query does this for every candidate, mostly missing the cache).
  const auto h0 = mesh.halfedge_handle(f);
  return {mesh.to_vertex_handle(h0), mesh.to_vertex_handle(mesh.next_halfedge_handle(h0)),
          mesh.to_vertex_handle(mesh.opposite_halfedge_handle(h0))};
}

SurfaceSize surface_size(const Mesh& mesh) {
  SurfaceSize out;
  for (auto f : mesh.faces()) {
    const auto v = face_corners(mesh, f);
    const Point &a = mesh.point(v[0]), &b = mesh.point(v[1]), &c = mesh.point(v[2]);
    const double area = 0.5 * ((b - a) % (c - a)).norm();
    const double perimeter = (b - a).norm() + (c - b).norm() + (a - c).norm();
    if (!std::isfinite(area) || !std::isfinite(perimeter)) continue;
    out.area += area;
    out.perimeter += perimeter;
  }
  return out;
}

double VoxelGrid::cell_size_for(const proto::Box& raw_box, double surface_area, double perimeter,
                                std::size_t expected_faces) {
  const proto::Box box = sane_box(raw_box);
  const double faces = static_cast<double>(std::max<std::size_t>(expected_faces, 1));
  double h = std::sqrt(kFaceAreasPerVoxel * surface_area / faces);
  if (!(h > 0) || !std::isfinite(h)) {
    // No area to go by (empty or flat input): spread the box's volume instead.
    double volume = 1;
    for (int a = 0; a < 3; ++a) volume *= std::max(box.max[a] - box.min[a], diagonal(box) * 1e-3);
    h = std::cbrt(volume / faces);
  }
  if (surface_area > 0 && std::isfinite(surface_area)) h = std::max(h, std::sqrt(surface_area / kMaxSurfaceVoxels));
  if (perimeter > 0 && std::isfinite(perimeter)) h = std::max(h, perimeter / (kSideVoxelsPerFace * faces));
  return cap_cell(box, h, kMaxVoxels);
}

VoxelGrid::VoxelGrid(const proto::Box& box, double surface_area, double perimeter, std::size_t expected_faces) {
  init(sane_box(box), cell_size_for(box, surface_area, perimeter, expected_faces));
}

VoxelGrid::VoxelGrid(const proto::Box& box, double cell_size) {
  const proto::Box b = sane_box(box);
  init(b, cap_cell(b, cell_size, kMaxVoxels));
}

void VoxelGrid::init(const proto::Box& box, double cell_size) {
  box_ = box;
  cell_ = cell_size;
  inv_cell_ = 1.0 / cell_;
  // A small pad keeps points on the box faces strictly inside the outer voxels.
  const double pad = std::max(diagonal(box) * 1e-6, 1e-300);
  for (int a = 0; a < 3; ++a) {
    origin_[a] = box.min[a] - pad;
    const double extent = box.max[a] - box.min[a] + 2 * pad;
    dims_[a] = static_cast<int>(std::max(1.0, std::ceil(extent * inv_cell_)));
  }
  slots_.assign(16, Slot{});
  used_ = 0;
  blocks_.clear();
  free_ = kNone;
  entries_ = 0;
}

void VoxelGrid::reserve(std::size_t faces) {
  // About 1.5 voxels per face late in the stream, in blocks that are on average 3/4 full.
  blocks_.reserve(faces * 2 / kBlockItems + 16);
  // Room for faces / 6 voxels within the table's load (a guess from the rule; it grows past it).
  std::size_t slots = slots_.size();
  while (slots * 3 / 4 < faces / 6) slots *= 2;
  if (slots > slots_.size()) rehash(slots);
}

// Open addressing, linear probing, keys voxel + 1 (0 is an empty slot); a voxel stays a key
// once it has listed something (the surface keeps coming back to the same voxels).
std::size_t VoxelGrid::probe(std::uint64_t key) const {
  const std::uint64_t mask = slots_.size() - 1;
  std::uint64_t i = slot_of(key);
  while (slots_[i].key != key && slots_[i].key != 0) i = (i + 1) & mask;
  return i;
}

std::uint32_t VoxelGrid::head(std::size_t voxel) const { return slots_[probe(voxel + 1)].head; }

std::uint32_t& VoxelGrid::head_slot(std::size_t voxel) {
  if ((used_ + 1) * 4 > slots_.size() * 3) rehash(slots_.size() * 2);
  Slot& slot = slots_[probe(voxel + 1)];
  if (slot.key == 0) {
    ++used_;
    slot = {voxel + 1, kNone};
  }
  return slot.head;
}

void VoxelGrid::rehash(std::size_t slots) {
  std::vector<Slot> old(slots, Slot{});
  old.swap(slots_);
  for (const Slot& s : old)
    if (s.key != 0) slots_[probe(s.key)] = s;
}

std::array<int, 3> VoxelGrid::cell_of(const Point& p) const {
  std::array<int, 3> c;
  for (int a = 0; a < 3; ++a) {
    const double t = (p[a] - origin_[a]) * inv_cell_;
    // NaN fails the first test and lands on 0; huge values clamp.
    c[a] = t >= 0 ? (t < dims_[a] ? static_cast<int>(t) : dims_[a] - 1) : 0;
  }
  return c;
}

std::pair<std::array<int, 3>, std::array<int, 3>> VoxelGrid::cell_range(const Point& a, const Point& b,
                                                                        const Point& c) const {
  Point lo, hi;
  for (int i = 0; i < 3; ++i) {
    lo[i] = std::min({a[i], b[i], c[i]});
    hi[i] = std::max({a[i], b[i], c[i]});
  }
  return {cell_of(lo), cell_of(hi)};
}

template <typename Visit>
void VoxelGrid::for_each_voxel_of(const Point& a, const Point& b, const Point& c, Visit&& visit) const {
  const auto [l, h] = cell_range(a, b, c);
  if (l == h) {
    // The common case late in the stream: the whole triangle lies in one voxel.
    visit(index(l[0], l[1], l[2]));
    return;
  }
  if ((l[0] == h[0]) + (l[1] == h[1]) + (l[2] == h[2]) == 2) {
    // A column of voxels along one axis: the triangle is connected and spans the column's
    // length while staying inside its cross-section, so it meets every voxel of it (exactly,
    // no test needed). Most faces that straddle a voxel boundary cross just one.
    for (int z = l[2]; z <= h[2]; ++z)
      for (int y = l[1]; y <= h[1]; ++y)
        for (int x = l[0]; x <= h[0]; ++x) visit(index(x, y, z));
    return;
  }
  // A hair of slack makes the tests conservative; add and remove see the same answer.
  const double half_len = 0.5 * cell_ * (1 + 1e-9);
  if ((l[0] == h[0]) + (l[1] == h[1]) + (l[2] == h[2]) == 1) {
    // One layer of voxels along axis w: each voxel holds the triangle's whole w-extent, so the
    // triangle meets it exactly where its projection onto the other two axes (u, v) meets the
    // voxel's square. A 2D separating-axis test: the square's axes pass (the voxel is in the
    // cell range), which leaves the three edge normals of the projected triangle.
    const int w = l[0] == h[0] ? 0 : (l[1] == h[1] ? 1 : 2), u = (w + 1) % 3, v = (w + 2) % 3;
    const double bu = b[u] - a[u], bv = b[v] - a[v], cu = c[u] - a[u], cv = c[v] - a[v];
    const double edge[3][2] = {{bu, bv}, {cu - bu, cv - bv}, {-cu, -cv}};
    struct Axis {
      double nu, nv, lo, hi, radius;
    } axes[3];
    int count = 0;
    for (const auto& e : edge) {
      const double nu = -e[1], nv = e[0];
      if (nu == 0 && nv == 0) continue;  // a zero edge: no axis (a projected point or segment has its others)
      // Projections of the corners relative to a: 0, (b - a)·n, (c - a)·n.
      const double pb = nu * bu + nv * bv, pc = nu * cu + nv * cv;
      axes[count++] = {nu, nv, std::min({0.0, pb, pc}), std::max({0.0, pb, pc}),
                       half_len * (std::abs(nu) + std::abs(nv))};
    }
    bool any = false;
    int cell[3];
    for (cell[2] = l[2]; cell[2] <= h[2]; ++cell[2])
      for (cell[1] = l[1]; cell[1] <= h[1]; ++cell[1])
        for (cell[0] = l[0]; cell[0] <= h[0]; ++cell[0]) {
          const double ru = origin_[u] + (cell[u] + 0.5) * cell_ - a[u],
                       rv = origin_[v] + (cell[v] + 0.5) * cell_ - a[v];
          bool overlaps = true;
          for (int i = 0; i < count && overlaps; ++i) {
            const double center = axes[i].nu * ru + axes[i].nv * rv;
            overlaps = !(axes[i].lo - center > axes[i].radius || center - axes[i].hi > axes[i].radius);
          }
          if (overlaps) {
            visit(index(cell[0], cell[1], cell[2]));
            any = true;
          }
        }
    if (!any) {
      const auto m = cell_of((a + b + c) / 3.0);
      visit(index(m[0], m[1], m[2]));
    }
    return;
  }
  const TriangleBoxTester tester(Point(half_len, half_len, half_len), a, b, c);
  bool any = false;
  // The voxel lies in the face's cell range, so the box axes pass: skip them. A face clamped
  // into the grid from outside may be listed more widely (harmless, and add and remove agree).
  auto test_range = [&](int x0, int x1, int y0, int y1, int z0, int z1) {
    for (int z = z0; z <= z1; ++z)
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
          const Point center(origin_[0] + (x + 0.5) * cell_, origin_[1] + (y + 0.5) * cell_,
                             origin_[2] + (z + 0.5) * cell_);
          if (tester.overlaps_within_bounds(center)) {
            visit(index(x, y, z));
            any = true;
          }
        }
  };
  constexpr int kGroup = 4;
  const long range = long(h[0] - l[0] + 1) * (h[1] - l[1] + 1) * (h[2] - l[2] + 1);
  if (range <= 2 * kGroup * kGroup * kGroup) {
    test_range(l[0], h[0], l[1], h[1], l[2], h[2]);
  } else {
    // A large face (its box holds many voxels, it meets few): test groups of 4³ voxels first
    // and skip those it misses. A group's box, with its own hair of slack, holds each of its
    // voxels' slackened boxes, so a miss there is a miss for every one of them.
    const double group_half = 0.5 * kGroup * cell_ * (1 + 1e-9);
    const TriangleBoxTester coarse(Point(group_half, group_half, group_half), a, b, c);
    for (int gz = l[2]; gz <= h[2]; gz += kGroup)
      for (int gy = l[1]; gy <= h[1]; gy += kGroup)
        for (int gx = l[0]; gx <= h[0]; gx += kGroup) {
          const Point center(origin_[0] + (gx + 0.5 * kGroup) * cell_, origin_[1] + (gy + 0.5 * kGroup) * cell_,
                             origin_[2] + (gz + 0.5 * kGroup) * cell_);
          if (!coarse.overlaps(center)) continue;
          test_range(gx, std::min(gx + kGroup - 1, h[0]), gy, std::min(gy + kGroup - 1, h[1]), gz,
                     std::min(gz + kGroup - 1, h[2]));
        }
  }
  if (!any) {
    // Only a face outside the grid (or NaN corners) gets here: list it where its centroid clamps.
    const auto m = cell_of((a + b + c) / 3.0);
    visit(index(m[0], m[1], m[2]));
  }
}

void VoxelGrid::push(std::size_t voxel, std::uint32_t id) {
  std::uint32_t& head_ref = head_slot(voxel);
  std::uint32_t head = head_ref;
  if (head == kNone || blocks_[head].count == kBlockItems) {
    std::uint32_t fresh;
    if (free_ != kNone) {
      fresh = free_;
      free_ = blocks_[fresh].next;
    } else {
      fresh = static_cast<std::uint32_t>(blocks_.size());
      blocks_.emplace_back();
    }
    blocks_[fresh].next = head;
    blocks_[fresh].count = 0;
    head_ref = head = fresh;
  }
  Block& b = blocks_[head];
  b.items[b.count++] = id;
  ++entries_;
}

void VoxelGrid::erase(std::size_t voxel, std::uint32_t id) {
  Slot& slot = slots_[probe(voxel + 1)];  // a voxel never listed lists nothing to erase: no insert
  if (slot.key == 0) return;
  std::uint32_t& head_ref = slot.head;
  const std::uint32_t head = head_ref;
  for (std::uint32_t k = head; k != kNone; k = blocks_[k].next) {
    Block& b = blocks_[k];
    for (std::uint32_t i = 0; i < b.count; ++i) {
      if (b.items[i] != id) continue;
      // Fill the hole with the head block's last item; only the head may be partial.
      Block& h = blocks_[head];
      b.items[i] = h.items[--h.count];
      if (h.count == 0) {
        head_ref = h.next;
        h.next = free_;
        free_ = head;
      }
      --entries_;
      return;
    }
  }
}

void VoxelGrid::append_list(std::uint32_t head, std::vector<std::uint32_t>& out) const {
  for (std::uint32_t k = head; k != kNone; k = blocks_[k].next)
    out.insert(out.end(), blocks_[k].items, blocks_[k].items + blocks_[k].count);
}

void VoxelGrid::begin_query() {
  for (const std::uint32_t id : taken_ids_) taken_[id] = false;
  taken_ids_.clear();
}

// A bit per face id rather than sort and unique: linear in the batch, small enough to stay in
// cache on a large mesh, and it also drops a face that an earlier batch of the query tested.
void VoxelGrid::drop_repeats() {
  std::size_t kept = 0;
  for (const std::uint32_t id : batch_) {
    if (id >= taken_.size()) taken_.resize(std::max<std::size_t>(id + 1, 2 * taken_.size()));
    if (taken_[id]) continue;
    taken_[id] = true;
    taken_ids_.push_back(id);
    batch_[kept++] = id;
  }
  batch_.resize(kept);
}

void VoxelGrid::add(std::uint32_t id, const Point& a, const Point& b, const Point& c) {
  for_each_voxel_of(a, b, c, [&](std::size_t v) { push(v, id); });
}

void VoxelGrid::remove(std::uint32_t id, const Point& a, const Point& b, const Point& c) {
  for_each_voxel_of(a, b, c, [&](std::size_t v) { erase(v, id); });
}

void VoxelGrid::move(std::uint32_t id, const std::array<Point, 3>& was, const std::array<Point, 3>& now) {
  // A merge of the two voxel lists: each voxel of either list is matched or updated once, so
  // any order is correct; sorted (a large face's come group by group), every common one matches.
  was_.clear();
  now_.clear();
  for_each_voxel_of(was[0], was[1], was[2], [&](std::size_t v) { was_.push_back(v); });
  for_each_voxel_of(now[0], now[1], now[2], [&](std::size_t v) { now_.push_back(v); });
  std::sort(was_.begin(), was_.end());
  std::sort(now_.begin(), now_.end());
  std::size_t i = 0, j = 0;
  while (i < was_.size() || j < now_.size()) {
    if (j == now_.size() || (i < was_.size() && was_[i] < now_[j])) {
      erase(was_[i++], id);  // no longer met
    } else if (i == was_.size() || now_[j] < was_[i]) {
      push(now_[j++], id);  // newly met
    } else {
      ++i;  // met before and after: its list is right already
      ++j;
    }
  }
}

void VoxelGrid::add(const Mesh& mesh, Mesh::FaceHandle f) {
  const auto v = face_corners(mesh, f);
  add(static_cast<std::uint32_t>(f.idx()), mesh.point(v[0]), mesh.point(v[1]), mesh.point(v[2]));
}

void VoxelGrid::remove(const Mesh& mesh, Mesh::FaceHandle f) {
  const auto v = face_corners(mesh, f);
  remove(static_cast<std::uint32_t>(f.idx()), mesh.point(v[0]), mesh.point(v[1]), mesh.point(v[2]));
}

void VoxelGrid::add_all(const Mesh& mesh) {
  for (auto f : mesh.faces())
    if (!mesh.status(f).deleted()) add(mesh, f);
}

void VoxelGrid::fill(const Mesh& mesh) {
  // A listing is one 64-bit word, voxel above face id; a grid too large for that is filled by add_all.
  const std::uint64_t voxels = std::uint64_t(dims_[0]) * std::uint64_t(dims_[1]) * std::uint64_t(dims_[2]);
  const int id_bits = std::max(1, int(std::bit_width(std::uint64_t(mesh.n_faces()))));
  const int voxel_bits = std::bit_width(voxels);
  if (entries_ != 0 || id_bits + voxel_bits > 64) return add_all(mesh);
  std::vector<std::uint64_t> listed, sorted;
  listed.reserve(2 * mesh.n_faces());
  for (auto f : mesh.faces()) {
    if (mesh.status(f).deleted()) continue;
    const auto v = face_corners(mesh, f);
    const auto id = std::uint64_t(f.idx());
    for_each_voxel_of(mesh.point(v[0]), mesh.point(v[1]), mesh.point(v[2]),
                      [&](std::size_t voxel) { listed.push_back(std::uint64_t(voxel) << id_bits | id); });
  }
  // Least significant digit first, 11 bits a pass over the voxel's bits: stable, so each voxel
  // keeps its faces in face order, as add_all lists them.
  constexpr int kDigit = 11;
  constexpr std::uint64_t kMask = (1u << kDigit) - 1;
  sorted.resize(listed.size());
  std::vector<std::size_t> start(kMask + 2);
  for (int shift = id_bits; shift < id_bits + voxel_bits; shift += kDigit) {
    std::fill(start.begin(), start.end(), 0);
    for (const auto l : listed) ++start[((l >> shift) & kMask) + 1];
    for (std::size_t d = 1; d < start.size(); ++d) start[d] += start[d - 1];
    for (const auto l : listed) sorted[start[(l >> shift) & kMask]++] = l;
    listed.swap(sorted);
  }
  std::vector<std::uint64_t>().swap(sorted);
  const auto voxel_of = [&](std::uint64_t l) { return l >> id_bits; };
  const std::uint64_t id_mask = (std::uint64_t{1} << id_bits) - 1;
  std::size_t distinct = 0;
  for (std::size_t i = 0; i < listed.size(); ++i) distinct += i == 0 || voxel_of(listed[i]) != voxel_of(listed[i - 1]);
  std::size_t slots = slots_.size();
  while (slots * 3 / 4 < distinct + 1) slots *= 2;
  if (slots > slots_.size()) rehash(slots);
  blocks_.reserve(blocks_.size() + listed.size() / kBlockItems + distinct);
  for (std::size_t i = 0; i < listed.size();) {
    std::size_t end = i;
    while (end < listed.size() && voxel_of(listed[end]) == voxel_of(listed[i])) ++end;
    // Full blocks for the older listings, the newest in the head, partial, as push leaves them.
    const std::size_t n = end - i, full = (n - 1) / kBlockItems;
    std::uint32_t next = kNone;
    for (std::size_t b = 0; b <= full; ++b) {
      Block block;
      block.next = next;
      const std::size_t from = i + b * kBlockItems, to = b < full ? from + kBlockItems : end;
      block.count = static_cast<std::uint32_t>(to - from);
      for (std::size_t k = from; k < to; ++k) block.items[k - from] = static_cast<std::uint32_t>(listed[k] & id_mask);
      next = static_cast<std::uint32_t>(blocks_.size());
      blocks_.push_back(block);
    }
    head_slot(voxel_of(listed[i])) = next;
    entries_ += n;
    i = end;
  }
}

double VoxelGrid::voxels_spanned(const Point& a, const Point& b, const Point& c) const {
  const auto [l, h] = cell_range(a, b, c);
  return double(h[0] - l[0] + 1) * (h[1] - l[1] + 1) * (h[2] - l[2] + 1);
}

bool VoxelGrid::coarsen(const Mesh& mesh) {
  if (dims_[0] == 1 && dims_[1] == 1 && dims_[2] == 1) return false;
  init(box_, 2 * cell_);
  add_all(mesh);
  return true;
}

// Shells of voxels around p's voxel until some face passes `test` (which lowers `best`, a
// squared distance), then every voxel that meets the ball of radius sqrt(best) around p: a
// closer face would have a point in that ball, hence be listed in one of those voxels. `test`
// gets the candidates a shell, or the ball, at a time (each face once), to load them together.
template <typename Test>
bool VoxelGrid::search(const Point& p, Test&& test, double& best) {
  if (entries_ == 0) return false;
  const auto c = cell_of(p);
  // Squared distance from p to voxel (x, y, z): a voxel farther than the best face so far
  // cannot list a closer one (a closer face has a point in the ball, which that voxel misses).
  auto voxel_sq = [&](int x, int y, int z) {
    const int v[3] = {x, y, z};
    double d2 = 0;
    for (int a = 0; a < 3; ++a) {
      const double lo = origin_[a] + v[a] * cell_, hi = lo + cell_;
      const double d = p[a] < lo ? lo - p[a] : (p[a] > hi ? p[a] - hi : 0.0);
      d2 += d * d;
    }
    return d2;
  };
  auto visit = [&](int x, int y, int z) {
    if (best < std::numeric_limits<double>::infinity() && voxel_sq(x, y, z) > best) return;
    append_list(head(index(x, y, z)), batch_);
  };
  begin_query();
  auto flush = [&] {
    drop_repeats();  // a face listed in several voxels is tested once
    if (batch_.empty()) return;
    candidates_tested_ += batch_.size();
    test(std::span<const std::uint32_t>(batch_));
    batch_.clear();
  };
  // Far from a small surface in a large box, the shells or the ball would pass more voxels
  // than are listed: then the listed voxels are visited instead, nearest first, until the next
  // is farther than the best face. That bounds a query by the grid's size, not the box's, and
  // far from a fine surface tests its near side only, not every face.
  const double listed = static_cast<double>(std::max<std::size_t>(used_, 64));
  auto count = [](const int* lo, const int* hi) {
    double n = 1;
    for (int a = 0; a < 3; ++a) n *= std::max(0, hi[a] - lo[a] + 1);
    return n;
  };
  auto scan_all = [&] {
    nearest_first_.clear();
    const auto row = static_cast<std::size_t>(dims_[0]), layer = row * static_cast<std::size_t>(dims_[1]);
    for (const Slot& slot : slots_) {
      if (slot.key == 0) continue;
      const std::size_t v = slot.key - 1;
      const double d2 = voxel_sq(int(v % row), int(v / row % dims_[1]), int(v / layer));
      nearest_first_.push_back({d2, slot.head});
    }
    std::sort(nearest_first_.begin(), nearest_first_.end(),
              [](const auto& l, const auto& r) { return l.first < r.first; });
    constexpr std::size_t kBatch = 64;  // candidates tested together, between distance checks
    for (const auto& [d2, list] : nearest_first_) {
      if (d2 > best) break;
      append_list(list, batch_);
      if (batch_.size() >= kBatch) flush();
    }
    flush();
    return best < std::numeric_limits<double>::infinity();
  };
  double visited = 0;
  int k = 0;
  for (;; ++k) {
    int lo[3], hi[3], inner_lo[3], inner_hi[3];
    bool covers = true;
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::max(c[a] - k, 0);
      hi[a] = std::min(c[a] + k, dims_[a] - 1);
      inner_lo[a] = std::max(c[a] - k + 1, 0);
      inner_hi[a] = std::min(c[a] + k - 1, dims_[a] - 1);
      covers = covers && c[a] - k <= 0 && c[a] + k >= dims_[a] - 1;
    }
    visited += count(lo, hi) - (k > 0 ? count(inner_lo, inner_hi) : 0.0);
    if (visited > listed) return scan_all();
    for (int z = lo[2]; z <= hi[2]; ++z)
      for (int y = lo[1]; y <= hi[1]; ++y) {
        const bool face_row = k == 0 || std::abs(z - c[2]) == k || std::abs(y - c[1]) == k;
        if (face_row) {
          for (int x = lo[0]; x <= hi[0]; ++x) visit(x, y, z);
        } else {
          if (c[0] - k >= 0) visit(c[0] - k, y, z);
          if (c[0] + k < dims_[0]) visit(c[0] + k, y, z);
        }
      }
    flush();
    if (best < std::numeric_limits<double>::infinity()) break;
    if (covers) return false;
  }
  const double r = std::sqrt(best);
  const auto lo = cell_of(p - Point(r, r, r)), hi = cell_of(p + Point(r, r, r));
  if (count(lo.data(), hi.data()) > listed) return scan_all();
  for (int z = lo[2]; z <= hi[2]; ++z)
    for (int y = lo[1]; y <= hi[1]; ++y)
      for (int x = lo[0]; x <= hi[0]; ++x)
        if (std::max({std::abs(x - c[0]), std::abs(y - c[1]), std::abs(z - c[2])}) > k) visit(x, y, z);
  flush();
  return true;
}

// face_corners of every face in `ids`, into corners_, breadth first: each pass loads one level
// of the kernel's arrays (face, halfedge, next halfedge) for all candidates, so that their
// cache misses overlap instead of coming one chain after another (8.3 -> 5.2 us a query on the
// 1M stream half built).
void VoxelGrid::gather_corners(const Mesh& mesh, std::span<const std::uint32_t> ids) {
  const std::size_t n = ids.size();
  halfedges_.resize(n);
  corners_.resize(n);
  for (std::size_t i = 0; i < n; ++i) halfedges_[i] = mesh.halfedge_handle(Mesh::FaceHandle(static_cast<int>(ids[i])));
  for (std::size_t i = 0; i < n; ++i) {
    const auto h0 = halfedges_[i];
    corners_[i][0] = mesh.to_vertex_handle(h0);
    corners_[i][2] = mesh.to_vertex_handle(mesh.opposite_halfedge_handle(h0));
    halfedges_[i] = mesh.next_halfedge_handle(h0);
  }
  for (std::size_t i = 0; i < n; ++i) corners_[i][1] = mesh.to_vertex_handle(halfedges_[i]);
}

std::optional<FaceHit> VoxelGrid::nearest_face(const Mesh& mesh, const Point& p) {
  double best = std::numeric_limits<double>::infinity();
  FaceHit hit;
  auto test = [&](std::span<const std::uint32_t> ids) {
    gather_corners(mesh, ids);
    for (std::size_t i = 0; i < ids.size(); ++i) {
      const Mesh::FaceHandle f(static_cast<int>(ids[i]));
      const auto& v = corners_[i];
      const Point &a = mesh.point(v[0]), &b = mesh.point(v[1]), &c = mesh.point(v[2]);
      // The triangle's bounding box is no farther than the triangle: most candidates fail this
      // cheap bound and skip the exact distance (the margin keeps rounding from changing ties).
      double box_sq = 0;
      for (int k = 0; k < 3; ++k) {
        const double lo = std::min({a[k], b[k], c[k]}), hi = std::max({a[k], b[k], c[k]});
        const double d = p[k] < lo ? lo - p[k] : (p[k] > hi ? p[k] - hi : 0.0);
        box_sq += d * d;
      }
      if (box_sq > best * (1 + 1e-9)) continue;
      const auto cp = closest_point_on_triangle(p, a, b, c);
      // Equally near faces (p nearest to a shared edge or corner) go to the lower id, so the
      // answer does not depend on the order of the voxel lists.
      if (cp.squared_distance < best || (cp.squared_distance == best && f.idx() < hit.face.idx())) {
        best = cp.squared_distance;
        hit.face = f;
        hit.point = cp.point;
        hit.squared_distance = cp.squared_distance;
        hit.barycentric = cp.barycentric;
      }
    }
  };
  if (!search(p, test, best)) return std::nullopt;
  return hit;
}

std::optional<FeatureEdgeHit> VoxelGrid::nearest_feature_edge(const Mesh& mesh, const Point& p) {
  double best = std::numeric_limits<double>::infinity();
  FeatureEdgeHit hit;
  auto test_one = [&](std::uint32_t id) {
    const Mesh::FaceHandle f(static_cast<int>(id));
    auto h = mesh.halfedge_handle(f);
    for (int i = 0; i < 3; ++i, h = mesh.next_halfedge_handle(h)) {
      if (!mesh.status(mesh.edge_handle(h)).feature()) continue;
      const auto s =
          closest_point_on_segment(p, mesh.point(mesh.from_vertex_handle(h)), mesh.point(mesh.to_vertex_handle(h)));
      // Ties (p nearest to a vertex that two feature edges share) go to the lower halfedge id.
      if (s.squared_distance < best || (s.squared_distance == best && h.idx() < hit.halfedge.idx())) {
        best = s.squared_distance;
        hit.halfedge = h;
        hit.point = s.point;
        hit.squared_distance = s.squared_distance;
        hit.t = s.t;
      }
    }
  };
  auto test = [&](std::span<const std::uint32_t> ids) {
    for (const std::uint32_t id : ids) test_one(id);
  };
  if (!search(p, test, best)) return std::nullopt;
  return hit;
}

std::vector<std::uint32_t> VoxelGrid::faces_at(const Point& p) const {
  std::vector<std::uint32_t> out;
  const auto c = cell_of(p);
  append_list(head(index(c[0], c[1], c[2])), out);
  return out;
}

std::size_t VoxelGrid::memory_bytes() const {
  return slots_.capacity() * sizeof(Slot) + blocks_.capacity() * sizeof(Block) +
         batch_.capacity() * sizeof(std::uint32_t) + halfedges_.capacity() * sizeof(Mesh::HalfedgeHandle) +
         corners_.capacity() * sizeof(corners_[0]) + (was_.capacity() + now_.capacity()) * sizeof(std::size_t) +
         nearest_first_.capacity() * sizeof(nearest_first_[0]) + taken_.capacity() / 8 +
         taken_ids_.capacity() * sizeof(std::uint32_t);
}

}  // namespace meshcast::geometry
