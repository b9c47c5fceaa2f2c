// Guards the wire format: every packet type and the framing survive a round trip.
#include <gtest/gtest.h>

#if defined(__x86_64__)
#include <cpuid.h>
#endif

#include "proto/announce.hpp"
#include "proto/base_blob.hpp"
#include "proto/base_fragment.hpp"
#include "proto/crc32c.hpp"
#include "proto/datagram.hpp"
#include "proto/packetizer.hpp"
#include "proto/quantizer.hpp"
#include "proto/vertex_packet.hpp"
#include "test_streams.hpp"

namespace meshcast::proto {
namespace {

TEST(Crc32c, MatchesTheStandardCheckValue) {
  const std::string check = "123456789";
  EXPECT_EQ(crc32c({reinterpret_cast<const std::uint8_t*>(check.data()), check.size()}), 0xE3069283u);
}

#if defined(__x86_64__)
// XGETBV(1): the parts of the register state in use (bit 2: the upper halves of ymm0-15,
// bit 6: the upper halves of zmm0-15); 0 where the CPU cannot tell.
std::uint64_t vector_state_in_use() {
  unsigned a, b, c, d;
  if (!__get_cpuid(1, &a, &b, &c, &d) || !(c & bit_OSXSAVE)) return 0;
  if (!__get_cpuid_count(0xD, 1, &a, &b, &c, &d) || !(a & 4)) return 0;
  std::uint32_t lo, hi;
  asm volatile("xgetbv" : "=a"(lo), "=d"(hi) : "c"(1));
  return (std::uint64_t{hi} << 32) | lo;
}
#endif

// ISA-L's AVX-512 CRC leaves them in use, which slows every legacy-SSE instruction after it
// (proto/crc32c.cpp): crc32c clears them.
TEST(Crc32c, LeavesNoUpperVectorHalvesInUse) {
#if defined(__x86_64__)
  const std::vector<std::uint8_t> datagram(1200, 7);
  const std::uint32_t crc = crc32c(datagram);
  const std::uint64_t in_use = vector_state_in_use();  // before anything else runs
  EXPECT_NE(crc, 0u);
  EXPECT_EQ(in_use & 0x44, 0u);
#else
  GTEST_SKIP() << "x86-64 only";
#endif
}

TEST(Datagram, RoundTripKeepsHeaderAndPayload) {
  const std::vector<std::uint8_t> payload = {1, 2, 3, 4, 5};
  Header h{PacketType::vertices, 0, 0x0123456789ABCDEFull, 77};
  const auto bytes = frame(h, payload);
  ASSERT_EQ(bytes.size(), kHeaderSize + payload.size() + kTrailerSize);
  auto f = unframe(bytes);
  ASSERT_TRUE(f.ok()) << to_string(f.error());
  EXPECT_EQ(f->header.type, PacketType::vertices);
  EXPECT_EQ(f->header.session_id, h.session_id);
  EXPECT_EQ(f->header.sequence, 77u);
  EXPECT_EQ(std::vector<std::uint8_t>(f->payload.begin(), f->payload.end()), payload);
}

TEST(Announce, RoundTrip) {
  auto packets = packetize(testing::make_stream(50), kDefaultPacketSize);
  Announce a = packets.announce;
  a.cycle_us = 123456;
  auto decoded = decode_announce(encode_announce(a));
  ASSERT_TRUE(decoded.ok()) << to_string(decoded.error());
  EXPECT_EQ(*decoded, a);
}

TEST(BaseBlob, RoundTripAtEveryQuantizationWidth) {
  for (int bits = kMinQuantBits; bits <= kMaxQuantBits; ++bits) {
    const Stream s = testing::make_stream(0, bits);
    auto decoded = decode_base_blob(encode_base_blob(s.base, bits), bits);
    ASSERT_TRUE(decoded.ok()) << bits << ": " << to_string(decoded.error());
    EXPECT_EQ(*decoded, s.base);
  }
}

TEST(BaseFragment, FragmentsReassembleTheBlob) {
  std::vector<std::uint8_t> blob(5000);
  for (std::size_t i = 0; i < blob.size(); ++i) blob[i] = static_cast<std::uint8_t>(i * 31);
  const auto fragments = fragment_blob(blob, kMinPacketSize);
  ASSERT_GT(fragments.size(), 1u);
  std::vector<std::uint8_t> rebuilt(blob.size());
  for (const auto& payload : fragments) {
    EXPECT_LE(payload.size() + kHeaderSize + kTrailerSize, kMinPacketSize);
    auto f = decode_base_fragment(payload);
    ASSERT_TRUE(f.ok());
    EXPECT_EQ(f->count, fragments.size());
    std::copy(f->bytes.begin(), f->bytes.end(), rebuilt.begin() + f->offset);
  }
  EXPECT_EQ(rebuilt, blob);
}

TEST(VertexPacket, RoundTripAtEveryQuantizationWidth) {
  for (int bits = kMinQuantBits; bits <= kMaxQuantBits; ++bits) {
    const Stream s = testing::make_stream(37, bits);
    VertexPacket p{9, 2, 100, static_cast<std::uint8_t>(bits), s.vertices};
    auto decoded = decode_vertex_packet(encode_vertex_packet(p));
    ASSERT_TRUE(decoded.ok()) << bits << ": " << to_string(decoded.error());
    EXPECT_EQ(*decoded, p);
  }
}

TEST(VertexPacket, CapacityFillsButNeverExceedsThePacketSize) {
  for (std::size_t size : {kMinPacketSize, kDefaultPacketSize, std::size_t{9000}, kMaxPacketSize}) {
    for (int bits : {8, 16, 24}) {
      const std::size_t n = vertices_per_packet(size, bits);
      VertexPacket p;
      p.quant_bits = static_cast<std::uint8_t>(bits);
      p.vertices.resize(n);
      const std::size_t datagram = encode_vertex_packet(p).size() + kHeaderSize + kTrailerSize;
      EXPECT_LE(datagram, size);
      p.vertices.resize(n + 1);
      if (n < 0xFFFF) {
        EXPECT_GT(encode_vertex_packet(p).size() + kHeaderSize + kTrailerSize, size);
      }
    }
  }
  // PROTOCOL.md states 188 vertices per 1200-byte datagram at 16 bits.
  EXPECT_EQ(vertices_per_packet(kDefaultPacketSize, 16), 188u);
}

TEST(Packetizer, ChunksAreNeverStraddledAndRanksAreContiguous) {
  const Stream s = testing::make_stream(1000, 16, 250);
  const auto packets = packetize(s, kMinPacketSize);
  ASSERT_EQ(packets.chunks.size(), 4u);
  std::uint32_t next_rank = 0, next_index = 0;
  for (std::size_t c = 0; c < packets.chunks.size(); ++c) {
    for (const auto& payload : packets.chunks[c]) {
      auto p = decode_vertex_packet(payload);
      ASSERT_TRUE(p.ok());
      EXPECT_EQ(p->chunk_index, c);
      EXPECT_EQ(p->packet_index, next_index++);
      EXPECT_EQ(p->first_rank, next_rank);
      EXPECT_EQ(p->first_rank / 250, (p->first_rank + p->vertices.size() - 1) / 250);
      for (std::size_t i = 0; i < p->vertices.size(); ++i) EXPECT_EQ(p->vertices[i], s.vertices[next_rank + i]);
      next_rank += static_cast<std::uint32_t>(p->vertices.size());
    }
  }
  EXPECT_EQ(next_rank, 1000u);
  EXPECT_EQ(packets.announce.vertex_packets, next_index);
  EXPECT_EQ(packets.announce.chunks, 4u);
}

TEST(Quantizer, ErrorIsAtMostHalfAStepAndOutOfBoxClamps) {
  const Box box{{-1, 0, 10}, {1, 5, 11}};
  const Quantizer q(box, 12);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < 1000; ++i) {
    std::array<double, 3> p;
    for (int a = 0; a < 3; ++a) p[a] = box.min[a] + u(rng) * (box.max[a] - box.min[a]);
    const auto back = q.dequantize(q.quantize(p));
    for (int a = 0; a < 3; ++a) EXPECT_LE(std::abs(back[a] - p[a]), q.step()[a] / 2 + 1e-12);
  }
  const auto clamped = q.quantize({100, -100, std::nan("")});
  EXPECT_EQ(clamped.x, q.max_level());
  EXPECT_EQ(clamped.y, 0u);
  EXPECT_EQ(clamped.z, 0u);
}

TEST(Quantizer, BoundingBoxHoldsEveryPointWithPadding) {
  const std::vector<std::array<double, 3>> points = {{0, 0, 0}, {1, 2, 0}};
  const Box box = bounding_box(points);
  for (int a = 0; a < 3; ++a) EXPECT_LT(box.min[a], box.max[a]);
  EXPECT_LT(box.min[0], 0.0);
  EXPECT_GT(box.max[1], 2.0);
}

}  // namespace
}  // namespace meshcast::proto
