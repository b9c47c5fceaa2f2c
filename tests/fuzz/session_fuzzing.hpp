// What the two session fuzzers share: the input layout, a list of records
// [mode u8][length u16 LE][bytes] that each become one datagram, and the checks every
// session must pass after each push.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <set>
#include <span>

#include "client/session.hpp"

namespace meshcast::fuzzing {

inline void check(bool ok) {
  if (!ok) std::abort();
}

// Calls visit(mode, bytes) for each record; a record's length is cut at the input's end.
template <typename Visit>
void for_each_record(const std::uint8_t* data, std::size_t size, Visit&& visit) {
  std::size_t pos = 0;
  while (pos + 3 <= size) {
    const std::uint8_t mode = data[pos];
    const std::size_t length = std::min<std::size_t>(data[pos + 1] | (data[pos + 2] << 8), size - pos - 3);
    visit(mode, std::span(data + pos + 3, length));
    pos += 3 + length;
  }
}

// A vertex packet is handed out at most once per session and never before its base mesh,
// the buffer cap holds, each datagram is counted once at most, and nothing exceeds the
// announced counts.
class SessionChecks {
 public:
  void after(const client::Session& session, const client::Event& event, std::size_t buffer_bytes) {
    if (event.session_changed) {
      delivered_.clear();
      have_base_ = false;
    }
    if (event.base) have_base_ = true;
    check(event.vertices.empty() || have_base_);
    for (const auto& packet : event.vertices) check(delivered_.insert(packet.packet_index).second);
    check(session.buffered_bytes() <= buffer_bytes);
    const auto& k = session.counters();
    // At once, or when a held datagram is replayed or discarded.
    check(k.packets_accepted + k.packets_duplicate + k.packets_invalid + k.packets_other_session +
              k.packets_buffer_dropped + k.packets_unsigned + k.packets_forged <=
          k.packets_received);
    if (const auto* a = session.announce()) {
      check(session.vertex_packets_received() <= a->vertex_packets);
      check(session.vertices_received() <= a->stream_vertices);
      if (session.state() == client::SessionState::complete) check(session.vertex_packets_received() == a->vertex_packets);
    }
  }

 private:
  std::set<std::uint32_t> delivered_;
  bool have_base_ = false;
};

}  // namespace meshcast::fuzzing
