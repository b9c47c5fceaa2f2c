// Guards the client session state machine: tune-in, repetition, buffering, duplicates, session change, bad input.
#include "client/session.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>

#include "proto/announce.hpp"
#include "proto/base_blob.hpp"
#include "proto/base_fragment.hpp"
#include "proto/crc32c.hpp"
#include "proto/datagram.hpp"
#include "proto/packetizer.hpp"
#include "proto/vertex_packet.hpp"
#include "tests/support/grid_base.hpp"

namespace meshcast::client {
namespace {

using Datagram = std::vector<std::uint8_t>;

// A grid base mesh big enough to need several BASE fragments at 512-byte packets.
proto::Stream make_stream(std::uint32_t side, std::uint32_t stream_vertices, std::uint32_t chunk_size,
                          std::uint32_t seed, const std::string& name = "grid") {
  proto::Stream s;
  s.model_name = name;
  s.box = {{0, 0, 0}, {1, 1, 1}};
  s.quant_bits = 16;
  s.chunk_size = chunk_size;
  s.base = meshcast::testing::grid_base(side);
  // The row y = 0 is a feature line.
  for (std::uint32_t x = 0; x < side; ++x) s.base.feature_vertex[x] = true;
  for (std::uint32_t x = 0; x + 1 < side; ++x) s.base.feature_edges.push_back({x, x + 1});
  std::mt19937 rng(seed);
  std::uniform_int_distribution<std::uint32_t> coord(0, 65535);
  for (std::uint32_t i = 0; i < stream_vertices; ++i)
    s.vertices.push_back({{coord(rng), coord(rng), 0}, i % 7 == 0});
  return s;
}

// One cycle framed by hand as DESIGN.md step 2 says: B S_0 B S_1 ... B S_(j-1).
struct Broadcast {
  proto::Packetized packets;
  std::uint64_t session_id = 0;
  std::uint32_t j = 1;
  std::vector<Datagram> cycle;
  std::vector<proto::PacketType> types;
};

Broadcast make_broadcast(const proto::Stream& stream, std::uint32_t j, std::uint64_t session_id,
                         std::size_t packet_size = 512) {
  Broadcast b;
  b.packets = proto::packetize(stream, packet_size);
  b.session_id = session_id;
  b.j = j;
  proto::Announce& a = b.packets.announce;
  a.j = j;
  a.packets_per_cycle = j * (1 + a.base_fragments) + a.vertex_packets;
  const auto announce = proto::encode_announce(a);
  std::uint32_t sequence = 0;
  auto emit = [&](proto::PacketType type, const std::vector<std::uint8_t>& payload) {
    b.cycle.push_back(proto::frame({type, 0, session_id, sequence++}, payload));
    b.types.push_back(type);
  };
  for (std::uint32_t r = 0; r < j; ++r) {
    emit(proto::PacketType::announce, announce);
    for (const auto& f : b.packets.base_fragments) emit(proto::PacketType::base, f);
    for (std::size_t i = r; i < b.packets.chunks.size(); i += j)
      for (const auto& p : b.packets.chunks[i]) emit(proto::PacketType::vertices, p);
  }
  return b;
}

// Everything the shell would see, with each delivered rank checked for uniqueness.
struct Collector {
  std::optional<proto::BaseMesh> base;
  std::set<std::uint32_t> ranks;
  std::size_t deliveries = 0;
  int base_events = 0;
  int complete_events = 0;
  int session_changes = 0;
  bool rank_twice = false;

