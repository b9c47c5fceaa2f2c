#include "common/repeated_failure.hpp"

#include <utility>

#include <spdlog/spdlog.h>

namespace meshcast::common {

RepeatedFailure::RepeatedFailure(std::string what, std::string recovered, Clock::duration every)
    : what_(std::move(what)), recovered_(std::move(recovered)), every_(every) {}

void RepeatedFailure::failed(std::string_view why, Clock::time_point now) {
  ++failures_;
  if (warned_at_ && now - *warned_at_ < every_) {
    ++unlogged_;
    return;
  }
  if (warned_at_)
    spdlog::warn("{}: {} (still failing: {} more since the last warning)", what_, why, unlogged_ + 1);
  else
    spdlog::warn("{}: {}", what_, why);
  warned_at_ = now;
  unlogged_ = 0;
}

void RepeatedFailure::succeeded() {
  if (!warned_at_) return;
  spdlog::info("{}: {} after {} failure{}", what_, recovered_, failures_, failures_ == 1 ? "" : "s");
  warned_at_.reset();
  unlogged_ = failures_ = 0;
}

}  // namespace meshcast::common
