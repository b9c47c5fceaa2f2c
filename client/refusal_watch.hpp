// Notices datagrams that come but that no session can be built from: a wrong --verify-key,
// a server that does not sign, a --buffer smaller than the base mesh, another protocol
// version. Each leaves the client listening with only counters rising, so once that has
// lasted a while it is worth a warning that says which and what to check. Pure: the shell logs.
#pragma once

#include <chrono>
#include <optional>
#include <string>

#include "client/session.hpp"

namespace meshcast::client {

class RefusalWatch {
 public:
  using Clock = std::chrono::steady_clock;

  // Warns once datagrams have been refused for `after` with no session adopted, then at most
  // every `every` while it lasts.
  RefusalWatch(Clock::duration after, Clock::duration every) : after_(after), every_(every) {}

  // The warning due now, if any, with what was refused since the last one.
  std::optional<std::string> update(SessionState state, const SessionCounters& counters, Clock::time_point now);

 private:
  Clock::duration after_, every_;
  std::optional<Clock::time_point> since_;      // the first refusal while listening
  std::optional<Clock::time_point> warned_at_;  // the last warning of this stretch
  SessionCounters counted_;                     // as of since_ or the last warning
};

}  // namespace meshcast::client
