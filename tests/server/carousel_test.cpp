// Guards the §4 schedule: cycle order B S_0 … B S_(j-1), the mod-j grouping, every vertex
// packet exactly once per cycle, j = 1 as plain progressive transmission, the session id.
#include "server/carousel.hpp"

#include <algorithm>
#include <set>

#include <gtest/gtest.h>

#include "proto/announce.hpp"
#include "proto/datagram.hpp"
#include "proto/vertex_packet.hpp"
#include "tests/server/synthetic_stream.hpp"

using namespace meshcast;
using server::Carousel;
using server::testing::synthetic_stream;

namespace {

// What one datagram of the cycle is, decoded.
struct Slot {
  proto::PacketType type;
  std::uint32_t sequence;
  std::uint32_t chunk = 0;         // VERTICES only
  std::uint32_t packet_index = 0;  // VERTICES only
  std::uint32_t first_rank = 0;
  std::size_t vertices = 0;
};

std::vector<Slot> decode_cycle(const Carousel& carousel) {
  std::vector<Slot> slots;
  for (const auto& datagram : carousel.cycle()) {
    auto frame = proto::unframe(datagram);
    EXPECT_TRUE(frame.ok()) << proto::to_string(frame.error());
    if (!frame) continue;
    EXPECT_EQ(frame->header.session_id, carousel.session_id());
    Slot slot{frame->header.type, frame->header.sequence};
    if (slot.type == proto::PacketType::vertices) {
      auto packet = proto::decode_vertex_packet(frame->payload);
      EXPECT_TRUE(packet.ok());
      if (packet) {
        slot.chunk = packet->chunk_index;
        slot.packet_index = packet->packet_index;
        slot.first_rank = packet->first_rank;
        slot.vertices = packet->vertices.size();
      }
    } else if (slot.type == proto::PacketType::announce) {
      auto announce = proto::decode_announce(frame->payload);
      EXPECT_TRUE(announce.ok());
      if (announce) {
        EXPECT_EQ(*announce, carousel.announce());
      }
    }
    slots.push_back(slot);
  }
  return slots;
}

// n vertices in chunks of m (k = n / m); the tetrahedron base fits one BASE fragment.
proto::Packetized packets_for(std::size_t n = 120, std::uint32_t m = 10, std::size_t packet_size = 512) {
  return proto::packetize(synthetic_stream(n, m), packet_size);
}

}  // namespace

TEST(CarouselTest, SubSequencesGroupChunksModJInOrder) {
  using V = std::vector<std::vector<std::uint32_t>>;
  EXPECT_EQ(server::sub_sequences(10, 3), (V{{0, 3, 6, 9}, {1, 4, 7}, {2, 5, 8}}));
  EXPECT_EQ(server::sub_sequences(4, 1), (V{{0, 1, 2, 3}}));
  EXPECT_EQ(server::sub_sequences(2, 4), (V{{0}, {1}, {}, {}}));
  EXPECT_THROW(server::sub_sequences(3, 0), std::invalid_argument);
}

TEST(CarouselTest, CycleIsBaseThenSubSequenceJTimes) {
  // Big chunks of many vertices: several VERTICES packets per chunk.
  const auto packets = packets_for(2000, 200, 512);
  ASSERT_EQ(packets.chunks.size(), 10u);
  ASSERT_GT(packets.chunks[0].size(), 1u);
  const std::uint32_t j = 3;
  Carousel carousel(packets, j, 10'000'000);
  const auto slots = decode_cycle(carousel);
  ASSERT_EQ(slots.size(), carousel.cycle().size());

  const std::size_t fragments = packets.base_fragments.size();
  std::size_t pos = 0;
  for (const auto& sub_sequence : server::sub_sequences(10, j)) {
    ASSERT_LT(pos, slots.size());
    EXPECT_EQ(slots[pos++].type, proto::PacketType::announce);
    for (std::size_t f = 0; f < fragments; ++f) EXPECT_EQ(slots[pos++].type, proto::PacketType::base);
    for (std::uint32_t chunk : sub_sequence) {
      for (std::size_t p = 0; p < packets.chunks[chunk].size(); ++p) {
        ASSERT_LT(pos, slots.size());
        EXPECT_EQ(slots[pos].type, proto::PacketType::vertices);
        EXPECT_EQ(slots[pos].chunk, chunk);
        // Packets of a chunk keep their order.
        EXPECT_EQ(carousel.cycle()[pos], proto::frame({proto::PacketType::vertices, 0, carousel.session_id(),
                                                       static_cast<std::uint32_t>(pos)},
                                                      packets.chunks[chunk][p]));
        ++pos;
      }
    }
  }
  EXPECT_EQ(pos, slots.size());
  for (std::size_t i = 0; i < slots.size(); ++i) EXPECT_EQ(slots[i].sequence, i);
}

