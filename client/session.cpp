#include "client/session.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>

#include "proto/base_blob.hpp"
#include "proto/base_fragment.hpp"
#include "proto/crc32c.hpp"
#include "proto/stream_file.hpp"

namespace meshcast::client {
namespace {

using proto::Error;

// What an early vertex packet costs while it waits for the base mesh.
std::size_t packet_cost(const proto::VertexPacket& packet) {
  return sizeof(proto::VertexPacket) + packet.vertices.size() * sizeof(proto::StreamVertex);
}

// What a datagram held for a not-yet-adopted session costs.
std::size_t datagram_cost(std::size_t bytes) { return bytes + 32; }

// Whether a datagram `delta` positions on from the last (mod the cycle) is in fact behind it:
// more than half a cycle on is the same as less than half back. A late datagram, or a second
// sender of the session a little behind the first (a standby, a server started twice), is no
// progress and no loss: read as a gap of almost a cycle, two senders of fandisk had a client
// estimate 23,438 datagrams lost of 1,408 sent.
bool behind(std::uint32_t delta, std::uint32_t cycle) { return 2ull * delta > cycle; }

}  // namespace

std::string_view to_string(SessionState state) {
  switch (state) {
    case SessionState::listening: return "listening";
    case SessionState::base: return "base";
    case SessionState::building: return "building";
    case SessionState::complete: return "complete";
  }
  return "unknown";
}

proto::Error check_announce(const proto::Announce& a) {
  if (a.quant_bits < proto::kMinQuantBits || a.quant_bits > proto::kMaxQuantBits) return Error::bad_quant_bits;
  for (int axis = 0; axis < 3; ++axis) {
    if (!std::isfinite(a.box.min[axis]) || !std::isfinite(a.box.max[axis])) return Error::non_finite;
    if (!(a.box.min[axis] < a.box.max[axis])) return Error::bad_box;
  }
  if (a.base_vertices < 3 || a.base_vertices > proto::kMaxBaseVertices) return Error::count_out_of_range;
  if (a.base_faces < 1 || a.base_faces > proto::kMaxBaseFaces) return Error::count_out_of_range;
  if (a.base_feature_edges > 3ull * a.base_faces) return Error::count_out_of_range;
  if (a.stream_vertices > proto::kMaxStreamVertices) return Error::too_large;
  if (a.stream_vertices > 0) {
    if (a.chunk_size == 0) return Error::count_out_of_range;
    const std::uint64_t chunks = (std::uint64_t{a.stream_vertices} + a.chunk_size - 1) / a.chunk_size;
    if (a.chunks != chunks) return Error::count_out_of_range;
    if (a.vertex_packets < a.chunks || a.vertex_packets > a.stream_vertices) return Error::count_out_of_range;
  } else if (a.chunks != 0 || a.vertex_packets != 0) {
    return Error::count_out_of_range;
  }
  if (a.base_fragments < 1 || a.base_blob_size < a.base_fragments) return Error::count_out_of_range;
  if (a.j < 1) return Error::count_out_of_range;
  const std::uint64_t least = 1ull + a.base_fragments + a.vertex_packets;  // one B and every chunk
  if (a.packets_per_cycle < least) return Error::count_out_of_range;
  return Error::none;
}

Session::Session(SessionOptions options) : options_(options) {}

std::optional<std::uint64_t> Session::session_id() const {
  if (!current_) return std::nullopt;
  return current_->id;
}

std::uint32_t Session::vertex_packets_received() const { return current_ ? current_->packets_held : 0; }
std::uint64_t Session::vertices_received() const { return current_ ? current_->vertices_held : 0; }
std::uint32_t Session::base_fragments_received() const {
  if (!current_) return 0;
  return state_ == SessionState::base ? current_->fragments_held : current_->announce.base_fragments;
}

std::size_t Session::memory_bytes() const {
  std::size_t bytes = buffered_bytes();
  if (current_)
    bytes += current_->blob.capacity() + current_->have_fragment.capacity() / 8 + current_->have_packet.memory_bytes();
  // The would-be successors' announcements (at most kCandidates; their held datagrams are in
  // pending_, counted above).
  bytes += candidates_.capacity() * sizeof(Candidate);
  for (const auto& c : candidates_) bytes += c.announce.model_name.capacity();
  return bytes;
}

Event Session::release_held() {
  Event event;
  event.verdict = Verdict::accepted;
  if (current_ && state_ != SessionState::base) release_early(UINT64_MAX, event.vertices);
  return event;
}

Event Session::push(std::span<const std::uint8_t> datagram) {
  Event event;
  ++counters_.packets_received;
  const Outcome outcome = handle(datagram, event);
  count(outcome);
  event.verdict = outcome.verdict;
  event.error = outcome.error;
  return event;
}

void Session::count(const Outcome& outcome) {
  switch (outcome.verdict) {
    case Verdict::accepted: ++counters_.packets_accepted; break;
    case Verdict::duplicate: ++counters_.packets_duplicate; break;
    case Verdict::other_session: ++counters_.packets_other_session; break;
    case Verdict::dropped: ++counters_.packets_buffer_dropped; break;
    case Verdict::held: break;  // counted when it is replayed or discarded
    case Verdict::unsigned_datagram: ++counters_.packets_unsigned; break;
    case Verdict::forged: ++counters_.packets_forged; break;
    case Verdict::invalid: {
      ++counters_.packets_invalid;
      if (outcome.inconsistent) ++counters_.packets_inconsistent;
      const auto index = static_cast<std::size_t>(outcome.error);
      if (index < counters_.invalid_by_error.size()) ++counters_.invalid_by_error[index];
      break;
    }
  }
}

Session::Outcome Session::handle(std::span<const std::uint8_t> datagram, Event& event, bool verified) {
  auto frame = proto::unframe(datagram);
  if (!frame) return {Verdict::invalid, frame.error()};
  const proto::Header& header = frame->header;
  // After the CRC (cheap, drops noise) and before anything changes: a datagram not signed
  // by the key never touches the session's state. Every cycle after the first brings
  // copies, and a signature check costs about a hundred CRCs: a copy of what the session
  // holds is answered unverified, as the verified path would answer it.
  if (options_.verifier && !verified) {
    if (!frame->is_signed()) return {Verdict::unsigned_datagram};
    if (holds_already(header, frame->payload)) {
      // Taken for the loss estimate unverified, or every copy would count as lost, and for the
      // turn of the early packets: a forger can skew that counter and when held packets (all
      // verified) go out, nothing else.
      track_sequence(header.sequence);
      if (state_ != SessionState::base) come_round(header.sequence, event);
      return {Verdict::duplicate};
    }
    if (!options_.verifier->verify(frame->signed_bytes, frame->signature)) return {Verdict::forged};
  }
  if (current_ && header.session_id == current_->id) {
    // The current session is alive: a would-be successor was a stranger.
    if (!candidates_.empty()) drop_pending();
    return handle_current(header, frame->payload, event);
  }
  return handle_stranger(header.session_id, header, frame->payload, datagram, event);
}

Session::Outcome Session::handle_stranger(std::uint64_t id, const proto::Header& header,
                                          std::span<const std::uint8_t> payload,
                                          std::span<const std::uint8_t> datagram, Event& event) {
  std::optional<proto::Announce> announce;
  if (header.type == proto::PacketType::announce) {
    auto decoded = proto::decode_announce(payload);
    if (!decoded) return {Verdict::invalid, decoded.error()};
    if (auto error = check_announce(*decoded); error != Error::none) return {Verdict::invalid, error, true};
    // Valid, but this client cannot hold its base mesh while it arrives: --buffer's to fix.
    if (decoded->base_blob_size > options_.buffer_bytes) {
      counters_.base_over_buffer = decoded->base_blob_size;
      return {Verdict::dropped};
    }
    if (header.sequence >= decoded->packets_per_cycle) return {Verdict::invalid, Error::index_out_of_range, true};
    announce = std::move(decoded).value();
  }

  if (!current_) {
    // Nothing adopted yet: the first valid announcement wins; what came before it is replayed.
    if (!announce) return stash(id, datagram) ? Outcome{Verdict::held} : Outcome{Verdict::dropped};
    adopt(id, *announce, event);
    return handle_current(header, payload, event);
  }

  auto candidate = std::find_if(candidates_.begin(), candidates_.end(), [&](const auto& c) { return c.id == id; });
  if (candidate == candidates_.end()) {
    if (!announce) return {Verdict::other_session};
    if (candidates_.size() == kCandidates) {
      // Full: the one with the shortest streak goes (the oldest of those), with what it held.
      drop_candidate(std::min_element(candidates_.begin(), candidates_.end(),
                                      [](const auto& l, const auto& r) { return l.streak < r.streak; }));
    }
    candidate = candidates_.insert(candidates_.end(), Candidate{id, std::move(*announce), 0, 0});
    announce.reset();
    ++candidate->announces;
  } else if (announce) {
    ++candidate->announces;
  }
  if (++candidate->streak < options_.takeover_datagrams && candidate->announces < 2) {
    return stash(id, datagram) ? Outcome{Verdict::held} : Outcome{Verdict::dropped};
  }
  // The current session has been silent for a whole streak of the candidate's: a restart.
  event.session_changed = true;
  const proto::Announce adopted = candidate->announce;
  adopt(id, adopted, event);
  return handle_current(header, payload, event);
}

void Session::adopt(std::uint64_t id, const proto::Announce& announce, Event& event) {
  if (current_) {
    // The old session's results are the shell's now. Its early packets go into the old model
    // if it has one (in_turn: those still waiting for their turn), or go.
    event.base.reset();
    event.vertices.clear();
    event.complete = false;
    if (state_ != SessionState::base) release_early(UINT64_MAX, event.old_vertices);
  }
  current_.emplace();
  current_->id = id;
  current_->announce = announce;
  current_->have_fragment.assign(announce.base_fragments, false);
  buffered_bytes_ = 0;
  state_ = SessionState::base;
  ++counters_.sessions;
  candidates_.clear();

  std::vector<detail::PendingDatagram> pending = std::move(pending_);
  pending_.clear();
  pending_bytes_ = 0;
  for (auto& held : pending) {
    if (held.id != id) {
      ++counters_.packets_other_session;
      continue;
    }
    count(handle(held.bytes, event, true));
  }
}

Session::Outcome Session::handle_current(const proto::Header& header, std::span<const std::uint8_t> payload,
                                         Event& event) {
  if (header.sequence >= current_->announce.packets_per_cycle)
    return {Verdict::invalid, Error::index_out_of_range, true};
  // Early packets whose turn has come go before this datagram's own vertices (any datagram of
  // the session says where the broadcast is; a broken one can only move when they go out).
  if (state_ != SessionState::base) come_round(header.sequence, event);
  Outcome outcome;
  switch (header.type) {
    case proto::PacketType::announce: outcome = on_announce(payload); break;
    case proto::PacketType::base: outcome = on_base(payload, header.sequence, event); break;
    case proto::PacketType::vertices: outcome = on_vertices(payload, header.sequence, event); break;
    default: return {Verdict::invalid, Error::bad_type};
  }
  if (outcome.verdict != Verdict::invalid) track_sequence(header.sequence);
  return outcome;
}

// Whether handle_current would call this datagram a duplicate, found without changing
// anything. Never while a would-be successor waits: each datagram of the current session
// cancels that takeover (handle), so it must be verified.
bool Session::holds_already(const proto::Header& header, std::span<const std::uint8_t> payload) const {
  if (!current_ || header.session_id != current_->id || !candidates_.empty()) return false;
  if (header.sequence >= current_->announce.packets_per_cycle) return false;
  if (header.type == proto::PacketType::base) {
    const auto fragment = proto::decode_base_fragment(payload);
    return fragment && fragment_fits(*fragment) && fragment_held(*fragment);
  }
  if (header.type == proto::PacketType::vertices) {
    const auto packet = proto::decode_vertex_packet(payload);
    return packet && check_vertices(*packet).verdict == Verdict::duplicate;
  }
  return false;
}

// The broadcast has come round to `sequence`: the early packets sent at or before it (counted
// from the base mesh) have their turn. A datagram a little behind the last is late, not a
// cycle ahead.
void Session::come_round(std::uint32_t sequence, Event& event) {
  detail::SessionProgress& c = *current_;
  if (c.early_released == c.early.size()) return;
  const std::uint32_t cycle = c.announce.packets_per_cycle;
  const std::uint32_t delta = (sequence + cycle - c.turn_last) % cycle;
  if (behind(delta, cycle)) return;
  c.turn += delta;
  c.turn_last = sequence;
  release_early(c.turn, event.vertices);
}

// Hands out the early packets due at most `up_to` positions after the base mesh, in turn.
void Session::release_early(std::uint64_t up_to, std::vector<proto::VertexPacket>& out) {
  detail::SessionProgress& c = *current_;
  for (; c.early_released < c.early.size() && c.early[c.early_released].due <= up_to; ++c.early_released) {
    auto& packet = c.early[c.early_released].packet;
    buffered_bytes_ -= packet_cost(packet);
    out.push_back(std::move(packet));
  }
  if (c.early_released == c.early.size()) {
    std::vector<detail::EarlyPacket>().swap(c.early);
    c.early_released = 0;
  }
}

void Session::track_sequence(std::uint32_t sequence) {
  const std::uint32_t cycle = current_->announce.packets_per_cycle;
  auto& last = current_->last_sequence;
  if (last) {
    const std::uint32_t delta = (sequence + cycle - *last) % cycle;
    if (delta == 0) return;                                   // a copy of the previous datagram
    if (behind(delta, cycle)) return;
    counters_.packets_lost_estimate += delta - 1;
  }
  last = sequence;
}

Session::Outcome Session::on_announce(std::span<const std::uint8_t> payload) {
  auto decoded = proto::decode_announce(payload);
  if (!decoded) return {Verdict::invalid, decoded.error()};
  ++counters_.announces;
  // One session, one announcement: a different one under the same id is forged or broken.
  if (!(*decoded == current_->announce)) return {Verdict::invalid, Error::count_out_of_range, true};
  return {Verdict::accepted};
}

Session::Outcome Session::on_base(std::span<const std::uint8_t> payload, std::uint32_t sequence, Event& event) {
  auto decoded = proto::decode_base_fragment(payload);
  if (!decoded) return {Verdict::invalid, decoded.error()};
  const proto::BaseFragment& f = *decoded;
  detail::SessionProgress& c = *current_;
  if (!fragment_fits(f)) {
    // A forged fragment that fixed the wrong size would shut out the real ones: after
    // many disagreements, forget what was collected and start again.
    if (state_ == SessionState::base && ++c.fragment_mismatches > 2ull * c.announce.base_fragments + 8) {
      reset_fragments();
    }
    return Outcome{Verdict::invalid, Error::index_out_of_range, true};
  }
  if (fragment_held(f)) return {Verdict::duplicate};
  const std::uint32_t last = f.count - 1;
  if (f.index < last && c.fragment_size == 0) {
    c.fragment_size = static_cast<std::uint32_t>(f.bytes.size());
    // A last fragment taken before the size was known must agree with it now.
    if (c.have_fragment[last] && std::uint64_t{c.fragment_size} * last != c.last_offset) {
      c.have_fragment[last] = false;
      --c.fragments_held;
    }
  }
  if (f.index == last) c.last_offset = f.offset;
  if (c.blob.empty()) c.blob.assign(c.announce.base_blob_size, 0);
  std::copy(f.bytes.begin(), f.bytes.end(), c.blob.begin() + f.offset);
  c.have_fragment[f.index] = true;
  if (++c.fragments_held < f.count) return {Verdict::accepted};
  return assemble(sequence, event);
}

// Whether f has the announced layout and agrees with the fragments held.
bool Session::fragment_fits(const proto::BaseFragment& f) const {
  const detail::SessionProgress& c = *current_;
  const proto::Announce& a = c.announce;
  if (f.count != a.base_fragments || f.blob_size != a.base_blob_size || f.index >= f.count) return false;
  const std::uint64_t size = f.bytes.size();
  if (size == 0 || f.offset + size > f.blob_size) return false;
  // Fragments are cut at one fixed size, which every fragment but the last shows by
  // its own length; the last one is checked against it once it is known.
  const std::uint32_t last = f.count - 1;
  if (f.index < last) {
    return std::uint64_t{f.index} * size == f.offset && (c.fragment_size == 0 || c.fragment_size == size);
  }
  if (f.offset + size != f.blob_size) return false;
  if (f.count == 1 && f.offset != 0) return false;
  if (f.count > 1 && (f.offset % last != 0 || size > f.offset / last)) return false;
  return c.fragment_size == 0 || std::uint64_t{c.fragment_size} * last == f.offset;
}

// Every fragment counts as held once the base mesh is built.
bool Session::fragment_held(const proto::BaseFragment& f) const {
  return state_ != SessionState::base || current_->have_fragment[f.index];
}

Session::Outcome Session::assemble(std::uint32_t sequence, Event& event) {
  detail::SessionProgress& c = *current_;
  const proto::Announce& a = c.announce;
  Outcome failure{Verdict::invalid, Error::bad_crc, true};
  if (proto::crc32c(c.blob) == a.base_blob_crc) {
    auto base = proto::decode_base_blob(c.blob, a.quant_bits);
    if (base && base->positions.size() == a.base_vertices && base->faces.size() == a.base_faces &&
        base->feature_edges.size() == a.base_feature_edges) {
      event.base = std::move(base).value();
      state_ = SessionState::building;
      std::vector<std::uint8_t>().swap(c.blob);
      if (options_.early == EarlyPackets::in_turn) {
        // Each is due when the broadcast, going on from here, comes round to where it was sent.
        for (auto& e : c.early) e.due = (e.sequence + a.packets_per_cycle - sequence) % a.packets_per_cycle;
        std::stable_sort(c.early.begin(), c.early.end(), [](const auto& l, const auto& r) { return l.due < r.due; });
        c.turn_last = sequence;
        c.turn = 0;
      } else {
        release_early(UINT64_MAX, event.vertices);  // due 0 each: all now, in the order they came
      }
      finish_if_complete(event);
      return {Verdict::accepted};
    }
    failure.error = base ? Error::count_out_of_range : base.error();
  }
  // Some fragment was corrupt in a way its own CRC could not show: start collecting again.
  ++counters_.blob_failures;
  reset_fragments();
  return failure;
}

void Session::reset_fragments() {
  detail::SessionProgress& c = *current_;
  c.have_fragment.assign(c.announce.base_fragments, false);
  c.fragments_held = 0;
  c.fragment_size = 0;
  c.fragment_mismatches = 0;
}

Session::Outcome Session::on_vertices(std::span<const std::uint8_t> payload, std::uint32_t sequence, Event& event) {
  auto decoded = proto::decode_vertex_packet(payload);
  if (!decoded) return {Verdict::invalid, decoded.error()};
  const proto::VertexPacket& p = *decoded;
  if (const Outcome checked = check_vertices(p); checked.verdict != Verdict::accepted) return checked;
  detail::SessionProgress& c = *current_;
  if (state_ == SessionState::base) {
    const std::size_t cost = packet_cost(p);
    if (buffered_bytes() + c.blob.capacity() + cost > options_.buffer_bytes) return {Verdict::dropped};
    mark(p);
    buffered_bytes_ += cost;
    c.early.push_back({sequence, 0, std::move(decoded).value()});
    return {Verdict::accepted};
  }
  mark(p);
  event.vertices.push_back(std::move(decoded).value());
  finish_if_complete(event);
  return {Verdict::accepted};
}

// The packet against the announcement: invalid, a duplicate, or new (accepted).
Session::Outcome Session::check_vertices(const proto::VertexPacket& p) const {
  const detail::SessionProgress& c = *current_;
  const proto::Announce& a = c.announce;
  const Outcome mismatch{Verdict::invalid, Error::index_out_of_range, true};
  if (p.quant_bits != a.quant_bits) return {Verdict::invalid, Error::bad_quant_bits, true};
  if (p.vertices.empty()) return {Verdict::invalid, Error::count_out_of_range, true};
  if (p.packet_index >= a.vertex_packets || p.chunk_index >= a.chunks) return mismatch;
  const std::uint64_t end = std::uint64_t{p.first_rank} + p.vertices.size();
  if (end > a.stream_vertices) return mismatch;
  // A packet never straddles two chunks.
  if (p.first_rank / a.chunk_size != p.chunk_index || (end - 1) / a.chunk_size != p.chunk_index) return mismatch;
  if (c.have_packet.contains(p.packet_index)) return {Verdict::duplicate};
  return {Verdict::accepted};
}

void Session::mark(const proto::VertexPacket& packet) {
  detail::SessionProgress& c = *current_;
  c.have_packet.insert(packet.packet_index);
  ++c.packets_held;
  c.vertices_held += packet.vertices.size();
}

// Complete once every packet is held; early ones still waiting for their turn (in_turn)
// come after this datagram's own, as they would have in the broadcast.
void Session::finish_if_complete(Event& event) {
  if (state_ == SessionState::building && current_->packets_held == current_->announce.vertex_packets) {
    release_early(UINT64_MAX, event.vertices);
    state_ = SessionState::complete;
    event.complete = true;
  }
}

bool Session::stash(std::uint64_t id, std::span<const std::uint8_t> datagram) {
  const std::size_t cost = datagram_cost(datagram.size());
  const std::size_t blob = current_ ? current_->blob.capacity() : 0;
  if (buffered_bytes() + blob + cost > options_.buffer_bytes) return false;
  pending_.push_back({id, std::vector<std::uint8_t>(datagram.begin(), datagram.end())});
  pending_bytes_ += cost;
  return true;
}

void Session::drop_pending() {
  counters_.packets_other_session += pending_.size();
  pending_.clear();
  pending_bytes_ = 0;
  candidates_.clear();
}

void Session::drop_candidate(std::vector<Candidate>::iterator candidate) {
  const std::uint64_t id = candidate->id;
  candidates_.erase(candidate);
  std::erase_if(pending_, [&](const detail::PendingDatagram& held) {
    if (held.id != id) return false;
    ++counters_.packets_other_session;
    pending_bytes_ -= datagram_cost(held.bytes.size());
    return true;
  });
}

}  // namespace meshcast::client
