// A token bucket with the time passed in (no clock, no I/O): it says whether a
// datagram may go now and, if not, how long to wait. Rates count IP + UDP headers.
#pragma once

#include <chrono>
#include <cstdint>

namespace meshcast::server {

class Pacer {
 public:
  using Clock = std::chrono::steady_clock;

  // burst_bytes: how far ahead of the rate a send may run (the bucket depth, wire bytes);
  // header_overhead: bytes the rate counts beside each UDP payload (28 IPv4, 48 IPv6).
  // The bucket starts full at `start`. Throws std::invalid_argument if rate_bps is 0.
  Pacer(std::uint64_t rate_bps, std::uint64_t burst_bytes, std::size_t header_overhead, Clock::time_point start);

  // Takes the tokens for a datagram of `payload_bytes` and returns true, or returns
  // false and leaves the bucket as it was. A datagram larger than the bucket still goes
  // once the bucket is full: the debt is paid before the next one.
  bool try_send(std::size_t payload_bytes, Clock::time_point now);

  // Zero if a datagram of `payload_bytes` may go at `now`, else how long until it may.
  std::chrono::nanoseconds wait(std::size_t payload_bytes, Clock::time_point now);

  std::uint64_t rate_bps() const { return rate_bps_; }

 private:
  void refill(Clock::time_point now);
  std::int64_t cost(std::size_t payload_bytes) const;

  std::uint64_t rate_bps_;
  std::int64_t capacity_;   // nanobits: bits × 10^9, so a nanosecond adds rate_bps of them
  std::int64_t tokens_;
  std::size_t header_overhead_;
  Clock::time_point last_;
};

// The bucket depth the sender uses: four datagrams, or 250 µs at the rate if that is
// more, so a timer that wakes a little late does not cost rate at 200 Mbit/s.
std::uint64_t default_burst_bytes(std::uint64_t rate_bps, std::size_t datagram_wire_bytes);

}  // namespace meshcast::server
