#include "client/intake.hpp"

#include <spdlog/spdlog.h>

namespace meshcast::client {

std::size_t memory_bytes(const Work& work) {
  std::size_t bytes = sizeof(Work);
  for (const auto* packets : {&work.event.vertices, &work.event.old_vertices})
    for (const auto& packet : *packets)
      bytes += sizeof(packet) + packet.vertices.capacity() * sizeof(proto::StreamVertex);
  if (const auto& base = work.event.base) {
    bytes += base->positions.capacity() * sizeof(proto::QuantizedPoint) + base->faces.capacity() * sizeof(proto::Face) +
             base->feature_edges.capacity() * sizeof(proto::Edge) + base->feature_vertex.capacity() / 8;
  }
  return bytes;
}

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
    const auto bytes = memory_bytes(work);
    queue_.try_push(std::move(work), bytes);  // room was checked; this thread is the only producer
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
  view_.session_bytes = session_.memory_bytes();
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
