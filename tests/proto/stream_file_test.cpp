// Guards the .mcs container: round trip, and corruption is detected.
#include <gtest/gtest.h>

#include "proto/stream_file.hpp"
#include "test_streams.hpp"

namespace meshcast::proto {
namespace {

TEST(StreamFile, RoundTrip) {
  for (int bits : {8, 13, 16, 24}) {
    const Stream s = testing::make_stream(1234, bits, 100);
    auto decoded = decode_stream_file(encode_stream_file(s));
    ASSERT_TRUE(decoded.ok()) << to_string(decoded.error());
    EXPECT_EQ(*decoded, s);
  }
}

TEST(StreamFile, EmptyStreamRoundTrips) {
  const Stream s = testing::make_stream(0);
  auto decoded = decode_stream_file(encode_stream_file(s));
  ASSERT_TRUE(decoded.ok());
  EXPECT_EQ(*decoded, s);
}

TEST(StreamFile, EveryFlippedBitIsCaught) {
  const auto bytes = encode_stream_file(testing::make_stream(20));
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    auto copy = bytes;
    copy[i] ^= 0x10;
    EXPECT_FALSE(decode_stream_file(copy).ok()) << "byte " << i;
  }
}

TEST(StreamFile, EveryTruncationIsCaught) {
  const auto bytes = encode_stream_file(testing::make_stream(20));
  for (std::size_t n = 0; n < bytes.size(); ++n)
    EXPECT_FALSE(decode_stream_file(std::span(bytes).first(n)).ok()) << "length " << n;
}

}  // namespace
}  // namespace meshcast::proto
