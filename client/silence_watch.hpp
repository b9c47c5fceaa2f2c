// Notices a broadcast gone quiet: no datagram for `after` since joining (a wrong group or
// interface, a firewall) or since the last one (the server stopped, the network broke),
// and the first datagram after such a silence. Pure: the shell logs what it returns.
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

 private:
  Clock::time_point joined_;
  Clock::duration after_;
  std::optional<Clock::time_point> quiet_since_;  // set while a silence is reported
  Clock::duration last_silence_{};
};

}  // namespace meshcast::client
