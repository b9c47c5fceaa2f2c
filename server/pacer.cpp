#include "server/pacer.hpp"

#include <algorithm>
#include <stdexcept>

namespace meshcast::server {
namespace {

constexpr std::int64_t kNanobitsPerBit = 1'000'000'000;
// Keep nanobit arithmetic far from int64 overflow: buckets up to ~1 GB.
constexpr std::uint64_t kMaxBurstBytes = 1ull << 30;

}  // namespace

Pacer::Pacer(std::uint64_t rate_bps, std::uint64_t burst_bytes, std::size_t header_overhead,
             Clock::time_point start)
    : rate_bps_(rate_bps),
      capacity_(static_cast<std::int64_t>(std::clamp<std::uint64_t>(burst_bytes, 1, kMaxBurstBytes)) * 8 *
                kNanobitsPerBit),
      tokens_(capacity_),
      header_overhead_(header_overhead),
      last_(start) {
  if (rate_bps == 0) throw std::invalid_argument("the rate must be above 0");
  if (rate_bps > 1'000'000'000'000ull) throw std::invalid_argument("the rate must be at most 1 Tbit/s");
}

std::int64_t Pacer::cost(std::size_t payload_bytes) const {
  return static_cast<std::int64_t>(payload_bytes + header_overhead_) * 8 * kNanobitsPerBit;
}

void Pacer::refill(Clock::time_point now) {
  if (now <= last_) return;
  const auto elapsed = std::chrono::duration_cast<std::chrono::nanoseconds>(now - last_).count();
  last_ = now;
  const auto room = capacity_ - tokens_;
  if (room <= 0) return;
  const auto rate = static_cast<std::int64_t>(rate_bps_);
  // elapsed × rate may overflow for long pauses; the bucket is full long before that.
  tokens_ = elapsed >= room / rate + 1 ? capacity_ : tokens_ + elapsed * rate;
  tokens_ = std::min(tokens_, capacity_);
}

bool Pacer::try_send(std::size_t payload_bytes, Clock::time_point now) {
  refill(now);
  const auto needed = std::min(cost(payload_bytes), capacity_);
  if (tokens_ < needed) return false;
  tokens_ -= cost(payload_bytes);
  return true;
}

std::chrono::nanoseconds Pacer::wait(std::size_t payload_bytes, Clock::time_point now) {
  refill(now);
  const auto needed = std::min(cost(payload_bytes), capacity_);
  if (tokens_ >= needed) return std::chrono::nanoseconds(0);
  const auto rate = static_cast<std::int64_t>(rate_bps_);
  return std::chrono::nanoseconds((needed - tokens_ + rate - 1) / rate);
}

std::uint64_t default_burst_bytes(std::uint64_t rate_bps, std::size_t datagram_wire_bytes) {
  const std::uint64_t four = 4 * static_cast<std::uint64_t>(datagram_wire_bytes);
  const std::uint64_t quarter_ms = rate_bps / 8 / 4000;
  return std::max(four, quarter_ms);
}

}  // namespace meshcast::server