TEST(CarouselTest, EverySubSequenceHoldsOneResidueModJ) {
  const auto packets = packets_for(120, 10);
  for (std::uint32_t j : {1u, 2u, 3u, 5u, 12u}) {
    Carousel carousel(packets, j, 1'000'000);
    const auto slots = decode_cycle(carousel);
    int segment = -1;
    std::vector<std::uint32_t> order;
    for (const auto& slot : slots) {
      if (slot.type == proto::PacketType::announce) ++segment;
      if (slot.type != proto::PacketType::vertices) continue;
      EXPECT_EQ(slot.chunk % j, static_cast<std::uint32_t>(segment)) << "j=" << j;
      if (order.empty() || order.back() != slot.chunk) order.push_back(slot.chunk);
    }
    EXPECT_EQ(segment + 1, static_cast<int>(j));
    // Within a segment, chunks rise.
    for (std::size_t i = 1; i < order.size(); ++i) {
      if (order[i] % j == order[i - 1] % j) {
        EXPECT_GT(order[i], order[i - 1]);
      }
    }
  }
}

TEST(CarouselTest, EveryVertexPacketExactlyOncePerCycle) {
  const auto packets = packets_for(1000, 37, 700);
  for (std::uint32_t j : {1u, 4u, 7u, 27u}) {
    Carousel carousel(packets, j, 5'000'000);
    const auto slots = decode_cycle(carousel);
    std::multiset<std::uint32_t> indices;
    std::vector<int> rank_seen(1000, 0);
    std::size_t announces = 0;
    std::size_t bases = 0;
    for (const auto& slot : slots) {
      if (slot.type == proto::PacketType::announce) ++announces;
      if (slot.type == proto::PacketType::base) ++bases;
      if (slot.type != proto::PacketType::vertices) continue;
      indices.insert(slot.packet_index);
      for (std::size_t r = slot.first_rank; r < slot.first_rank + slot.vertices; ++r) ++rank_seen.at(r);
    }
    const auto& a = carousel.announce();
    EXPECT_EQ(indices.size(), a.vertex_packets);
    EXPECT_EQ(std::set<std::uint32_t>(indices.begin(), indices.end()).size(), a.vertex_packets) << "a duplicate";
    EXPECT_EQ(*indices.begin(), 0u);
    EXPECT_EQ(*indices.rbegin(), a.vertex_packets - 1);
    EXPECT_TRUE(std::all_of(rank_seen.begin(), rank_seen.end(), [](int c) { return c == 1; }));
    EXPECT_EQ(announces, j);
    EXPECT_EQ(bases, j * packets.base_fragments.size());
    EXPECT_EQ(a.j, j);
    EXPECT_EQ(a.packets_per_cycle, slots.size());
  }
}

TEST(CarouselTest, JOneIsPlainProgressiveTransmission) {
  const auto packets = packets_for(300, 25, 512);
  Carousel carousel(packets, 1, 2'000'000);
  const auto slots = decode_cycle(carousel);
  ASSERT_FALSE(slots.empty());
  EXPECT_EQ(slots[0].type, proto::PacketType::announce);
  std::size_t pos = 1;
  for (; pos <= packets.base_fragments.size(); ++pos) EXPECT_EQ(slots[pos].type, proto::PacketType::base);
  // Then every vertex in transmission order, coarse first.
  std::uint32_t next_rank = 0;
  for (; pos < slots.size(); ++pos) {
    ASSERT_EQ(slots[pos].type, proto::PacketType::vertices);
    EXPECT_EQ(slots[pos].first_rank, next_rank);
    next_rank += static_cast<std::uint32_t>(slots[pos].vertices);
  }
  EXPECT_EQ(next_rank, 300u);
}

