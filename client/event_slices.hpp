// An event cut into small ones, so that a shell serves its signals, status and watchdog
// between slices however many vertex packets the session hands out at once.
#pragma once

#include <cstddef>
#include <vector>

#include "client/session.hpp"

namespace meshcast::client {

// Events of at most `per` vertex packets each (per >= 1) that, applied in order, do what
// `whole` does: the old session's old_vertices as plain vertex events (into the old model),
// then one with the session change and the base mesh and no vertices (so that the shell
// can snapshot the old model, then the bare base), then the vertices, `complete` on the
// last. An event with no old_vertices and at most `per` vertex packets stays whole.
std::vector<Event> slice_event(Event&& whole, std::size_t per);

}  // namespace meshcast::client
