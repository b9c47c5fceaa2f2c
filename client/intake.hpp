// The socket thread's half of meshcast-client: every datagram goes through the session at
// once, so copies and garbage cost nothing downstream; only new information is queued for
// the rebuild thread (client/rebuild_thread.hpp).
#pragma once

#include <chrono>
#include <cstdint>
#include <mutex>
#include <optional>
#include <span>
#include <string>

#include "client/bounded_queue.hpp"
#include "client/session.hpp"
#include "proto/announce.hpp"

namespace meshcast::client {

// One unit of work for the rebuild thread: an event worth applying, with the announcement
// when the event needs it (a new base mesh or a new session).
struct Work {
  Event event;
  std::optional<proto::Announce> announce;
};
using WorkQueue = BoundedQueue<Work>;

// The memory a queued Work holds (its decoded vertices and base mesh), for the queue's byte cap.
std::size_t memory_bytes(const Work& work);

// What the status needs from the socket thread's session, copied under a lock.
struct SessionView {
  SessionCounters counters;
  SessionState state = SessionState::listening;
  std::optional<std::uint64_t> id;
  std::string model;
  std::uint64_t vertices_received = 0;
  std::uint64_t vertices_total = 0;
  std::optional<std::chrono::steady_clock::time_point> first_packet, last_packet;
  std::uint64_t queue_drops = 0;
  std::size_t session_bytes = 0;  // Session::memory_bytes()
};

// When the queue is full the datagram is dropped before the session sees it, so it is not
// marked as seen and its next copy is taken.
class Intake {
 public:
  Intake(const SessionOptions& options, WorkQueue& queue) : session_(options), queue_(queue) {}

  // On the socket thread, for each datagram read.
  void on_datagram(std::span<const std::uint8_t> datagram);

  // From any thread.
  SessionView view() const;

 private:
  void update_view(std::chrono::steady_clock::time_point now);

  Session session_;
  WorkQueue& queue_;
  mutable std::mutex mutex_;
  SessionView view_;
};

}  // namespace meshcast::client
