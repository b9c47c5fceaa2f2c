#include "client/silence_watch.hpp"

#include <algorithm>

namespace meshcast::client {

SilenceWatch::Change SilenceWatch::update(std::optional<Clock::time_point> last, Clock::time_point now) {
  const Clock::time_point since = last ? *last : joined_;
  if (quiet_since_) {
    if (since <= *quiet_since_) return Change::none;
    last_silence_ = since - *quiet_since_;
    quiet_since_.reset();
    return Change::heard_again;
  }
  if (now - since < after_) return Change::none;
  quiet_since_ = since;
  return last ? Change::went_quiet : Change::never_heard;
}

unsigned SilenceWatch::rejoin_due(std::optional<Clock::time_point> last, Clock::time_point now,
                                  Clock::duration first) {
  const Clock::time_point heard = last ? *last : joined_;
  if (rejoined_at_ && heard > *rejoined_at_) rejoins_ = 0;  // a datagram since the last rejoin
  const Clock::time_point quiet_from = rejoins_ > 0 ? *rejoined_at_ : heard;
  Clock::duration wait = std::min(first, after_);
  for (unsigned i = 0; i < rejoins_ && wait < after_; ++i) wait = std::min(2 * wait, after_);
  if (now - quiet_from < wait) return 0;
  rejoined_at_ = now;
  return ++rejoins_;
}

}  // namespace meshcast::client
