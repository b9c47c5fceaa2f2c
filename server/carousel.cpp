#include "server/carousel.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "proto/datagram.hpp"

namespace meshcast::server {
namespace {

// 64-bit FNV-1a with a final avalanche: a content hash, not a security measure.
class ContentHash {
 public:
  void add(std::span<const std::uint8_t> bytes) {
    add_length(bytes.size());  // length prefix: ("ab","c") and ("a","bc") differ
    for (std::uint8_t b : bytes) state_ = (state_ ^ b) * 0x100000001b3ull;
  }
  std::uint64_t value() const {
    std::uint64_t z = state_;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    z ^= z >> 31;
    return z == 0 ? 1 : z;  // 0 reads as "no session" on the client side
  }

 private:
  void add_length(std::uint64_t n) {
    for (int i = 0; i < 8; ++i) state_ = (state_ ^ ((n >> (8 * i)) & 0xff)) * 0x100000001b3ull;
  }
  std::uint64_t state_ = 0xcbf29ce484222325ull;
};

constexpr std::size_t kFrameOverhead = proto::kHeaderSize + proto::kTrailerSize;

struct WireSizes {
  std::uint64_t base = 0;      // one B: ANNOUNCE + every BASE fragment
  std::uint64_t vertices = 0;  // every VERTICES datagram
};

WireSizes wire_sizes(const proto::Packetized& packets, std::size_t header_overhead) {
  const std::size_t per_datagram = kFrameOverhead + header_overhead;
  WireSizes sizes;
  sizes.base = proto::encode_announce(packets.announce).size() + per_datagram;
  for (const auto& fragment : packets.base_fragments) sizes.base += fragment.size() + per_datagram;
  for (const auto& chunk : packets.chunks) {
    for (const auto& payload : chunk) sizes.vertices += payload.size() + per_datagram;
  }
  return sizes;
}

std::uint64_t microseconds_for(std::uint64_t bytes, std::uint64_t rate_bps) {
  return static_cast<std::uint64_t>(std::llround(static_cast<double>(bytes) * 8e6 / static_cast<double>(rate_bps)));
}

}  // namespace

std::vector<std::vector<std::uint32_t>> sub_sequences(std::uint32_t k, std::uint32_t j) {
  if (j == 0) throw std::invalid_argument("j must be at least 1");
  std::vector<std::vector<std::uint32_t>> s(j);
  for (std::uint32_t i = 0; i < k; ++i) s[i % j].push_back(i);
  return s;
}

Carousel::Carousel(const proto::Packetized& packets, std::uint32_t j, std::uint64_t rate_bps,
                   std::size_t header_overhead, const Seal& seal)
    : announce_(packets.announce), header_overhead_(header_overhead) {
  if (j == 0) throw std::invalid_argument("j must be at least 1");
  if (rate_bps == 0) throw std::invalid_argument("the rate must be above 0");
  const auto k = static_cast<std::uint32_t>(packets.chunks.size());
  j = std::min(j, std::max<std::uint32_t>(k, 1));

  std::uint64_t vertex_packets = 0;
  for (const auto& chunk : packets.chunks) vertex_packets += chunk.size();
  // The signature trailer costs the same on every datagram, like the IP and UDP headers.
  const std::size_t signature = seal ? proto::kSignatureSize : 0;
  const auto sizes = wire_sizes(packets, header_overhead + signature);
  announce_.j = j;
  announce_.chunks = k;
  announce_.base_fragments = static_cast<std::uint32_t>(packets.base_fragments.size());
  announce_.vertex_packets = static_cast<std::uint32_t>(vertex_packets);
  announce_.packets_per_cycle = static_cast<std::uint32_t>(j * (1 + packets.base_fragments.size()) + vertex_packets);
  announce_.cycle_us = microseconds_for(j * sizes.base + sizes.vertices, rate_bps);

  const auto announce_payload = proto::encode_announce(announce_);
  ContentHash hash;
  hash.add(announce_payload);
  for (const auto& fragment : packets.base_fragments) hash.add(fragment);
  for (const auto& chunk : packets.chunks) {
    for (const auto& payload : chunk) hash.add(payload);
  }
  session_id_ = hash.value();

  cycle_.reserve(announce_.packets_per_cycle);
  proto::Header header;
  header.session_id = session_id_;
  if (seal) header.flags |= proto::flags::signed_packet;
  auto emit = [&](proto::PacketType type, std::span<const std::uint8_t> payload) {
    header.type = type;
    header.sequence = static_cast<std::uint32_t>(cycle_.size());
    cycle_.push_back(proto::frame(header, payload));
    if (seal) seal(cycle_.back());
    bytes_per_cycle_ += cycle_.back().size();
  };
  for (const auto& sub_sequence : sub_sequences(k, j)) {
    emit(proto::PacketType::announce, announce_payload);
    for (const auto& fragment : packets.base_fragments) emit(proto::PacketType::base, fragment);
    for (std::uint32_t i : sub_sequence) {
      for (const auto& payload : packets.chunks[i]) emit(proto::PacketType::vertices, payload);
    }
  }
  base_bytes_ = announce_payload.size() + kFrameOverhead + signature;
  for (const auto& fragment : packets.base_fragments) base_bytes_ += fragment.size() + kFrameOverhead + signature;
}

std::chrono::microseconds segment_time(const proto::Packetized& packets, std::uint32_t j, std::uint64_t rate_bps,
                                       std::size_t header_overhead) {
  if (j == 0 || rate_bps == 0) throw std::invalid_argument("j and the rate must be above 0");
  const auto sizes = wire_sizes(packets, header_overhead);
  return std::chrono::microseconds(microseconds_for(j * sizes.base + sizes.vertices, rate_bps) / j);
}

std::uint32_t j_for_latency(const proto::Packetized& packets, std::chrono::microseconds latency,
                            std::uint64_t rate_bps, std::size_t header_overhead) {
  if (rate_bps == 0) throw std::invalid_argument("the rate must be above 0");
  const auto k = std::max<std::uint32_t>(1, static_cast<std::uint32_t>(packets.chunks.size()));
  const auto sizes = wire_sizes(packets, header_overhead);
  // segment(j) = (j B + V) / (j rate) falls with j, so the first j that fits is the smallest.
  for (std::uint32_t j = 1; j <= k; ++j) {
    if (microseconds_for(j * sizes.base + sizes.vertices, rate_bps) <=
        static_cast<std::uint64_t>(std::max<std::int64_t>(0, latency.count())) * j) {
      return j;
    }
  }
  return k;
}

}  // namespace meshcast::server
