// Guards the decoders against hostile input: each malformed case yields its typed error.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <functional>

#include "proto/announce.hpp"
#include "proto/base_blob.hpp"
#include "proto/base_fragment.hpp"
#include "proto/crc32c.hpp"
#include "proto/datagram.hpp"
#include "proto/packetizer.hpp"
#include "proto/vertex_packet.hpp"
#include "test_streams.hpp"

namespace meshcast::proto {
namespace {

using Bytes = std::vector<std::uint8_t>;

template <class T>
void put(Bytes& b, std::size_t offset, T value) {
  std::memcpy(b.data() + offset, &value, sizeof value);  // x86-64 is little-endian, as the wire
}

struct Case {
  const char* name;
  std::function<Bytes()> make;
  Error expected;
};

// --- framing -------------------------------------------------------------------------

Bytes valid_datagram() { return frame({PacketType::vertices, 0, 42, 7}, Bytes(10, 0xAB)); }

// Patches a header field, then recomputes the CRC so only the patched field is wrong.
Bytes patched_datagram(std::size_t offset, std::uint8_t value) {
  Bytes b = valid_datagram();
  b[offset] = value;
  put(b, b.size() - 4, crc32c(std::span(b).first(b.size() - 4)));
  return b;
}

TEST(Malformed, Datagrams) {
  const std::vector<Case> cases = {
      {"empty", [] { return Bytes{}; }, Error::truncated},
      {"shorter than header and trailer", [] { return Bytes(27, 0); }, Error::truncated},
      {"wrong magic", [] { return patched_datagram(0, 'X'); }, Error::bad_magic},
      {"wrong version", [] { return patched_datagram(4, 2); }, Error::bad_version},
      {"unknown type", [] { return patched_datagram(5, 9); }, Error::bad_type},
      {"type zero", [] { return patched_datagram(5, 0); }, Error::bad_type},
      {"unknown flag", [] { return patched_datagram(6, 0x80); }, Error::bad_reserved},
      {"reserved header bytes", [] { return patched_datagram(22, 1); }, Error::bad_reserved},
      {"length says more", [] { return patched_datagram(20, 11); }, Error::bad_length},
      {"length says less", [] { return patched_datagram(20, 9); }, Error::bad_length},
      {"one payload bit flipped", [] { auto b = valid_datagram(); b[30] ^= 1; return b; }, Error::bad_crc},
      {"trailer damaged", [] { auto b = valid_datagram(); b.back() ^= 0xFF; return b; }, Error::bad_crc},
      {"extra byte", [] { auto b = valid_datagram(); b.push_back(0); return b; }, Error::bad_length},
  };
  for (const auto& c : cases) {
    auto r = unframe(c.make());
    EXPECT_FALSE(r.ok()) << c.name;
    EXPECT_EQ(r.error(), c.expected) << c.name << ": got " << to_string(r.error());
  }
}

// --- ANNOUNCE ------------------------------------------------------------------------

// Field offsets in an announcement of the 5-character name "tetra".
constexpr std::size_t kBox = 6, kQuant = 54, kBaseVertices = 55, kChunks = 75, kJ = 79, kBlobSize = 91,
                      kPacketsPerCycle = 99, kFlip = 111;

Bytes valid_announce() { return encode_announce(packetize(testing::make_stream(40), kDefaultPacketSize).announce); }

Bytes announce_with(std::function<void(Bytes&)> patch) {
  Bytes b = valid_announce();
  patch(b);
  return b;
}

TEST(Malformed, Announcements) {
  ASSERT_TRUE(decode_announce(valid_announce()).ok());
  const std::vector<Case> cases = {
      {"empty", [] { return Bytes{}; }, Error::truncated},
      {"cut in half", [] { auto b = valid_announce(); b.resize(b.size() / 2); return b; }, Error::truncated},
      {"trailing byte", [] { auto b = valid_announce(); b.push_back(0); return b; }, Error::bad_length},
      {"name longer than the payload", [] { return announce_with([](Bytes& b) { b[0] = 250; }); }, Error::truncated},
      {"name with a slash", [] { return announce_with([](Bytes& b) { b[2] = '/'; }); }, Error::bad_name},
      {"name with a control byte", [] { return announce_with([](Bytes& b) { b[3] = '\n'; }); }, Error::bad_name},
      {"NaN in the box", [] { return announce_with([](Bytes& b) { put(b, kBox, std::nan("")); }); },
       Error::non_finite},
      {"infinite box", [] { return announce_with([](Bytes& b) { put(b, kBox + 24, double(INFINITY)); }); },
       Error::non_finite},
      {"inverted box", [] { return announce_with([](Bytes& b) { put(b, kBox, 5.0); }); }, Error::bad_box},
      {"7 quantization bits", [] { return announce_with([](Bytes& b) { b[kQuant] = 7; }); }, Error::bad_quant_bits},
      {"25 quantization bits", [] { return announce_with([](Bytes& b) { b[kQuant] = 25; }); },
       Error::bad_quant_bits},
      {"no base vertices", [] { return announce_with([](Bytes& b) { put<std::uint32_t>(b, kBaseVertices, 0); }); },
       Error::count_out_of_range},
      {"absurd base vertices", [] {
         return announce_with([](Bytes& b) { put<std::uint32_t>(b, kBaseVertices, 0xFFFFFFFF); });
       }, Error::count_out_of_range},
      {"chunk count disagrees", [] { return announce_with([](Bytes& b) { put<std::uint32_t>(b, kChunks, 3); }); },
       Error::count_out_of_range},
      {"j is zero", [] { return announce_with([](Bytes& b) { put<std::uint32_t>(b, kJ, 0); }); },
       Error::count_out_of_range},
      {"j beyond the chunk count", [] { return announce_with([](Bytes& b) { put<std::uint32_t>(b, kJ, 1000); }); },
       Error::count_out_of_range},
      {"absurd blob size", [] {
         return announce_with([](Bytes& b) { put<std::uint32_t>(b, kBlobSize, 0xFFFFFFF0); });
       }, Error::too_large},
      {"packets per cycle disagree", [] {
         return announce_with([](Bytes& b) { put<std::uint32_t>(b, kPacketsPerCycle, 1); });
       }, Error::count_out_of_range},
      {"NaN flip threshold", [] { return announce_with([](Bytes& b) { put(b, kFlip, std::nanf("")); }); },
       Error::non_finite},
      {"negative flip threshold", [] { return announce_with([](Bytes& b) { put(b, kFlip + 4, -1.0f); }); },
       Error::count_out_of_range},
  };
  for (const auto& c : cases) {
    auto r = decode_announce(c.make());
    EXPECT_FALSE(r.ok()) << c.name;
    EXPECT_EQ(r.error(), c.expected) << c.name << ": got " << to_string(r.error());
  }
}

// --- BASE fragments and the base blob -------------------------------------------------

Bytes valid_fragment() {
  static const Bytes blob(3000, 7);
  return fragment_blob(blob, kMinPacketSize)[1];
}

Bytes valid_blob() { return encode_base_blob(testing::make_stream(0).base, 16); }

TEST(Malformed, BaseFragments) {
  ASSERT_TRUE(decode_base_fragment(valid_fragment()).ok());
  const std::vector<Case> cases = {
      {"header cut", [] { return Bytes(15, 0); }, Error::truncated},
      {"no bytes", [] { auto b = valid_fragment(); b.resize(16); return b; }, Error::count_out_of_range},
      {"count zero", [] { auto b = valid_fragment(); put<std::uint32_t>(b, 4, 0); return b; },
       Error::count_out_of_range},
      {"index past count", [] { auto b = valid_fragment(); put<std::uint32_t>(b, 0, 99); return b; },
       Error::index_out_of_range},
      {"offset past blob", [] { auto b = valid_fragment(); put<std::uint32_t>(b, 12, 2999); return b; },
       Error::index_out_of_range},
      {"offset wraps around", [] { auto b = valid_fragment(); put<std::uint32_t>(b, 12, 0xFFFFFFFF); return b; },
       Error::index_out_of_range},
  };
  for (const auto& c : cases) {
    auto r = decode_base_fragment(c.make());
    EXPECT_FALSE(r.ok()) << c.name;
    EXPECT_EQ(r.error(), c.expected) << c.name << ": got " << to_string(r.error());
  }
}

TEST(Malformed, BaseBlobs) {
  ASSERT_TRUE(decode_base_blob(valid_blob(), 16).ok());
  // Tetrahedron at 16 bits: 12 count bytes, 24 position bytes, then 2-bit face indices.
  const std::vector<Case> cases = {
      {"counts cut", [] { return Bytes(11, 0); }, Error::truncated},
      {"two vertices", [] { auto b = valid_blob(); put<std::uint32_t>(b, 0, 2); return b; },
       Error::count_out_of_range},
      {"absurd vertex count", [] { auto b = valid_blob(); put<std::uint32_t>(b, 0, 0x7FFFFFFF); return b; },
       Error::count_out_of_range},
      {"no faces", [] { auto b = valid_blob(); put<std::uint32_t>(b, 4, 0); return b; }, Error::count_out_of_range},
      {"too many feature edges", [] { auto b = valid_blob(); put<std::uint32_t>(b, 8, 13); return b; },
       Error::count_out_of_range},
      {"more faces than bytes", [] { auto b = valid_blob(); put<std::uint32_t>(b, 4, 400); return b; },
       Error::truncated},
      {"trailing byte", [] { auto b = valid_blob(); b.push_back(0); return b; }, Error::bad_length},
      {"face index past the vertices", [] {
         BaseMesh base = testing::make_stream(0).base;
         base.positions.push_back({});  // 5 vertices: 3-bit indices, so 7 is encodable
         base.feature_vertex.push_back(false);
         base.faces[2][1] = 7;
         return encode_base_blob(base, 16);
       }, Error::index_out_of_range},
  };
  for (const auto& c : cases) {
    auto r = decode_base_blob(c.make(), 16);
    EXPECT_FALSE(r.ok()) << c.name;
    EXPECT_EQ(r.error(), c.expected) << c.name << ": got " << to_string(r.error());
  }
  EXPECT_EQ(decode_base_blob(valid_blob(), 30).error(), Error::bad_quant_bits);
}

// --- VERTICES ------------------------------------------------------------------------

Bytes valid_vertices() {
  return encode_vertex_packet({3, 1, 40, 16, testing::make_stream(10).vertices});
}

TEST(Malformed, VertexPackets) {
  ASSERT_TRUE(decode_vertex_packet(valid_vertices()).ok());
  const std::vector<Case> cases = {
      {"header cut", [] { return Bytes(15, 0); }, Error::truncated},
      {"count zero", [] { auto b = valid_vertices(); put<std::uint16_t>(b, 12, 0); return b; },
       Error::count_out_of_range},
      {"count beyond the datagram", [] { auto b = valid_vertices(); put<std::uint16_t>(b, 12, 60000); return b; },
       Error::truncated},
      {"count below the bytes", [] { auto b = valid_vertices(); put<std::uint16_t>(b, 12, 9); return b; },
       Error::bad_length},
      {"30 quantization bits", [] { auto b = valid_vertices(); b[14] = 30; return b; }, Error::bad_quant_bits},
      {"reserved byte", [] { auto b = valid_vertices(); b[15] = 1; return b; }, Error::bad_reserved},
      {"rank beyond any stream", [] { auto b = valid_vertices(); put<std::uint32_t>(b, 8, 0xFFFFFFFA); return b; },
       Error::index_out_of_range},
  };
  for (const auto& c : cases) {
    auto r = decode_vertex_packet(c.make());
    EXPECT_FALSE(r.ok()) << c.name;
    EXPECT_EQ(r.error(), c.expected) << c.name << ": got " << to_string(r.error());
  }
}

}  // namespace
}  // namespace meshcast::proto
