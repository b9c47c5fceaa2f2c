#include "client/intake.hpp"

#include <spdlog/spdlog.h>

namespace meshcast::client {

void Intake::on_datagram(std::span<const std::uint8_t> datagram) {
  const auto now = std::chrono::steady_clock::now();
  if (queue_.full()) {
    std::lock_guard lock(mutex_);
    ++view_.queue_drops;
    if (!view_.first_packet) view_.first_packet = now;
    view_.last_packet = now;
    return;
  }
  auto event = session_.push(datagram);
  if (event.verdict == Verdict::invalid) {
    spdlog::debug("invalid datagram ({} bytes): {}", datagram.size(), proto::to_string(event.error));
  }
  if (event.verdict == Verdict::unsigned_datagram || event.verdict == Verdict::forged) {
    spdlog::debug("{} datagram ({} bytes) dropped", event.verdict == Verdict::forged ? "forged" : "unsigned",
                  datagram.size());
  }
  const bool useful = event.session_changed || event.base || !event.vertices.empty() || event.complete;
  if (useful) {
    Work work{std::move(event), std::nullopt};
    if (work.event.base || work.event.session_changed) work.announce = *session_.announce();
    queue_.try_push(std::move(work));  // room was checked; this thread is the only producer
  }
  update_view(now);
}

void Intake::update_view(std::chrono::steady_clock::time_point now) {
  std::lock_guard lock(mutex_);
  if (!view_.first_packet) view_.first_packet = now;
  view_.last_packet = now;
  view_.counters = session_.counters();
  view_.state = session_.state();
  view_.vertices_received = session_.vertices_received();
  if (view_.id != session_.session_id()) {
    view_.id = session_.session_id();
    const auto* a = session_.announce();
    view_.model = a ? a->model_name : std::string();
    view_.vertices_total = a ? a->stream_vertices : 0;
  }
}

SessionView Intake::view() const {
  std::lock_guard lock(mutex_);
  return view_;
}

}  // namespace meshcast::client
