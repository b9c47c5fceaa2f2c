// The vertex packets a session holds, by packet index: the bitmap that drops the next cycle's
// copies. Pages of bits are allocated when a packet first falls in them, so an announced
// packet count, which a forger sets at no cost, takes no memory by itself (a flat bitmap for
// the 2^28 one of a QA run took 32 MiB). A datagram opens at most one page, about 540 bytes
// with its hash node: 11 times the smallest VERTICES datagram (48 bytes), a small multiple.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <unordered_map>

namespace meshcast::client {

class PacketSet {
 public:
  static constexpr std::uint32_t kPageBits = 4096;  // 512 bytes: a real model's 1.66M vertices fill 3 pages

  bool contains(std::uint32_t index) const {
    const auto it = pages_.find(index / kPageBits);
    return it != pages_.end() && (it->second[index % kPageBits / 64] >> (index % 64) & 1u);
  }
  void insert(std::uint32_t index) {
    pages_[index / kPageBits][index % kPageBits / 64] |= std::uint64_t{1} << (index % 64);
  }
  std::size_t pages() const { return pages_.size(); }
  // A page and its hash node (key, next pointer, cached hash), beside the bucket array.
  std::size_t memory_bytes() const {
    return pages_.size() * (sizeof(Page) + 3 * sizeof(void*)) + pages_.bucket_count() * sizeof(void*);
  }

 private:
  using Page = std::array<std::uint64_t, kPageBits / 64>;
  std::unordered_map<std::uint32_t, Page> pages_;
};

}  // namespace meshcast::client
