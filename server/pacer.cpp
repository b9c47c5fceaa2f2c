#include "server/pacer.hpp"

#include <algorithm>
#include <stdexcept>

namespace meshcast::server {
namespace {

constexpr std::int64_t kNanobitsPerBit = 1'000'000'000;
// Nanobit arithmetic stays far from int64 overflow with buckets up to 1 GiB.
constexpr std::uint64_t kMaxBucketBytes = 1ull << 30;

std::int64_t nanobits(std::uint64_t bytes) {
  return static_cast<std::int64_t>(std::min(bytes, kMaxBucketBytes)) * 8 * kNanobitsPerBit;
}

}  // namespace

Pacer::Pacer(std::uint64_t rate_bps, std::uint64_t burst_bytes, std::size_t header_overhead,
             Clock::time_point start, std::chrono::microseconds catch_up)
    : rate_bps_(rate_bps), burst_bytes_(std::max<std::uint64_t>(burst_bytes, 1)), header_overhead_(header_overhead),
      last_(start) {
  if (rate_bps == 0) throw std::invalid_argument("the rate must be above 0");
  if (rate_bps > 1'000'000'000'000ull) throw std::invalid_argument("the rate must be at most 1 Tbit/s");
  const auto catch_up_bytes =
      static_cast<std::uint64_t>(std::max<std::int64_t>(0, catch_up.count())) * (rate_bps / 8) / 1'000'000;
  capacity_ = nanobits(std::min(burst_bytes_ + catch_up_bytes, kMaxBucketBytes));
  tokens_ = nanobits(burst_bytes_);
}

std::int64_t Pacer::cost(std::size_t payload_bytes) const { return nanobits(payload_bytes + header_overhead_); }

void Pacer::refill(Clock::time_point now) {
  if (now <= last_) return;
  const auto elapsed = std::chrono::duration_cast<std::chrono::nanoseconds>(now - last_).count();
  last_ = now;
  const auto room = capacity_ - tokens_;
  if (room <= 0) return;
  const auto rate = static_cast<std::int64_t>(rate_bps_);
  // elapsed × rate may overflow for long pauses; the bucket is full long before that.
  tokens_ = elapsed > room / rate ? capacity_ : std::min(capacity_, tokens_ + elapsed * rate);
}

std::chrono::nanoseconds Pacer::time_to(std::int64_t level) const {
  if (tokens_ >= level) return std::chrono::nanoseconds(0);
  const auto rate = static_cast<std::int64_t>(rate_bps_);
  return std::chrono::nanoseconds((level - tokens_ + rate - 1) / rate);
}

bool Pacer::try_send(std::size_t payload_bytes, Clock::time_point now) {
  refill(now);
  if (tokens_ < std::min(cost(payload_bytes), capacity_)) return false;
  tokens_ -= cost(payload_bytes);
  return true;
}

std::chrono::nanoseconds Pacer::wait(std::size_t payload_bytes, Clock::time_point now) {
  refill(now);
  return time_to(std::min(cost(payload_bytes), capacity_));
}

std::chrono::nanoseconds Pacer::wait_for_tokens(std::uint64_t wire_bytes, Clock::time_point now) {
  refill(now);
  return time_to(std::min(nanobits(wire_bytes), capacity_));
}

std::uint64_t default_burst_bytes(std::uint64_t rate_bps, std::size_t datagram_wire_bytes) {
  const std::uint64_t one = datagram_wire_bytes;
  const std::uint64_t bytes_per_ms = rate_bps / 8 / 1000;
  // Up to four datagrams, but never more than 5 ms of data: at 1 Mbit/s a burst of four
  // would be 4% of a second. Above 80 Mbit/s, 250 µs of data (a timer's granularity).
  return std::max({one, std::min(4 * one, 5 * bytes_per_ms), bytes_per_ms / 4});
}

}  // namespace meshcast::server
