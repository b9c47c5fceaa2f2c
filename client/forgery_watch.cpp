#include "client/forgery_watch.hpp"

#include <spdlog/fmt/fmt.h>

namespace meshcast::client {
namespace {

// "25 ms" at the first status rewrite after joining, "60 s" a minute on.
std::string interval_text(ForgeryWatch::Clock::duration d) {
  if (d < std::chrono::seconds(1))
    return fmt::format("{} ms", std::chrono::duration_cast<std::chrono::milliseconds>(d).count());
  return fmt::format("{:.0f} s", std::chrono::duration<double>(d).count());
}

}  // namespace

std::optional<std::string> ForgeryWatch::update(std::uint64_t forged, Clock::time_point now) {
  if (forged == counted_) {
    counted_at_ = now;  // none since: the next warning's interval starts here, not at the last one
    return std::nullopt;
  }
  if (warned_at_ && now - *warned_at_ < every_) return std::nullopt;
  const std::uint64_t n = forged - counted_;
  std::string line = fmt::format(
      "{} datagram{} failed signature verification in the last {}, and {} dropped: someone on the group sends "
      "forgeries, or a server signs with another key than --verify-key's",
      n, n == 1 ? "" : "s", interval_text(now - counted_at_), n == 1 ? "was" : "were");
  counted_ = forged;
  counted_at_ = now;
  warned_at_ = now;
  return line;
}

}  // namespace meshcast::client
