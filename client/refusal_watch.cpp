#include "client/refusal_watch.hpp"

#include <cstdint>

#include <spdlog/fmt/fmt.h>

namespace meshcast::client {
namespace {

std::uint64_t refused(const SessionCounters& c) {
  return c.packets_invalid + c.packets_unsigned + c.packets_forged + c.packets_buffer_dropped;
}

// Each kind of refusal since `before`, with what usually causes it.
std::string causes(const SessionCounters& now, const SessionCounters& before) {
  std::string out;
  auto add = [&](std::uint64_t n, const std::string& why) {
    if (n > 0) out += fmt::format("{}{} {}", out.empty() ? "" : "; ", n, why);
  };
  add(now.packets_forged - before.packets_forged,
      "forged (their signature fails with --verify-key: is it the server's public key?)");
  add(now.packets_unsigned - before.packets_unsigned,
      "unsigned (a sender on the group does not sign: give the server --sign-key, or drop --verify-key here)");
  add(now.packets_buffer_dropped - before.packets_buffer_dropped,
      now.base_over_buffer > 0
          ? fmt::format("over --buffer (the base mesh alone is {} bytes: raise --buffer)", now.base_over_buffer)
          : std::string("over --buffer (raise --buffer)"));
  const std::uint64_t invalid = now.packets_invalid - before.packets_invalid;
  if (invalid > 0) {
    auto since = [&](std::size_t e) { return now.invalid_by_error[e] - before.invalid_by_error[e]; };
    std::size_t most = 0;
    for (std::size_t e = 1; e < now.invalid_by_error.size(); ++e)
      if (since(e) > since(most)) most = e;
    const auto error = static_cast<proto::Error>(most);
    const char* hint = error == proto::Error::bad_version ? ": a server of another meshcast version?"
                       : error == proto::Error::bad_magic ? ": another application's datagrams on the group?"
                                                          : "";
    add(invalid, fmt::format("invalid (mostly {}{})", proto::to_string(error), hint));
  }
  return out;
}

}  // namespace

std::optional<std::string> RefusalWatch::update(SessionState state, const SessionCounters& counters,
                                                Clock::time_point now) {
  if (state != SessionState::listening) {
    since_.reset();
    warned_at_.reset();
    counted_ = counters;
    return std::nullopt;
  }
  const bool new_refusals = refused(counters) > refused(counted_);
  if (!since_) {
    if (new_refusals)
      since_ = now;  // counted_ stays as it was before them, so that the warning counts them
    else
      counted_ = counters;
    return std::nullopt;
  }
  if (!new_refusals || now - *since_ < after_ || (warned_at_ && now - *warned_at_ < every_)) return std::nullopt;
  std::string line = fmt::format("datagrams refused for {:.0f} s, and no session yet: {}",
                                 std::chrono::duration<double>(now - *since_).count(), causes(counters, counted_));
  counted_ = counters;
  warned_at_ = now;
  return line;
}

}  // namespace meshcast::client
