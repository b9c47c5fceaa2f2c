// Notices datagrams whose signature fails with --verify-key, in any state: a flood of forgeries
// is otherwise only a counter in the status, or "falling behind" once checking them leaves the
// socket thread behind the kernel. One warning with the count, then at most one per interval
// while they come. Pure: the shell logs.
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

namespace meshcast::client {

class ForgeryWatch {
 public:
  using Clock = std::chrono::steady_clock;

  // Counts from `start` (the join); warns at most every `every`.
  ForgeryWatch(Clock::time_point start, Clock::duration every) : counted_at_(start), every_(every) {}

  // The warning due now, if any, with the forgeries since the last one; `forged` is the
  // running total (SessionCounters::packets_forged).
  std::optional<std::string> update(std::uint64_t forged, Clock::time_point now);

 private:
  Clock::time_point counted_at_;                // since when forged - counted_ have come
  Clock::duration every_;
  std::optional<Clock::time_point> warned_at_;  // the last warning
  std::uint64_t counted_ = 0;                   // the total as of counted_at_
};

}  // namespace meshcast::client
