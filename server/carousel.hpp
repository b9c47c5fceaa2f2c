// The broadcast schedule of §4, with no I/O: one cycle is B S_0 B S_1 … B S_(j-1),
// B = ANNOUNCE + every BASE fragment, S_r = the chunks i with i mod j = r, in order.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "proto/announce.hpp"
#include "proto/packetizer.hpp"

namespace meshcast::server {

// IP + UDP header bytes that the rate counts beside each UDP payload.
constexpr std::size_t kIpv4UdpOverhead = 28;
constexpr std::size_t kIpv6UdpOverhead = 48;

// §4: the sub-sequences S_0 … S_(j-1) of chunk indices 0 … k-1 (S_r: i mod j = r).
std::vector<std::vector<std::uint32_t>> sub_sequences(std::uint32_t k, std::uint32_t j);

// Fills the signature trailer of one framed, signed datagram (common::SigningKey::seal).
using Seal = std::function<void(std::span<std::uint8_t> datagram)>;

// One cycle of framed datagrams, built once; a sender repeats it forever.
// Header.sequence is a datagram's position in the cycle; the session id hashes the content.
class Carousel {
 public:
  // j above max(1, k) is clamped to it (the protocol caps j at k: more would only repeat B).
  // Throws std::invalid_argument if j or rate_bps is 0. With `seal`, every datagram is
  // framed signed and sealed here, once (the payloads must leave room for the trailer).
  Carousel(const proto::Packetized& packets, std::uint32_t j, std::uint64_t rate_bps,
           std::size_t header_overhead = kIpv4UdpOverhead, const Seal& seal = {});

  const std::vector<std::vector<std::uint8_t>>& cycle() const { return cycle_; }
  const proto::Announce& announce() const { return announce_; }
  std::uint64_t session_id() const { return session_id_; }
  std::uint64_t bytes_per_cycle() const { return bytes_per_cycle_; }  // UDP payload bytes
  std::uint64_t wire_bytes_per_cycle() const { return bytes_per_cycle_ + cycle_.size() * header_overhead_; }
  std::uint64_t base_bytes() const { return base_bytes_; }  // one B (ANNOUNCE + BASE), UDP payload bytes
  std::chrono::microseconds cycle_time() const { return std::chrono::microseconds(announce_.cycle_us); }

 private:
  proto::Announce announce_;
  std::vector<std::vector<std::uint8_t>> cycle_;
  std::uint64_t session_id_ = 0;
  std::uint64_t bytes_per_cycle_ = 0;
  std::uint64_t base_bytes_ = 0;
  std::size_t header_overhead_;
};

// Segment time s/j of a cycle with j repetitions of B, at rate_bps (counting header_overhead).
std::chrono::microseconds segment_time(const proto::Packetized& packets, std::uint32_t j, std::uint64_t rate_bps,
                                       std::size_t header_overhead = kIpv4UdpOverhead);

// The smallest j (1 … max(1, k)) whose segment time, counting the extra base meshes,
// is at most `latency`; max(1, k) if none is (the caller warns).
std::uint32_t j_for_latency(const proto::Packetized& packets, std::chrono::microseconds latency,
                            std::uint64_t rate_bps, std::size_t header_overhead = kIpv4UdpOverhead);

}  // namespace meshcast::server
