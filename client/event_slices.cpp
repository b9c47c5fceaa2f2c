#include "client/event_slices.hpp"

#include <algorithm>
#include <iterator>
#include <utility>

namespace meshcast::client {

std::vector<Event> slice_event(Event&& whole, std::size_t per) {
  std::vector<Event> out;
  if (whole.old_vertices.empty() && whole.vertices.size() <= per) {
    out.push_back(std::move(whole));
    return out;
  }
  const auto cut = [&](std::vector<proto::VertexPacket>& packets) {
    for (std::size_t i = 0; i < packets.size(); i += per) {
      Event slice;
      slice.verdict = whole.verdict;
      const auto begin = packets.begin() + static_cast<std::ptrdiff_t>(i);
      const auto end = packets.begin() + static_cast<std::ptrdiff_t>(std::min(packets.size(), i + per));
      slice.vertices.assign(std::make_move_iterator(begin), std::make_move_iterator(end));
      out.push_back(std::move(slice));
    }
  };
  cut(whole.old_vertices);
  Event head;
  head.verdict = whole.verdict;
  head.error = whole.error;
  head.session_changed = whole.session_changed;
  head.base = std::move(whole.base);
  out.push_back(std::move(head));
  cut(whole.vertices);
  out.back().complete = whole.complete;
  return out;
}

}  // namespace meshcast::client
