// The client's session state machine: datagram bytes in, events out, no I/O and no clock.
// LISTENING -> BASE (fragments across repetitions) -> BUILDING -> COMPLETE, one session at a time.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "client/packet_set.hpp"
#include "common/signing.hpp"
#include "proto/announce.hpp"
#include "proto/base_fragment.hpp"
#include "proto/datagram.hpp"
#include "proto/result.hpp"
#include "proto/types.hpp"
#include "proto/vertex_packet.hpp"

namespace meshcast::client {

enum class SessionState { listening, base, building, complete };
std::string_view to_string(SessionState state);

// What happened to one datagram.
enum class Verdict {
  accepted,       // new information (or an expected announcement repeat)
  duplicate,      // a base fragment or vertex packet this session already holds
  invalid,        // failed framing or decoding, or disagrees with the announcement
  other_session,  // valid, but of a session that is not (yet) the current one
  dropped,        // valid and new, but the early-packet buffer is full; it comes again next cycle
  held,           // kept until its session is adopted (or discarded, then counted as other_session)
  unsigned_datagram,  // well framed but unsigned, and this session verifies
  forged,             // signed, but the signature does not verify with this session's key
};

// The result of pushing one datagram. The shell applies it in field order: insert
// old_vertices into the old model and finish it if session_changed, then build from base,
// then insert vertices.
struct Event {
  Verdict verdict = Verdict::invalid;
  proto::Error error = proto::Error::none;     // why, when verdict == invalid
  // in_turn, on a session change: the old session's early packets still waiting for their
  // turn, so that its final snapshot holds every vertex it received.
  std::vector<proto::VertexPacket> old_vertices;
  bool session_changed = false;                // a new session took over before this datagram applied
  std::optional<proto::BaseMesh> base;         // the base mesh has just been assembled and checked
  std::vector<proto::VertexPacket> vertices;   // to insert now, in order (buffered ones first)
  bool complete = false;                       // every vertex packet of the session is now delivered
};

// When the vertex packets that came before the base mesh are handed out.
enum class EarlyPackets {
  with_base,  // all at once, with the base mesh, in the order they came
  // Each when the broadcast comes round again to where it was sent: a client that tuned in
  // mid-cycle then inserts in the carousel's own order, as one that tuned in at a base mesh
  // does (j = 1: stream order). Packets that came early are the tail of the cycle, the finest
  // vertices, and inserted first they cost quality and time: armadillo x Loop^3 tuned in at
  // half a cycle rebuilds to Hausdorff 1.55% and RMS 0.057% of the diagonal with_base, to
  // 0.73% and 0.011% in_turn, flip for flip as tuned in at the cycle's start (7% fewer flips,
  // 117 folds repaired instead of 759; 77k insertions/s against 72-75k).
  in_turn,
};

struct SessionOptions {
  std::size_t buffer_bytes = 64u << 20;  // cap on packets held before they can be used
  EarlyPackets early = EarlyPackets::with_base;
  // A new session takes over after this many of its datagrams (the first being its
  // announcement) arrive with none of the current session in between, or two of its
  // announcements do: a restarted server wins at once, an interleaved stranger never does.
  // Other strangers in between do not count against it.
  std::uint32_t takeover_datagrams = 32;
  // With a verifier only datagrams signed by its key get past framing; without one the
  // signature trailer of a signed datagram is ignored (the CRC still holds).
  std::shared_ptr<const common::Verifier> verifier;
};

// Counters over the session machine's whole life (all sessions).
struct SessionCounters {
  std::uint64_t packets_received = 0;
  std::uint64_t packets_accepted = 0;
  std::uint64_t packets_duplicate = 0;
  std::uint64_t packets_invalid = 0;
  std::uint64_t packets_inconsistent = 0;   // of packets_invalid: decoded, but disagree with the announcement
  std::uint64_t packets_other_session = 0;
  std::uint64_t packets_buffer_dropped = 0;
  std::uint64_t packets_unsigned = 0;       // dropped by a verifying session: no signature
  std::uint64_t packets_forged = 0;         // dropped by a verifying session: a signature that fails
  std::uint64_t packets_lost_estimate = 0;  // gaps in the cycle position of the current session
  std::uint64_t announces = 0;
  std::uint64_t sessions = 0;               // sessions adopted
  std::uint64_t blob_failures = 0;          // assembled base blobs that failed CRC or decoding
  // The base mesh of the last announcement refused because it alone exceeds buffer_bytes
  // (its ANNOUNCEs count as packets_buffer_dropped); 0 if none was.
  std::uint64_t base_over_buffer = 0;
  std::array<std::uint64_t, 16> invalid_by_error{};  // indexed by proto::Error
};

namespace detail {
struct EarlyPacket {
  std::uint32_t sequence = 0;  // its cycle position
  std::uint32_t due = 0;       // in_turn: positions the broadcast goes on after the base mesh before it comes round
  proto::VertexPacket packet;
};
// One adopted session's collection state (outside Session so std::optional sees it
// complete: clang rejects optional of a nested class with member initializers).
struct SessionProgress {
  std::uint64_t id = 0;
  proto::Announce announce;
  std::vector<std::uint8_t> blob;
  std::vector<bool> have_fragment;
  std::uint32_t fragments_held = 0;
  std::uint32_t fragment_size = 0;      // learnt from the first non-last fragment; all must agree
  std::uint32_t last_offset = 0;        // of the last fragment, once held
  std::uint64_t fragment_mismatches = 0;
  PacketSet have_packet;
  std::uint32_t packets_held = 0;
  std::uint64_t vertices_held = 0;
  std::vector<EarlyPacket> early;  // vertex packets waiting for the base mesh (in_turn: for their turn)
  std::size_t early_released = 0;  // in_turn: early[0, early_released) are handed out, in order of `due`
  std::uint32_t turn_last = 0;     // in_turn: the last cycle position seen since the base mesh
  std::uint64_t turn = 0;          // in_turn: positions the broadcast has gone on since the base mesh
  std::optional<std::uint32_t> last_sequence;
};
struct PendingDatagram {
  std::uint64_t id = 0;
  std::vector<std::uint8_t> bytes;
};
}  // namespace detail

// Collects one broadcast session from datagrams: validates every packet against the
// announcement, assembles the base mesh, and hands out each vertex packet exactly once.
class Session {
 public:
  explicit Session(SessionOptions options = {});

