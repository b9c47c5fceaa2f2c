#include "client/silence_watch.hpp"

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

}  // namespace meshcast::client
