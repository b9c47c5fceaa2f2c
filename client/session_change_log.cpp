#include "client/session_change_log.hpp"

#include <spdlog/spdlog.h>

namespace meshcast::client {

void SessionChangeLog::changed(const std::string& model, Clock::time_point now) {
  tick(now);
  if (!minute_) minute_ = now;
  if (++in_minute_ <= kPerMinute) {
    spdlog::info("session changed to {}", model);
    return;
  }
  if (unlogged_++ == 0)
    spdlog::warn("session changed to {}: more than {} changes in a minute; several servers on one group, or "
                 "forged announcements (--verify-key keeps those out)? The status counts them all (sessions)",
                 model, kPerMinute);
}

void SessionChangeLog::tick(Clock::time_point now) {
  if (minute_ && now - *minute_ >= std::chrono::minutes(1)) close_minute("in that minute");
}

void SessionChangeLog::flush(Clock::time_point now) {
  if (!minute_) return;
  const auto seconds = std::chrono::duration_cast<std::chrono::seconds>(now - *minute_).count();
  close_minute(fmt::format("in the last {} s", seconds));
}

void SessionChangeLog::close_minute(std::string_view when) {
  if (unlogged_ > 0) spdlog::info("{} more session changes {}, not logged one by one", unlogged_, when);
  minute_.reset();
  in_minute_ = 0;
  unlogged_ = 0;
}

}  // namespace meshcast::client
