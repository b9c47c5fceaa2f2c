// A binary min-heap of vertex indices with their keys stored inline, and each vertex's position
// in it, so that a vertex's key can change or the vertex can leave the heap in O(log n).
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

namespace meshcast::server {

// Ordered by (key, index): a strict total order, so the pop sequence depends only on the keys,
// never on the heap's history. OpenMesh's HeapT looks each key up through the vertex on every
// comparison, a cache miss per level on a mesh of a million vertices.
class VertexHeap {
 public:
  explicit VertexHeap(std::size_t vertices) : position_(vertices, kAbsent) { entries_.reserve(vertices); }

  bool empty() const { return entries_.empty(); }
  int front() const { return entries_.front().vertex; }
  bool contains(int v) const { return position_[static_cast<std::size_t>(v)] != kAbsent; }

  // Inserts v, or moves it to its new key.
  void set(int v, float key) {
    auto& at = position_[static_cast<std::size_t>(v)];
    if (at == kAbsent) {
      at = static_cast<std::uint32_t>(entries_.size());
      entries_.push_back({key, v});
      up(at);
      return;
    }
    const Entry old = entries_[at];
    entries_[at].key = key;
    if (less({key, v}, old))
      up(at);
    else
      down(at);
  }

  void remove(int v) {
    const auto at = position_[static_cast<std::size_t>(v)];
    if (at == kAbsent) return;
    position_[static_cast<std::size_t>(v)] = kAbsent;
    const Entry last = entries_.back();
    entries_.pop_back();
    if (at == entries_.size()) return;
    place(at, last);
    up(at);
    down(position_[static_cast<std::size_t>(last.vertex)]);
  }

  void pop_front() { remove(front()); }

 private:
  static constexpr std::uint32_t kAbsent = 0xffffffffu;
  struct Entry {
    float key;
    int vertex;
  };
  static bool less(const Entry& a, const Entry& b) { return a.key < b.key || (a.key == b.key && a.vertex < b.vertex); }

  void place(std::uint32_t at, const Entry& e) {
    entries_[at] = e;
    position_[static_cast<std::size_t>(e.vertex)] = at;
  }
  void up(std::uint32_t at) {
    const Entry e = entries_[at];
    while (at > 0) {
      const std::uint32_t parent = (at - 1) / 2;
      if (!less(e, entries_[parent])) break;
      place(at, entries_[parent]);
      at = parent;
    }
    place(at, e);
  }
  void down(std::uint32_t at) {
    const Entry e = entries_[at];
    const auto n = static_cast<std::uint32_t>(entries_.size());
    for (;;) {
      std::uint32_t child = 2 * at + 1;
      if (child >= n) break;
      if (child + 1 < n && less(entries_[child + 1], entries_[child])) ++child;
      if (!less(entries_[child], e)) break;
      place(at, entries_[child]);
      at = child;
    }
    place(at, e);
  }

  std::vector<Entry> entries_;
  std::vector<std::uint32_t> position_;
};

}  // namespace meshcast::server
