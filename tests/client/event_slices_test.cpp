// Guards slice_event: the slices, applied in order, do what the whole event does.
#include "client/event_slices.hpp"

#include <gtest/gtest.h>

namespace meshcast::client {
namespace {

std::vector<proto::VertexPacket> packets(std::uint32_t first, std::uint32_t count) {
  std::vector<proto::VertexPacket> out(count);
  for (std::uint32_t i = 0; i < count; ++i) out[i].packet_index = first + i;
  return out;
}

std::vector<std::uint32_t> indices(const std::vector<proto::VertexPacket>& packets) {
  std::vector<std::uint32_t> out;
  for (const auto& p : packets) out.push_back(p.packet_index);
  return out;
}

TEST(EventSlicesTest, ASmallEventStaysWhole) {
  Event whole;
  whole.verdict = Verdict::accepted;
  whole.session_changed = true;
  whole.base = proto::BaseMesh{};
  whole.vertices = packets(0, 4);
  whole.complete = true;
  const auto slices = slice_event(std::move(whole), 4);
  ASSERT_EQ(slices.size(), 1u);
  EXPECT_TRUE(slices[0].session_changed);
  EXPECT_TRUE(slices[0].base);
  EXPECT_EQ(indices(slices[0].vertices), (std::vector<std::uint32_t>{0, 1, 2, 3}));
  EXPECT_TRUE(slices[0].complete);
}

// The old session's packets go into the old model first, as plain vertex events; then the
// session change with the new base and no vertices; then the new vertices, complete last.
TEST(EventSlicesTest, OldVerticesComeFirstThenTheChangeThenTheNewVertices) {
  Event whole;
  whole.verdict = Verdict::accepted;
  whole.old_vertices = packets(100, 5);
  whole.session_changed = true;
  whole.base = proto::BaseMesh{};
  whole.vertices = packets(0, 3);
  whole.complete = true;
  const auto slices = slice_event(std::move(whole), 2);
  ASSERT_EQ(slices.size(), 6u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_FALSE(slices[i].session_changed) << i;
    EXPECT_FALSE(slices[i].base) << i;
    EXPECT_TRUE(slices[i].old_vertices.empty()) << i;
    EXPECT_FALSE(slices[i].complete) << i;
  }
  EXPECT_EQ(indices(slices[0].vertices), (std::vector<std::uint32_t>{100, 101}));
  EXPECT_EQ(indices(slices[1].vertices), (std::vector<std::uint32_t>{102, 103}));
  EXPECT_EQ(indices(slices[2].vertices), (std::vector<std::uint32_t>{104}));
  EXPECT_TRUE(slices[3].session_changed);
  EXPECT_TRUE(slices[3].base);
  EXPECT_TRUE(slices[3].vertices.empty());
  EXPECT_FALSE(slices[3].complete);
  EXPECT_EQ(indices(slices[4].vertices), (std::vector<std::uint32_t>{0, 1}));
  EXPECT_FALSE(slices[4].complete);
  EXPECT_EQ(indices(slices[5].vertices), (std::vector<std::uint32_t>{2}));
  EXPECT_TRUE(slices[5].complete);
}

}  // namespace
}  // namespace meshcast::client
