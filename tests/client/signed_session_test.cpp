// Guards the verifying session: only datagrams signed by its key reach the state machine; unsigned and forged ones are
// counted.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <random>
#include <set>

#include "client/session.hpp"
#include "common/signing.hpp"
#include "proto/crc32c.hpp"
#include "proto/datagram.hpp"
#include "proto/packetizer.hpp"
#include "proto/vertex_packet.hpp"
#include "server/carousel.hpp"
#include "tests/support/grid_base.hpp"

namespace meshcast::client {
namespace {

using Datagram = std::vector<std::uint8_t>;
using Cycle = std::vector<Datagram>;

proto::Stream grid_stream() {
  proto::Stream s;
  s.model_name = "grid";
  s.box = {{0, 0, 0}, {1, 1, 1}};
  s.quant_bits = 16;
  s.chunk_size = 100;
  s.base = meshcast::testing::grid_base(10);
  std::mt19937 rng(3);
  std::uniform_int_distribution<std::uint32_t> coord(0, 65535);
  for (std::uint32_t i = 0; i < 600; ++i) s.vertices.push_back({{coord(rng), coord(rng), 0}, false});
  return s;
}

// One cycle as the server builds it: signed with `key`, or unsigned without one.
Cycle cycle_of(const proto::Stream& stream, const common::SigningKey* key) {
  const std::size_t packet_size = 512;
  const auto packets = proto::packetize(stream, key ? packet_size - proto::kSignatureSize : packet_size);
  server::Seal seal;
  if (key) seal = [key](std::span<std::uint8_t> d) { key->seal(d); };
  server::Carousel carousel(packets, 2, 1'000'000, server::kIpv4UdpOverhead, seal);
  for (const auto& d : carousel.cycle()) EXPECT_LE(d.size(), packet_size);
  return carousel.cycle();
}

void fix_crc(Datagram& d, std::size_t signature) {
  const std::size_t at = d.size() - signature - proto::kTrailerSize;
  const std::uint32_t crc = proto::crc32c(std::span(d).first(at));
  for (int i = 0; i < 4; ++i) d[at + i] = static_cast<std::uint8_t>(crc >> (8 * i));
}

// A forger's copy of a vertex datagram: every position moved, the CRC made right again,
// the signed flag and trailer kept (the signature no longer matches).
Datagram shifted(const Datagram& d) {
  auto f = proto::unframe(d);
  EXPECT_TRUE(f);
  auto packet = proto::decode_vertex_packet(f->payload);
  EXPECT_TRUE(packet);
  for (auto& v : packet->vertices) v.position.x ^= 0x5555;
  const auto payload = proto::encode_vertex_packet(*packet);
  EXPECT_EQ(payload.size(), f->payload.size());
  Datagram out = d;
  std::copy(payload.begin(), payload.end(), out.begin() + proto::kHeaderSize);
  fix_crc(out, proto::kSignatureSize);
  return out;
}

// What a shell would hold at the end: the base mesh and every delivered vertex by rank.
struct Received {
  std::optional<proto::BaseMesh> base;
  std::map<std::uint32_t, proto::StreamVertex> vertices;
  bool complete = false;
};

Received run(Session& session, const std::vector<Datagram>& datagrams) {
  Received r;
  for (const auto& d : datagrams) {
    auto e = session.push(d);
    if (e.session_changed) r = {};
    if (e.base) r.base = std::move(e.base);
    for (const auto& p : e.vertices)
      for (std::size_t i = 0; i < p.vertices.size(); ++i) r.vertices.emplace(p.first_rank + i, p.vertices[i]);
    if (e.complete) r.complete = true;
  }
  return r;
}

SessionOptions verifying(const common::SigningKey& key) {
  SessionOptions options;
  options.verifier = std::make_shared<const common::Verifier>(key.public_key());
  return options;
}

TEST(SignedSessionTest, VerifyingSessionCompletesOnASignedCycle) {
  const auto key = common::SigningKey::generate();
  const auto stream = grid_stream();
  const auto cycle = cycle_of(stream, &key);
  Session session(verifying(key));
  const auto r = run(session, cycle);
  EXPECT_TRUE(r.complete);
  ASSERT_TRUE(r.base);
  EXPECT_EQ(*r.base, stream.base);
  EXPECT_EQ(r.vertices.size(), stream.vertices.size());
  EXPECT_EQ(session.counters().packets_unsigned, 0u);
  EXPECT_EQ(session.counters().packets_forged, 0u);
  EXPECT_EQ(session.counters().packets_invalid, 0u);
}

// in_turn: copies answered unverified still say where the broadcast is, so early packets go
// out in turn while a lost packet keeps the session from completing.
TEST(SignedSessionTest, EarlyPacketsGoOutInTurnOnCopies) {
  const auto key = common::SigningKey::generate();
  const auto stream = grid_stream();
  const auto cycle = cycle_of(stream, &key);  // A B S0 A B S1
  const std::size_t n = cycle.size();
  std::vector<proto::PacketType> types;
  for (const auto& d : cycle) types.push_back(proto::unframe(d)->header.type);
  const auto second_announce = std::find(types.begin() + 1, types.end(), proto::PacketType::announce) - types.begin();
  const std::size_t start = std::find(types.begin(), types.end(), proto::PacketType::vertices) - types.begin() + 2;
  const std::size_t lost = std::find(types.begin() + second_announce, types.end(), proto::PacketType::vertices) -
                           types.begin();  // the first packet of S1
  SessionOptions options = verifying(key);
  options.early = EarlyPackets::in_turn;
  Session session(options);
  std::set<std::uint32_t> delivered;
  // One lap from inside S0 without the lost packet, then the next lap to the end of S0: the
  // tail of S0 came before the base mesh and is due in the second lap, as copies (the next
  // announcement, which is verified, would say where the broadcast is too).
  for (std::size_t i = 0; i < n + (second_announce + n - start) % n; ++i) {
    const std::size_t at = (start + i) % n;
    if (at == lost) continue;
    for (const auto& p : session.push(cycle[at]).vertices) EXPECT_TRUE(delivered.insert(p.packet_index).second);
  }
  EXPECT_EQ(session.state(), SessionState::building);
  EXPECT_EQ(delivered.size(), session.vertex_packets_received());
  EXPECT_EQ(session.buffered_bytes(), 0u);
  for (const auto& p : session.push(cycle[lost]).vertices) delivered.insert(p.packet_index);
  EXPECT_EQ(session.state(), SessionState::complete);
}

TEST(SignedSessionTest, SessionWithoutVerifierIgnoresTheTrailer) {
  const auto key = common::SigningKey::generate();
  const auto stream = grid_stream();
  Session plain;
  const auto r = run(plain, cycle_of(stream, &key));
  EXPECT_TRUE(r.complete);
  EXPECT_EQ(r.vertices.size(), stream.vertices.size());
  EXPECT_EQ(plain.counters().packets_invalid, 0u);
}

TEST(SignedSessionTest, UnsignedDatagramsAreCountedAndChangeNothing) {
  const auto key = common::SigningKey::generate();
  const auto cycle = cycle_of(grid_stream(), nullptr);
  Session session(verifying(key));
  const auto r = run(session, cycle);
  EXPECT_FALSE(r.base);
  EXPECT_TRUE(r.vertices.empty());
  EXPECT_EQ(session.state(), SessionState::listening);
  EXPECT_EQ(session.counters().packets_unsigned, cycle.size());
  EXPECT_EQ(session.counters().packets_forged, 0u);
  EXPECT_EQ(session.counters().packets_accepted, 0u);
  EXPECT_EQ(session.buffered_bytes(), 0u);  // nothing held for later either
}

TEST(SignedSessionTest, AnotherKeysCycleIsForged) {
  const auto key = common::SigningKey::generate();
  const auto forger = common::SigningKey::generate();
  const auto cycle = cycle_of(grid_stream(), &forger);
  Session session(verifying(key));
  const auto r = run(session, cycle);
  EXPECT_FALSE(r.base);
  EXPECT_EQ(session.state(), SessionState::listening);
  EXPECT_EQ(session.counters().packets_forged, cycle.size());
  EXPECT_EQ(session.counters().packets_unsigned, 0u);
}

TEST(SignedSessionTest, StrippedOrCorruptSignaturesAreCountedApart) {
  const auto key = common::SigningKey::generate();
  const auto cycle = cycle_of(grid_stream(), &key);
  Session session(verifying(key));
  // The signature cut off and the flag cleared: a well-framed unsigned datagram.
  Datagram stripped = cycle[0];
  stripped.resize(stripped.size() - proto::kSignatureSize);
  stripped[6] = 0;
  fix_crc(stripped, 0);
  ASSERT_TRUE(proto::unframe(stripped));
  EXPECT_EQ(session.push(stripped).verdict, Verdict::unsigned_datagram);
  Datagram flipped = cycle[0];
  flipped.back() ^= 1;
  EXPECT_EQ(session.push(flipped).verdict, Verdict::forged);
  Datagram noise = cycle[0];
  noise[30] ^= 1;  // the CRC catches it first: invalid, not forged
  EXPECT_EQ(session.push(noise).verdict, Verdict::invalid);
  EXPECT_EQ(session.counters().packets_unsigned, 1u);
  EXPECT_EQ(session.counters().packets_forged, 1u);
  EXPECT_EQ(session.counters().packets_invalid, 1u);
  EXPECT_EQ(session.push(cycle[0]).verdict, Verdict::accepted);
}

TEST(SignedSessionTest, ForgerInterleavedWithTheServerCannotChangeTheResult) {
  const auto key = common::SigningKey::generate();
  const auto stream = grid_stream();
  const auto cycle = cycle_of(stream, &key);
  // The forger sends its shifted copy of each vertex datagram just before the real one,
  // and an unsigned copy too, so that an unverified session would take the forgeries first.
  std::vector<Datagram> attacked;
  std::size_t forged = 0, unsigned_copies = 0;
  for (const auto& d : cycle) {
    const auto f = proto::unframe(d);
    ASSERT_TRUE(f);
    if (f->header.type == proto::PacketType::vertices) {
      attacked.push_back(shifted(d));
      ++forged;
      Datagram plain = shifted(d);
      plain.resize(plain.size() - proto::kSignatureSize);
      plain[6] = 0;
      fix_crc(plain, 0);
      attacked.push_back(plain);
      ++unsigned_copies;
    }
    attacked.push_back(d);
  }
  Session clean(verifying(key));
  const auto expected = run(clean, cycle);
  Session session(verifying(key));
  const auto got = run(session, attacked);
  ASSERT_TRUE(got.complete);
  EXPECT_EQ(got.base, expected.base);
  EXPECT_EQ(got.vertices, expected.vertices);
  EXPECT_EQ(session.counters().packets_forged, forged);
  EXPECT_EQ(session.counters().packets_unsigned, unsigned_copies);
  // Without a verifier the same traffic does change the result: the forgeries win.
  Session unverified;
  const auto fooled = run(unverified, attacked);
  EXPECT_NE(fooled.vertices, expected.vertices);
}

TEST(SignedSessionTest, ReplayedSignedDatagramsAreDuplicates) {
  const auto key = common::SigningKey::generate();
  const auto cycle = cycle_of(grid_stream(), &key);
  Session session(verifying(key));
  run(session, cycle);
  const auto accepted = session.counters().packets_accepted;
  run(session, cycle);
  EXPECT_EQ(session.counters().packets_accepted - accepted, 2u);  // only the two announcements, as always
  EXPECT_EQ(session.state(), SessionState::complete);
}

// Every cycle after the first is copies, and a verifying session answers those by their
// index without checking the signature (the shortcut is seen here by a broken one).
TEST(SignedSessionTest, CopiesOfHeldPacketsAreDuplicatesWithoutAVerification) {
  const auto key = common::SigningKey::generate();
  const auto cycle = cycle_of(grid_stream(), &key);
  Session session(verifying(key));
  const auto first = run(session, cycle);
  ASSERT_TRUE(first.complete);
  std::size_t copies = 0;
  for (const auto& d : cycle) {
    if (proto::unframe(d)->header.type == proto::PacketType::announce) {
      EXPECT_EQ(session.push(d).verdict, Verdict::accepted);  // verified, as always
      continue;
    }
    Datagram broken = d;
    broken.back() ^= 1;  // a signature that no longer verifies
    EXPECT_EQ(session.push(broken).verdict, Verdict::duplicate);
    ++copies;
  }
  EXPECT_GT(copies, 10u);
  EXPECT_EQ(session.counters().packets_forged, 0u);
  // Nothing changed, and every copy's sequence kept the loss estimate at zero.
  EXPECT_EQ(session.state(), SessionState::complete);
  EXPECT_EQ(session.counters().packets_lost_estimate, 0u);
  const auto second = run(session, cycle);
  EXPECT_TRUE(second.vertices.empty());
  EXPECT_EQ(session.counters().packets_lost_estimate, 0u);
}

// A datagram of the current session cancels a would-be successor's takeover, so while one
// waits, copies are verified as before.
TEST(SignedSessionTest, CopiesAreVerifiedWhileASuccessorWaits) {
  const auto key = common::SigningKey::generate();
  auto other = grid_stream();
  other.model_name = "other";
  const auto other_cycle = cycle_of(other, &key);
  const auto cycle = cycle_of(grid_stream(), &key);
  Session session(verifying(key));
  run(session, cycle);
  ASSERT_EQ(session.state(), SessionState::complete);
  ASSERT_EQ(proto::unframe(other_cycle[0])->header.type, proto::PacketType::announce);
  EXPECT_EQ(session.push(other_cycle[0]).verdict, Verdict::held);
  Datagram broken = cycle.back();
  broken.back() ^= 1;
  EXPECT_EQ(session.push(broken).verdict, Verdict::forged);
  EXPECT_EQ(session.push(other_cycle[1]).verdict, Verdict::held);  // the forgery cancelled nothing
  EXPECT_EQ(session.push(cycle.back()).verdict, Verdict::duplicate);
  EXPECT_EQ(session.push(other_cycle[2]).verdict, Verdict::other_session);  // the real copy did
}

TEST(SignedSessionTest, ReplayOfAnOldSessionActsAsARestartAndTheLiveOneWinsBack) {
  const auto key = common::SigningKey::generate();
  auto old_stream = grid_stream();
  old_stream.model_name = "old";
  const auto old_cycle = cycle_of(old_stream, &key);
  const auto live_cycle = cycle_of(grid_stream(), &key);
  Session session(verifying(key));
  run(session, live_cycle);
  ASSERT_EQ(session.state(), SessionState::complete);
  const auto live_id = session.session_id();
  // Old signed datagrams between live ones stay strangers (held a moment, then dropped).
  const auto strangers = session.counters().packets_other_session;
  for (std::size_t i = 0; i < 10; ++i) {
    EXPECT_FALSE(session.push(old_cycle[i]).session_changed);
    EXPECT_FALSE(session.push(live_cycle[i]).session_changed);
  }
  EXPECT_EQ(session.session_id(), live_id);
  EXPECT_EQ(session.counters().packets_other_session - strangers, 10u);
  // Two old announcements in a row look like a restart with the old broadcast: genuine, not forged.
  std::vector<Datagram> announces;
  for (const auto& d : old_cycle)
    if (proto::unframe(d)->header.type == proto::PacketType::announce) announces.push_back(d);
  ASSERT_GE(announces.size(), 2u);
  session.push(announces[0]);
  EXPECT_TRUE(session.push(announces[1]).session_changed);
  EXPECT_NE(session.session_id(), live_id);
  EXPECT_EQ(session.announce()->model_name, "old");
  // When the replay stops, a streak of the live broadcast takes over again.
  bool back = false;
  for (const auto& d : live_cycle) back = session.push(d).session_changed || back;
  EXPECT_TRUE(back);
  EXPECT_EQ(session.session_id(), live_id);
  EXPECT_EQ(session.counters().packets_forged, 0u);
}

}  // namespace
}  // namespace meshcast::client
