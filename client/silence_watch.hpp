// Notices a broadcast gone quiet: no datagram for `after` since joining (a wrong group or
// interface, a firewall) or since the last one (the server stopped, the network broke),
// and the first datagram after such a silence; and when to join anew while it lasts. Pure:
// the shell logs and rejoins as it says.
#pragma once

#include <chrono>
#include <optional>

namespace meshcast::client {

class SilenceWatch {
 public:
  using Clock = std::chrono::steady_clock;
  enum class Change { none, never_heard, went_quiet, heard_again };

  SilenceWatch(Clock::time_point joined, Clock::duration after) : joined_(joined), after_(after) {}

  // `last`: when the last datagram came, if one has. Each silence is reported once, and
  // its end once.
  Change update(std::optional<Clock::time_point> last, Clock::time_point now);
  // The silence that heard_again ended: from the datagram before it (or joining) to the one after.
  Clock::duration last_silence() const { return last_silence_; }
  // While a silence lasts, whether to join the group anew: 1 once it has lasted `first`, then
  // 2, 3, ... each after twice the wait before it, at most `after` (5, 10, 20, 30, 30 s, ...);
  // 0 when not due. A datagram starts the count again.
  unsigned rejoin_due(std::optional<Clock::time_point> last, Clock::time_point now, Clock::duration first);

 private:
  Clock::time_point joined_;
  Clock::duration after_;
  std::optional<Clock::time_point> rejoined_at_;
  unsigned rejoins_ = 0;                          // in the current silence
  std::optional<Clock::time_point> quiet_since_;  // set while a silence is reported
  Clock::duration last_silence_{};
};

}  // namespace meshcast::client
