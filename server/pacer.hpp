// A token bucket with the time passed in (no clock, no I/O): it says whether a
// datagram may go now and, if not, how long to wait. Rates count IP + UDP headers.
#pragma once

#include <chrono>
#include <cstdint>

namespace meshcast::server {

class Pacer {
 public:
  using Clock = std::chrono::steady_clock;

  // burst_bytes: the bucket depth in wire bytes, which it starts with; catch_up: how much
  // credit beyond that a late caller may still claim (0: none), so a wake-up that comes a
  // few ms late on a busy machine costs no rate. header_overhead: bytes the rate counts
  // beside each UDP payload (28 IPv4, 48 IPv6). Throws std::invalid_argument if rate_bps is 0.
  Pacer(std::uint64_t rate_bps, std::uint64_t burst_bytes, std::size_t header_overhead, Clock::time_point start,
        std::chrono::microseconds catch_up = std::chrono::microseconds(0));

  // Takes the tokens for a datagram of `payload_bytes` and returns true, or returns
  // false and leaves the bucket as it was. A datagram larger than the bucket still goes
  // once the bucket is full: the debt is paid before the next one.
  bool try_send(std::size_t payload_bytes, Clock::time_point now);

  // Zero if a datagram of `payload_bytes` may go at `now`, else how long until it may.
  std::chrono::nanoseconds wait(std::size_t payload_bytes, Clock::time_point now);

  // Zero if the bucket holds min(wire_bytes, its capacity) of tokens, else how long until
  // it does: a sender that waits for a burst's worth wakes less often.
  std::chrono::nanoseconds wait_for_tokens(std::uint64_t wire_bytes, Clock::time_point now);

  std::uint64_t rate_bps() const { return rate_bps_; }
  std::uint64_t burst_bytes() const { return burst_bytes_; }

 private:
  void refill(Clock::time_point now);
  std::int64_t cost(std::size_t payload_bytes) const;
  std::chrono::nanoseconds time_to(std::int64_t level) const;

  std::uint64_t rate_bps_;
  std::uint64_t burst_bytes_;
  std::int64_t capacity_;  // nanobits (bits × 10^9, so a nanosecond adds rate_bps of them): burst + catch-up
  std::int64_t tokens_;
  std::size_t header_overhead_;
  Clock::time_point last_;
};

// The burst the sender uses: up to four datagrams but at most 5 ms of data (at least one
// datagram), or 250 µs of data if that is more.
std::uint64_t default_burst_bytes(std::uint64_t rate_bps, std::size_t datagram_wire_bytes);

}  // namespace meshcast::server
