// A failure that repeats at every attempt (a status file on a full disk, datagrams the network
// refuses while an interface is down) is logged when it starts, then at most once per
// `every`, and once when it ends: not once per attempt, and not only at debug level.
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace meshcast::common {

class RepeatedFailure {
 public:
  using Clock = std::chrono::steady_clock;

  // what: the subject of the log lines ("status", "[main] send"); recovered: what the line
  // says when it works again ("written again").
  RepeatedFailure(std::string what, std::string recovered, Clock::duration every);

  // One failed attempt, and why: a warning if it is the first, or `every` has passed.
  void failed(std::string_view why, Clock::time_point now = Clock::now());
  // One attempt that worked: an info line if it ends a failure ("written again after 12 failures").
  void succeeded();
  bool failing() const { return warned_at_.has_value(); }

 private:
  std::string what_, recovered_;
  Clock::duration every_;
  std::optional<Clock::time_point> warned_at_;  // set while failing
  std::uint64_t unlogged_ = 0;                  // failures since the last warning
  std::uint64_t failures_ = 0;                  // since the failure started
};

}  // namespace meshcast::common