TEST(CarouselTest, AnnounceCarriesTimingAndSizesAddUp) {
  const auto packets = packets_for(500, 50, 600);
  const std::uint64_t rate = 3'000'000;
  Carousel carousel(packets, 4, rate);
  std::uint64_t payload = 0;
  for (const auto& d : carousel.cycle()) {
    EXPECT_LE(d.size(), 600u);
    payload += d.size();
  }
  EXPECT_EQ(carousel.bytes_per_cycle(), payload);
  EXPECT_EQ(carousel.wire_bytes_per_cycle(), payload + 28 * carousel.cycle().size());
  const double expected_us = static_cast<double>(carousel.wire_bytes_per_cycle()) * 8e6 / rate;
  EXPECT_NEAR(static_cast<double>(carousel.announce().cycle_us), expected_us, 1.0);
  // (j - 1) extra copies of B per cycle.
  Carousel once(packets, 1, rate);
  EXPECT_EQ(carousel.bytes_per_cycle() - once.bytes_per_cycle(), 3 * carousel.base_bytes());
  EXPECT_EQ(carousel.announce().chunks, 10u);
}

TEST(CarouselTest, SessionIdIsAPureHashOfTheContent) {
  const auto packets = packets_for(200, 20);
  EXPECT_EQ(Carousel(packets, 2, 1'000'000).session_id(), Carousel(packets_for(200, 20), 2, 1'000'000).session_id());
  EXPECT_NE(Carousel(packets, 2, 1'000'000).session_id(), Carousel(packets, 3, 1'000'000).session_id());
  auto changed = synthetic_stream(200, 20);
  changed.vertices[150].position.x ^= 1;
  EXPECT_NE(Carousel(packets, 2, 1'000'000).session_id(),
            Carousel(proto::packetize(changed, 512), 2, 1'000'000).session_id());
  EXPECT_NE(Carousel(packets, 2, 1'000'000).session_id(), 0u);
}

TEST(CarouselTest, JForLatencyIsTheSmallestJThatMeetsIt) {
  using namespace std::chrono_literals;
  const auto packets = packets_for(2000, 20, 512);  // k = 100
  const std::uint64_t rate = 1'000'000;
  const auto full = server::segment_time(packets, 1, rate);
  for (auto latency : {full * 2, full, full / 2, full / 5, full / 17}) {
    const auto j = server::j_for_latency(packets, latency, rate);
    EXPECT_LE(server::segment_time(packets, j, rate), latency) << "j=" << j;
    if (j > 1) {
      EXPECT_GT(server::segment_time(packets, j - 1, rate), latency) << "j=" << j;
    }
  }
  EXPECT_EQ(server::j_for_latency(packets, full, rate), 1u);
  // Below the time of one B no j helps: the most repetitions the chunks allow.
  EXPECT_EQ(server::j_for_latency(packets, 1us, rate), 100u);
}

TEST(CarouselTest, JBeyondKIsClampedAndEmptyStreamsWork) {
  // More sub-sequences than chunks would only repeat B: the protocol caps j at k.
  Carousel more(packets_for(30, 10), 5, 1'000'000);  // k = 3
  EXPECT_EQ(more.announce().j, 3u);
  EXPECT_EQ(decode_cycle(more).size(), more.cycle().size());
  EXPECT_EQ(more.announce().packets_per_cycle, more.cycle().size());
  Carousel empty(proto::packetize(synthetic_stream(0, 4), 1200), 1, 1'000'000);
  EXPECT_EQ(empty.cycle().size(), 1 + empty.announce().base_fragments);
  EXPECT_THROW(Carousel(packets_for(), 0, 1'000'000), std::invalid_argument);
  EXPECT_THROW(Carousel(packets_for(), 1, 0), std::invalid_argument);
}
