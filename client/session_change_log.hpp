// The log lines of session changes: each one at info, up to a few a minute. More is not a
// server restarting but several servers on one group, or forged announcements taking the
// client over (22,505 lines in 15 s in a QA run): then one warning, and a count a minute.
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace meshcast::client {

class SessionChangeLog {
 public:
  using Clock = std::chrono::steady_clock;
  static constexpr unsigned kPerMinute = 10;

  // A change to the session of `model`, at `now`.
  void changed(const std::string& model, Clock::time_point now = Clock::now());
  // Called now and then: a minute that is over logs its count, though no change came after it.
  void tick(Clock::time_point now = Clock::now());
  // At exit: the count of the minute not yet over.
  void flush(Clock::time_point now = Clock::now());

 private:
  void close_minute(std::string_view when);

  std::optional<Clock::time_point> minute_;  // start of the current minute's count
  unsigned in_minute_ = 0;
  std::uint64_t unlogged_ = 0;  // changes of the current minute past kPerMinute
};

}  // namespace meshcast::client
