// What the two session fuzzers share: their model (a grid base mesh and pseudo-random
// stream points), the input layout, a list of records [mode u8][length u16 LE][bytes] that
// each become one datagram, and the checks every session must pass after each push.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <set>
#include <span>
#include <string>

#include "client/session.hpp"
#include "proto/types.hpp"
#include "tests/support/grid_base.hpp"

namespace meshcast::fuzzing {

inline void check(bool ok) {
  if (!ok) std::abort();
}

// A side × side grid base mesh and `vertices` pseudo-random stream points, every fourth a
// feature point, in chunks of 40.
inline proto::Stream grid_stream(std::uint32_t side, std::uint32_t vertices, std::uint32_t seed, std::string name) {
  proto::Stream s;
  s.model_name = std::move(name);
  s.box = {{0, 0, 0}, {1, 1, 1}};
  s.chunk_size = 40;
  s.base = meshcast::testing::grid_base(side, seed);
  std::uint32_t state = seed * 2654435761u + 1;
  for (std::uint32_t i = 0; i < vertices; ++i) {
    state = state * 1664525u + 1013904223u;
    s.vertices.push_back({{state >> 16, (state >> 8) & 0xFFFF, 7}, (state & 3) == 0});
  }
  return s;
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

// A vertex packet is handed out at most once per session, never before its base mesh, and
// once its session is over only with the change; the buffer cap holds, each datagram is
// counted once at most, and nothing exceeds the announced counts.
class SessionChecks {
 public:
  void after(const client::Session& session, const client::Event& event, std::size_t buffer_bytes) {
    // The old session's last packets, handed out with the change, go into its model: once
    // each, and only if it had a base mesh.
    check(event.old_vertices.empty() || (event.session_changed && have_base_));
    for (const auto& packet : event.old_vertices) check(delivered_.insert(packet.packet_index).second);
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
      if (session.state() == client::SessionState::complete)
        check(session.vertex_packets_received() == a->vertex_packets);
    }
  }

 private:
  std::set<std::uint32_t> delivered_;
  bool have_base_ = false;
};

}  // namespace meshcast::fuzzing
