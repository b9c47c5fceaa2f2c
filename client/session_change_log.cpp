#include "client/session_change_log.hpp"

#include <spdlog/spdlog.h>

namespace meshcast::client {

void SessionChangeLog::changed(const std::string& model, Clock::time_point now) {
  if (!minute_ || now - *minute_ >= std::chrono::minutes(1)) {
    if (unlogged_ > 0) spdlog::info("{} more session changes in that minute, not logged one by one", unlogged_);
    minute_ = now;
    in_minute_ = 0;
    unlogged_ = 0;
  }
  if (++in_minute_ <= kPerMinute) {
    spdlog::info("session changed to {}", model);
    return;
  }
  if (unlogged_++ == 0)
    spdlog::warn("session changed to {}: more than {} changes in a minute; several servers on one group, or "
                 "forged announcements (--verify-key keeps those out)? The status counts them all (sessions)",
                 model, kPerMinute);
}

}  // namespace meshcast::client