  void take(Event&& e) {
    if (e.session_changed) {
      ++session_changes;
      base.reset();
      ranks.clear();
    }
    if (e.base) {
      ++base_events;
      base = std::move(e.base);
    }
    if (!e.vertices.empty()) {
      EXPECT_TRUE(base.has_value()) << "vertices before the base mesh";
    }
    for (const auto& p : e.vertices) {
      ++deliveries;
      for (std::uint32_t i = 0; i < p.vertices.size(); ++i)
        if (!ranks.insert(p.first_rank + i).second) rank_twice = true;
    }
    if (e.complete) ++complete_events;
  }
};

TEST(SessionTest, InOrderCycleCompletesWithEveryVertexOnce) {
  const auto stream = make_stream(12, 900, 100, 1);
  const auto b = make_broadcast(stream, 3, 42);
  ASSERT_GT(b.packets.announce.base_fragments, 1u);
  Session session;
  Collector c;
  EXPECT_EQ(session.state(), SessionState::listening);
  for (const auto& d : b.cycle) c.take(session.push(d));
  EXPECT_EQ(session.state(), SessionState::complete);
  EXPECT_EQ(c.base_events, 1);
  EXPECT_EQ(c.complete_events, 1);
  EXPECT_FALSE(c.rank_twice);
  EXPECT_EQ(c.ranks.size(), stream.vertices.size());
  ASSERT_TRUE(c.base);
  EXPECT_EQ(*c.base, stream.base);
  EXPECT_EQ(session.session_id(), 42u);
  EXPECT_EQ(session.vertices_received(), stream.vertices.size());
  const auto& k = session.counters();
  EXPECT_EQ(k.packets_received, b.cycle.size());
  EXPECT_EQ(k.packets_invalid, 0u);
  EXPECT_EQ(k.packets_lost_estimate, 0u);
  // Base fragments of the 2nd and 3rd repetition are copies of what the session holds.
  EXPECT_EQ(k.packets_duplicate, 2u * b.packets.announce.base_fragments);
}

TEST(SessionTest, TuneInMidCycleKeepsEarlyPacketsAndCompletesWithinOneCycle) {
  const auto stream = make_stream(12, 900, 100, 2);
  const auto b = make_broadcast(stream, 3, 7);
  const std::size_t n = b.cycle.size();
  // Start inside the first sub-sequence, after the first base: packets before the next
  // announcement are held, those before the next base complete are buffered.
  const std::size_t start = 1 + b.packets.announce.base_fragments + 3;
  Session session;
  Collector c;
  std::size_t pushed = 0;
  for (; pushed < n && session.state() != SessionState::complete; ++pushed)
    c.take(session.push(b.cycle[(start + pushed) % n]));
  EXPECT_EQ(session.state(), SessionState::complete);
  EXPECT_EQ(pushed, n) << "every packet of one cycle is used, none waits for the next";
  EXPECT_FALSE(c.rank_twice);
  EXPECT_EQ(c.ranks.size(), stream.vertices.size());
  EXPECT_EQ(session.counters().packets_buffer_dropped, 0u);
  EXPECT_EQ(session.buffered_bytes(), 0u);
}

// The vertex packets in the order a session hands them out, over `cycles` cycles of `b`
// from cycle position `start`.
std::vector<std::uint32_t> delivery_order(Session& session, const Broadcast& b, std::size_t start, std::size_t cycles) {
  std::vector<std::uint32_t> order;
  for (std::size_t i = 0; i < cycles * b.cycle.size() && session.state() != SessionState::complete; ++i)
    for (const auto& p : session.push(b.cycle[(start + i) % b.cycle.size()]).vertices) order.push_back(p.packet_index);
  return order;
}

// The vertex packets of one cycle in the order they are sent, from cycle position `from` on.
std::vector<std::uint32_t> carousel_order(const Broadcast& b, std::size_t from) {
  std::vector<std::uint32_t> order;
  for (std::size_t i = 0; i < b.cycle.size(); ++i) {
    const std::size_t at = (from + i) % b.cycle.size();
    if (b.types[at] != proto::PacketType::vertices) continue;
    order.push_back(proto::decode_vertex_packet(proto::unframe(b.cycle[at])->payload)->packet_index);
  }
  return order;
}

// in_turn: a client that tuned in mid-cycle inserts in the carousel's order from the base
// mesh it completed at, the early packets when the broadcast comes round to them; with_base
// hands them out first. j = 1: stream order, as for a client that tuned in at the base.
TEST(SessionTest, InTurnHandsOutEarlyPacketsInTheCarouselsOrder) {
  const auto stream = make_stream(12, 900, 100, 2);
  for (std::uint32_t j : {1u, 3u}) {
    const auto b = make_broadcast(stream, j, 7);
    const std::uint32_t fragments = b.packets.announce.base_fragments;
    const std::size_t start = 1 + fragments + 4;  // inside the first sub-sequence
    SessionOptions options;
    options.early = EarlyPackets::in_turn;
    Session in_turn(options), with_base;
    const auto turned = delivery_order(in_turn, b, start, 2);
    EXPECT_EQ(in_turn.state(), SessionState::complete) << "j " << j;
    EXPECT_EQ(in_turn.buffered_bytes(), 0u);
    // The base mesh completes with the last fragment of the first B after the tune-in.
    std::size_t at = start;
    while (b.types[at % b.cycle.size()] != proto::PacketType::base) ++at;
    const auto expected = carousel_order(b, at + fragments - 1);
    EXPECT_EQ(turned, expected) << "j " << j;
    if (j == 1) {
      std::vector<std::uint32_t> stream_order(turned.size());
      for (std::uint32_t i = 0; i < stream_order.size(); ++i) stream_order[i] = i;
      EXPECT_EQ(turned, stream_order);
    }
    const auto first = delivery_order(with_base, b, start, 2);
    ASSERT_EQ(first.size(), turned.size());
    EXPECT_NE(first, turned) << "with_base hands the early packets out first";
    EXPECT_EQ(std::set<std::uint32_t>(first.begin(), first.end()),
              std::set<std::uint32_t>(turned.begin(), turned.end()));
  }
}

// An in_turn session that tuned in to `b` (j = 1) inside its vertex packets and listened to
// just past the next base mesh; `delivered` gets the packets it handed out.
Session tuned_in_to_past_the_base(const Broadcast& b, std::set<std::uint32_t>& delivered) {
  const std::size_t start = 1 + b.packets.announce.base_fragments + 4;
  SessionOptions options;
  options.early = EarlyPackets::in_turn;
  Session session(options);
  for (std::size_t i = 0; i + start < b.cycle.size() + b.packets.announce.base_fragments + 3; ++i)
    for (const auto& p : session.push(b.cycle[(start + i) % b.cycle.size()]).vertices)
      EXPECT_TRUE(delivered.insert(p.packet_index).second);
  return session;
}

// A listener that stops before the broadcast comes round takes the rest with release_held.
TEST(SessionTest, ReleaseHeldHandsOutWhatStillWaits) {
  const auto b = make_broadcast(make_stream(12, 900, 100, 2), 1, 7);
  std::set<std::uint32_t> delivered;
  Session session = tuned_in_to_past_the_base(b, delivered);
  ASSERT_EQ(session.state(), SessionState::building);
  EXPECT_GT(session.buffered_bytes(), 0u);
  const auto rest = session.release_held();
  for (const auto& p : rest.vertices) EXPECT_TRUE(delivered.insert(p.packet_index).second);
  EXPECT_EQ(delivered.size(), session.vertex_packets_received());
  EXPECT_EQ(session.buffered_bytes(), 0u);
  EXPECT_TRUE(session.release_held().vertices.empty());
}

// in_turn: a new session that takes over while early packets still wait for their turn hands
// them out as old_vertices, so that the old model's final snapshot holds all it received.
TEST(SessionTest, SessionChangeHandsTheOldSessionsWaitingPacketsToTheOldModel) {
  const auto first = make_broadcast(make_stream(12, 900, 100, 2, "first"), 1, 7);
  const auto second = make_broadcast(make_stream(10, 700, 100, 7, "second"), 1, 8);
  std::set<std::uint32_t> delivered;
  Session session = tuned_in_to_past_the_base(first, delivered);
  ASSERT_EQ(session.state(), SessionState::building);
  const std::uint32_t received = session.vertex_packets_received();
  ASSERT_LT(delivered.size(), received) << "some early packets wait for their turn";
  int changes = 0;
  for (std::size_t i = 0; i < 2 * second.cycle.size(); ++i) {
    auto event = session.push(second.cycle[i % second.cycle.size()]);
    if (!event.session_changed) {
      EXPECT_TRUE(event.old_vertices.empty());
      continue;
    }
    ++changes;
    for (const auto& p : event.old_vertices) EXPECT_TRUE(delivered.insert(p.packet_index).second);
  }
  EXPECT_EQ(changes, 1);
  EXPECT_EQ(delivered.size(), received);
  EXPECT_EQ(session.session_id(), 8u);
}

TEST(SessionTest, FragmentLostInOneRepetitionIsTakenFromTheNext) {
  const auto stream = make_stream(12, 900, 100, 3);
  const auto b = make_broadcast(stream, 3, 9);
  const std::uint32_t fragments = b.packets.announce.base_fragments;
  ASSERT_GE(fragments, 2u);
  Session session;
  Collector c;
  std::uint32_t repetition = 0;
  std::uint32_t fragment = 0;
  std::size_t base_at = 0;
  for (std::size_t i = 0; i < b.cycle.size(); ++i) {
    if (b.types[i] == proto::PacketType::announce) {
      fragment = 0;
      ++repetition;
    }
    if (b.types[i] == proto::PacketType::base) {
      const std::uint32_t f = fragment++;
      if (repetition == 1 && f == 0) continue;                 // lost in the first B
      if (repetition == 2 && f == fragments - 1) continue;     // lost in the second B
    }
    const bool had = c.base.has_value();
    c.take(session.push(b.cycle[i]));
    if (!had && c.base) base_at = repetition;
  }
  EXPECT_EQ(base_at, 2u);
  ASSERT_TRUE(c.base);
  EXPECT_EQ(*c.base, stream.base);
  EXPECT_EQ(session.state(), SessionState::complete);
  EXPECT_EQ(c.ranks.size(), stream.vertices.size());
}

TEST(SessionTest, EarlyPacketsAreBufferedUpToTheCapThenComeAgain) {
  const auto stream = make_stream(12, 2000, 100, 4);
  const auto b = make_broadcast(stream, 2, 11);
  // Lose every base fragment of the first cycle: all vertex packets arrive early.
  SessionOptions options;
  options.buffer_bytes = 16 * 1024;
  Session session(options);
  Collector c;
  for (std::size_t i = 0; i < b.cycle.size(); ++i)
    if (b.types[i] != proto::PacketType::base) c.take(session.push(b.cycle[i]));
  EXPECT_EQ(session.state(), SessionState::base);
  const auto dropped = session.counters().packets_buffer_dropped;
  EXPECT_GT(dropped, 0u);
  EXPECT_LE(session.buffered_bytes(), options.buffer_bytes);
  EXPECT_GT(session.buffered_bytes(), options.buffer_bytes / 2);
  const auto held = session.vertex_packets_received();
  EXPECT_EQ(held + dropped, b.packets.announce.vertex_packets);
  // The next cycle: the base completes, the buffer is released first, the rest follows.
  std::size_t released = 0;
  for (const auto& d : b.cycle) {
    auto e = session.push(d);
    if (e.base) released = e.vertices.size();
    c.take(std::move(e));
  }
  EXPECT_EQ(released, held);
  EXPECT_EQ(session.state(), SessionState::complete);
  EXPECT_FALSE(c.rank_twice);
  EXPECT_EQ(c.ranks.size(), stream.vertices.size());
  EXPECT_EQ(session.buffered_bytes(), 0u);
}

// memory_bytes (the status's session_bytes) counts what is held for later: datagrams before the
// announcement, early vertex packets, the base mesh being collected; once the base mesh is
// built and the early packets handed out, only the bitmaps of what the session has are left.
TEST(SessionTest, MemoryBytesGrowWithHeldPacketsAndFallBackOnceTheBaseArrives) {
  const auto b = make_broadcast(make_stream(12, 2000, 100, 4), 1, 11);
  ASSERT_GT(b.packets.announce.base_fragments, 1u);
  Session announced;
  announced.push(b.cycle[0]);
  const std::size_t floor = announced.memory_bytes();
  EXPECT_GT(floor, 0u);
  EXPECT_LT(floor, 64u);  // the fragment bitmap; the packet bitmap has no page yet

  // Tuned in at the vertex packets: each is held until the announcement, which makes it an early one.
  Session session;
  EXPECT_EQ(session.memory_bytes(), 0u);
  std::size_t last = 0;
  for (std::size_t i = 0; i < b.cycle.size(); ++i) {
    if (b.types[i] != proto::PacketType::vertices) continue;
    EXPECT_EQ(session.push(b.cycle[i]).verdict, Verdict::held);
    EXPECT_GT(session.memory_bytes(), last) << "datagram " << i;
    last = session.memory_bytes();
  }
  session.push(b.cycle[0]);
  ASSERT_EQ(session.state(), SessionState::base);
  const std::size_t early = session.memory_bytes();
  EXPECT_GT(early, floor);
  // The base mesh being collected: its whole blob from the first fragment on.
  bool based = false;
  for (std::size_t i = 1; i < b.cycle.size() && !based; ++i) {
    if (b.types[i] != proto::PacketType::base) continue;
    based = session.push(b.cycle[i]).base.has_value();
    if (!based) {
      EXPECT_GE(session.memory_bytes(), early + b.packets.announce.base_blob_size);
    }
  }
  ASSERT_TRUE(based);
  EXPECT_EQ(session.state(), SessionState::complete);
  // The fragment bitmap and the packet bitmap's one page (client/packet_set.hpp).
  EXPECT_GT(session.memory_bytes(), floor + PacketSet::kPageBits / 8);
  EXPECT_LT(session.memory_bytes(), floor + 1024);
}

// A buffer smaller than the base mesh can never hold it: its announcements are valid, so they
// count as over the buffer (not as invalid), and the session says how big the base mesh is.
TEST(SessionTest, ABaseMeshLargerThanTheBufferIsCountedAsOverTheBuffer) {
  const auto stream = make_stream(12, 200, 100, 4);
  const auto b = make_broadcast(stream, 1, 11);
  SessionOptions options;
  options.buffer_bytes = b.packets.announce.base_blob_size - 1;
  Session session(options);
  for (const auto& d : b.cycle) EXPECT_NE(session.push(d).verdict, Verdict::invalid);
  EXPECT_EQ(session.state(), SessionState::listening);
  EXPECT_EQ(session.counters().packets_invalid, 0u);
  EXPECT_GE(session.counters().packets_buffer_dropped, 1u);
  EXPECT_EQ(session.counters().base_over_buffer, b.packets.announce.base_blob_size);
}

TEST(SessionTest, SecondCycleIsAllDuplicates) {
  const auto stream = make_stream(12, 900, 100, 5);
  const auto b = make_broadcast(stream, 3, 13);
  Session session;
  Collector c;
  for (int cycle = 0; cycle < 2; ++cycle)
    for (const auto& d : b.cycle) c.take(session.push(d));
  const auto& a = b.packets.announce;
  EXPECT_EQ(session.counters().packets_duplicate, (2 * a.j - 1) * a.base_fragments + a.vertex_packets);
  EXPECT_EQ(c.deliveries, a.vertex_packets);
  EXPECT_EQ(c.base_events, 1);
  EXPECT_EQ(c.complete_events, 1);
  EXPECT_EQ(session.counters().packets_lost_estimate, 0u);
}

TEST(SessionTest, RestartedServerTakesOverAndStartsOver) {
  const auto first = make_broadcast(make_stream(12, 900, 100, 6, "first"), 3, 100);
  const auto stream2 = make_stream(10, 700, 100, 7, "second");
  const auto second = make_broadcast(stream2, 2, 200);
  Session session;
  Collector c;
  for (const auto& d : first.cycle) c.take(session.push(d));
  ASSERT_EQ(session.state(), SessionState::complete);
  // The new server starts mid-cycle; nothing of the old one arrives any more.
  const std::size_t start = second.cycle.size() / 3;
  for (std::size_t i = 0;
       i < 4 * second.cycle.size() && !(c.session_changes && session.state() == SessionState::complete); ++i)
    c.take(session.push(second.cycle[(start + i) % second.cycle.size()]));
  EXPECT_EQ(c.session_changes, 1);
  EXPECT_EQ(session.session_id(), 200u);
  ASSERT_NE(session.announce(), nullptr);
  EXPECT_EQ(session.announce()->model_name, "second");
  EXPECT_EQ(session.state(), SessionState::complete);
  ASSERT_TRUE(c.base);
  EXPECT_EQ(*c.base, stream2.base);
  EXPECT_FALSE(c.rank_twice);
  EXPECT_EQ(c.ranks.size(), stream2.vertices.size());
  EXPECT_EQ(session.counters().sessions, 2u);
}

TEST(SessionTest, InterleavedStrangerNeverTakesOver) {
  const auto mine = make_broadcast(make_stream(12, 900, 100, 8), 3, 300);
  const auto stranger = make_broadcast(make_stream(10, 700, 100, 9), 2, 400);
  Session session;
  Collector c;
  std::size_t stranger_count = 0;
  for (int round = 0; round < 2; ++round)
    for (std::size_t i = 0; i < mine.cycle.size(); ++i) {
      c.take(session.push(mine.cycle[i]));
      // Bursts of the stranger's datagrams, shorter than the takeover streak.
      for (int k = 0; k < 5; ++k) {
        c.take(session.push(stranger.cycle[(i * 5 + k) % stranger.cycle.size()]));
        ++stranger_count;
      }
    }
  EXPECT_EQ(c.session_changes, 0);
  EXPECT_EQ(session.session_id(), 300u);
  EXPECT_EQ(session.state(), SessionState::complete);
  EXPECT_EQ(c.ranks.size(), 900u);
  // Every stranger datagram is accounted for: counted or still held for a possible takeover.
  EXPECT_LE(session.counters().packets_other_session, stranger_count);
  EXPECT_GE(session.counters().packets_other_session + 5, stranger_count);
}

// A would-be successor's announcement counts in memory_bytes (and its datagrams, held for a
// takeover, in buffered_bytes); once the current session speaks again it is gone, and only
// its slot's room is left.
TEST(SessionTest, MemoryBytesCountAWouldBeSuccessor) {
  const auto mine = make_broadcast(make_stream(12, 900, 100, 8), 1, 300);
  const auto stranger = make_broadcast(make_stream(10, 700, 100, 9), 1, 400);
  Session session;
  for (const auto& d : mine.cycle) session.push(d);
  ASSERT_EQ(session.state(), SessionState::complete);
  const std::size_t alone = session.memory_bytes(), held = session.buffered_bytes();
  ASSERT_EQ(stranger.types[0], proto::PacketType::announce);
  EXPECT_EQ(session.push(stranger.cycle[0]).verdict, Verdict::held);
  const std::size_t with = session.memory_bytes();
  EXPECT_GE(with, alone + (session.buffered_bytes() - held) + sizeof(proto::Announce));
  session.push(mine.cycle[0]);
  EXPECT_EQ(session.buffered_bytes(), held);
  EXPECT_LT(session.memory_bytes(), with);
  EXPECT_LE(session.memory_bytes(), alone + 2 * sizeof(proto::Announce));
}

// A forger's stream of fresh session ids, one announcement every few datagrams, used to reset
// the real successor's count at each: a client whose first session was the forger's (now
// silent) never took up the live broadcast. Each would-be successor counts on its own now.
TEST(SessionTest, FreshStrangersDoNotHoldOffASuccessor) {
  const auto dead = make_broadcast(make_stream(12, 900, 100, 11, "dead"), 1, 500);
  const auto live = make_broadcast(make_stream(10, 700, 100, 12, "live"), 2, 600);
  const auto announce = proto::encode_announce(dead.packets.announce);
  Session session;
  Collector c;
  c.take(session.push(dead.cycle[0]));  // the forger's announcement, adopted; then it falls silent
  std::uint64_t fresh = 1000;
  for (std::size_t i = 0; i < 3 * live.cycle.size() && session.session_id() != 600u; ++i) {
    c.take(session.push(live.cycle[i % live.cycle.size()]));
    if (i % 8 == 7) c.take(session.push(proto::frame({proto::PacketType::announce, 0, fresh++, 0}, announce)));
  }
  EXPECT_EQ(session.session_id(), 600u);
  ASSERT_NE(session.announce(), nullptr);
  EXPECT_EQ(session.announce()->model_name, "live");
}

TEST(SessionTest, LossEstimateCountsGapsInCyclePosition) {
  const auto b = make_broadcast(make_stream(12, 900, 100, 10), 3, 17);
  Session session;
  std::uint64_t lost = 0;
  for (std::size_t i = 0; i < b.cycle.size(); ++i) {
    if (i % 10 == 5) {
      ++lost;
      continue;
    }
    session.push(b.cycle[i]);
  }
  EXPECT_EQ(session.counters().packets_lost_estimate, lost);
}

// Two senders of one session (a standby, a server started twice), one 150 datagrams behind the
// other, interleaved: nothing is lost, and the estimate must not read each step back as a
// cycle's gap (it reached 16x the datagrams sent).
TEST(SessionTest, ASecondSenderBehindTheFirstIsNoLoss) {
  const auto b = make_broadcast(make_stream(12, 40000, 100, 10), 3, 17);
  const std::size_t n = b.cycle.size(), offset = 150;
  ASSERT_GT(n, 2 * offset);
  Session session;
  for (std::size_t i = 0; i < 3 * n; ++i) {
    session.push(b.cycle[i % n]);
    if (i >= offset) session.push(b.cycle[(i - offset) % n]);
  }
  EXPECT_EQ(session.state(), SessionState::complete);
  EXPECT_LE(session.counters().packets_lost_estimate, offset);  // at most the lead, once
}

// A datagram with a correct frame around an arbitrary payload.
Datagram framed(proto::PacketType type, std::uint64_t session, std::uint32_t sequence,
                const std::vector<std::uint8_t>& payload) {
  return proto::frame({type, 0, session, sequence}, payload);
}

TEST(SessionTest, EveryMalformedDatagramIsCountedAndDropped) {
  const auto stream = make_stream(12, 900, 100, 11);
  const auto b = make_broadcast(stream, 3, 21);
  const proto::Announce& a = b.packets.announce;
  Session session;
  Collector c;
  // Adopt the session and take one fragment first so that the consistency checks apply.
  c.take(session.push(b.cycle[0]));
  c.take(session.push(b.cycle[1]));
  ASSERT_EQ(session.state(), SessionState::base);

  std::vector<std::pair<std::string, Datagram>> bad;
  const Datagram good = b.cycle[1];
  bad.push_back({"empty", {}});
  bad.push_back({"truncated", Datagram(good.begin(), good.begin() + 20)});
  bad.push_back({"cut short", Datagram(good.begin(), good.end() - 1)});
  {
    auto d = good;
    d[0] ^= 0xFF;
    bad.push_back({"magic", d});
  }
  {
    auto d = good;
    d[4] = 2;
    bad.push_back({"version", d});
  }
  {
    auto d = good;
    d[d.size() / 2] ^= 0x01;
    bad.push_back({"crc", d});
  }
  {
    std::mt19937 rng(5);
    Datagram d(700);
    for (auto& x : d) x = static_cast<std::uint8_t>(rng());
    bad.push_back({"garbage", d});
  }
  {
    auto absurd = a;
    absurd.chunks = a.chunks + 1000;
    bad.push_back(
        {"absurd announce (other id)", framed(proto::PacketType::announce, 99, 0, proto::encode_announce(absurd))});
    bad.push_back(
        {"different announce, same id", framed(proto::PacketType::announce, 21, 0, proto::encode_announce([&] {
                                                 auto other = a;
                                                 other.model_name = "forged";
                                                 return other;
                                               }()))});
  }
  bad.push_back({"sequence past the cycle",
                 framed(proto::PacketType::base, 21, a.packets_per_cycle, b.packets.base_fragments[0])});
  {
    proto::VertexPacket p;
    p.packet_index = a.vertex_packets;  // past the announced count
    p.chunk_index = 0;
    p.first_rank = 0;
    p.vertices = {stream.vertices[0]};
    bad.push_back({"packet index", framed(proto::PacketType::vertices, 21, 5, proto::encode_vertex_packet(p))});
    p.packet_index = 0;
    p.chunk_index = a.chunks;
    bad.push_back({"chunk index", framed(proto::PacketType::vertices, 21, 5, proto::encode_vertex_packet(p))});
    p.chunk_index = 1;  // rank 0 is in chunk 0
    bad.push_back({"chunk of rank", framed(proto::PacketType::vertices, 21, 5, proto::encode_vertex_packet(p))});
    p.chunk_index = 8;
    p.first_rank = a.stream_vertices - 1;
    p.vertices.assign(2, stream.vertices[0]);
    bad.push_back({"rank past the stream", framed(proto::PacketType::vertices, 21, 5, proto::encode_vertex_packet(p))});
    p.first_rank = 99;
    p.chunk_index = 0;
    bad.push_back({"straddles two chunks", framed(proto::PacketType::vertices, 21, 5, proto::encode_vertex_packet(p))});
    p.first_rank = 0;
    p.quant_bits = 12;
    bad.push_back({"quant bits", framed(proto::PacketType::vertices, 21, 5, proto::encode_vertex_packet(p))});
  }
  {
    const auto blob = proto::encode_base_blob(stream.base, 16);
    proto::BaseFragment f;
    f.index = 0;
    f.count = a.base_fragments + 1;
    f.blob_size = a.base_blob_size;
    f.offset = 0;
    f.bytes = std::span(blob).first(100);
    bad.push_back({"fragment count", framed(proto::PacketType::base, 21, 1, proto::encode_base_fragment(f))});
    f.count = a.base_fragments;
    f.index = 1;
    f.offset = 1;
    bad.push_back({"fragment offset", framed(proto::PacketType::base, 21, 1, proto::encode_base_fragment(f))});
    f.index = a.base_fragments - 1;
    f.offset = a.base_blob_size - 1;
    f.bytes = std::span(blob).first(1);
    ASSERT_NE(proto::decode_base_fragment(b.packets.base_fragments.back())->bytes.size(), 1u);
    bad.push_back({"last fragment offset", framed(proto::PacketType::base, 21, 1, proto::encode_base_fragment(f))});
  }
  {
    auto payload = b.packets.base_fragments[0];
    payload.resize(10);
    bad.push_back({"short fragment", framed(proto::PacketType::base, 21, 1, payload)});
  }

  std::uint64_t expected = 0;
  for (const auto& [name, d] : bad) {
    const auto before = session.counters().packets_invalid;
    Event e;
    EXPECT_NO_THROW(e = session.push(d)) << name;
    EXPECT_EQ(e.verdict, Verdict::invalid) << name;
    EXPECT_NE(e.error, proto::Error::none) << name;
    EXPECT_EQ(session.counters().packets_invalid, before + 1) << name;
    ++expected;
  }
  EXPECT_EQ(session.counters().packets_invalid, expected);
  EXPECT_GE(session.counters().packets_inconsistent, 10u);
  // None of it disturbed the session: the broadcast still completes, exactly.
  for (const auto& d : b.cycle) c.take(session.push(d));
  EXPECT_EQ(session.state(), SessionState::complete);
  EXPECT_EQ(c.ranks.size(), stream.vertices.size());
  EXPECT_EQ(*c.base, stream.base);
  EXPECT_EQ(session.counters().packets_invalid, expected);
}

TEST(SessionTest, CorruptBlobWithValidFrameIsRejectedAndRecollected) {
  const auto stream = make_stream(12, 900, 100, 12);
  const auto b = make_broadcast(stream, 3, 31);
  const proto::Announce& a = b.packets.announce;
  Session session;
  Collector c;
  std::uint32_t sequence = 0;
  // First repetition: fragment 0 replaced by one with right layout but wrong bytes.
  for (std::size_t i = 0; i < b.cycle.size(); ++i) {
    if (i == 1) {
      auto fragment = proto::decode_base_fragment(b.packets.base_fragments[0]).value();
      std::vector<std::uint8_t> bytes(fragment.bytes.begin(), fragment.bytes.end());
      bytes[20] ^= 0x5A;
      fragment.bytes = bytes;
      auto e = session.push(framed(proto::PacketType::base, 31, 1, proto::encode_base_fragment(fragment)));
      EXPECT_EQ(e.verdict, Verdict::accepted);
      continue;
    }
    c.take(session.push(b.cycle[i]));
    ++sequence;
  }
  EXPECT_EQ(session.counters().blob_failures, 1u);
  EXPECT_EQ(session.counters().packets_invalid, 1u);
  ASSERT_TRUE(c.base);
  EXPECT_EQ(*c.base, stream.base);
  EXPECT_EQ(session.state(), SessionState::complete);
  EXPECT_EQ(c.ranks.size(), stream.vertices.size());
  (void)a;
}

TEST(SessionTest, FloodOfGarbageBeforeAnyAnnouncementStaysUnderTheCap) {
  SessionOptions options;
  options.buffer_bytes = 64 * 1024;
  Session session(options);
  std::mt19937 rng(77);
  // Well-framed packets of random sessions: held, bounded, then discarded on adoption.
  for (int i = 0; i < 5000; ++i) {
    std::vector<std::uint8_t> payload(100 + rng() % 900);
    for (auto& x : payload) x = static_cast<std::uint8_t>(rng());
    session.push(framed(proto::PacketType::vertices, rng(), 0, payload));
    ASSERT_LE(session.buffered_bytes(), options.buffer_bytes);
  }
  EXPECT_GT(session.counters().packets_buffer_dropped, 0u);
  const auto b = make_broadcast(make_stream(12, 900, 100, 13), 3, 41);
  for (const auto& d : b.cycle) session.push(d);
  EXPECT_EQ(session.state(), SessionState::complete);
  EXPECT_EQ(session.buffered_bytes(), 0u);
  const auto& k = session.counters();
  EXPECT_EQ(k.packets_received, k.packets_accepted + k.packets_duplicate + k.packets_invalid +
                                    k.packets_other_session + k.packets_buffer_dropped);
}

TEST(SessionTest, BaseOnlyStreamCompletesWithTheBase) {
  const auto stream = make_stream(6, 0, 0, 14);
  const auto b = make_broadcast(stream, 1, 51);
  Session session;
  Collector c;
  for (const auto& d : b.cycle) c.take(session.push(d));
  EXPECT_EQ(c.base_events, 1);
  EXPECT_EQ(c.complete_events, 1);
  EXPECT_EQ(session.state(), SessionState::complete);
}

}  // namespace
}  // namespace meshcast::client