  Event push(std::span<const std::uint8_t> datagram);
  // in_turn: every early packet still waiting for its turn, for a listener that stops before
  // the broadcast comes round to them (meshcast-sim's last cycle). Empty with_base.
  Event release_held();

  SessionState state() const { return state_; }
  std::optional<std::uint64_t> session_id() const;
  const proto::Announce* announce() const { return current_ ? &current_->announce : nullptr; }
  const SessionCounters& counters() const { return counters_; }

  std::uint32_t vertex_packets_received() const;  // distinct, of the current session
  std::uint64_t vertices_received() const;         // in those packets
  std::uint32_t base_fragments_received() const;
  std::size_t buffered_bytes() const { return buffered_bytes_ + pending_bytes_; }
  // All the session holds: buffered_bytes(), the base mesh being collected, the bitmaps of the
  // fragments and packets it has, and the announcements of would-be successors. Constant time:
  // the socket thread takes it at every datagram.
  std::size_t memory_bytes() const;

 private:
  struct Outcome {
    Verdict verdict = Verdict::accepted;
    proto::Error error = proto::Error::none;
    bool inconsistent = false;  // decoded fine but disagrees with the announcement
  };

  // `verified`: a held datagram whose signature was checked when it first arrived.
  Outcome handle(std::span<const std::uint8_t> datagram, Event& event, bool verified = false);
  Outcome handle_current(const proto::Header& header, std::span<const std::uint8_t> payload, Event& event);
  Outcome handle_stranger(std::uint64_t id, const proto::Header& header, std::span<const std::uint8_t> payload,
                          std::span<const std::uint8_t> datagram, Event& event);
  void adopt(std::uint64_t id, const proto::Announce& announce, Event& event);
  Outcome on_announce(std::span<const std::uint8_t> payload);
  Outcome on_base(std::span<const std::uint8_t> payload, std::uint32_t sequence, Event& event);
  Outcome on_vertices(std::span<const std::uint8_t> payload, std::uint32_t sequence, Event& event);
  bool holds_already(const proto::Header& header, std::span<const std::uint8_t> payload) const;
  bool fragment_fits(const proto::BaseFragment& fragment) const;
  bool fragment_held(const proto::BaseFragment& fragment) const;
  Outcome check_vertices(const proto::VertexPacket& packet) const;
  Outcome assemble(std::uint32_t sequence, Event& event);
  void come_round(std::uint32_t sequence, Event& event);
  void release_early(std::uint64_t up_to, std::vector<proto::VertexPacket>& out);
  void reset_fragments();
  void mark(const proto::VertexPacket& packet);
  void finish_if_complete(Event& event);
  bool stash(std::uint64_t id, std::span<const std::uint8_t> datagram);
  void drop_pending();
  void track_sequence(std::uint32_t sequence);
  void count(const Outcome& outcome);

  SessionOptions options_;
  SessionState state_ = SessionState::listening;
  std::optional<detail::SessionProgress> current_;
  std::vector<detail::PendingDatagram> pending_;          // datagrams of a session not yet adopted
  std::size_t pending_bytes_ = 0;
  std::size_t buffered_bytes_ = 0;        // early vertex packets of the current session
  // Would-be successors of the current session, each counting its datagrams since the current
  // one last spoke. Each has a slot of its own, so that a stream of fresh session ids (a
  // forger's) cannot reset a real successor's count; at most kCandidates.
  struct Candidate {
    std::uint64_t id = 0;
    proto::Announce announce;
    std::uint32_t streak = 0, announces = 0;
  };
  static constexpr std::size_t kCandidates = 4;
  void drop_candidate(std::vector<Candidate>::iterator candidate);
  std::vector<Candidate> candidates_;
  SessionCounters counters_;
};

// Checks an announcement's counts against each other and the protocol's caps.
proto::Error check_announce(const proto::Announce& announce);

}  // namespace meshcast::client
