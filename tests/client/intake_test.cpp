// Guards the queue between the client's socket and rebuild threads: full at its item count or
// at its byte cap, whichever comes first, so that big datagrams (or a forged announcement of a
// huge model) cannot make it hold gigabytes for a rebuild that falls behind.
#include "client/intake.hpp"

#include <gtest/gtest.h>

#include <string>

#include "proto/packetizer.hpp"
#include "server/carousel.hpp"
#include "tests/server/synthetic_stream.hpp"

namespace meshcast::client {
namespace {

TEST(BoundedQueueTest, FullAtItsItemCountOrItsBytesWhicheverComesFirst) {
  BoundedQueue<std::string> by_items(2, 1000);
  EXPECT_TRUE(by_items.try_push("a", 10));
  EXPECT_TRUE(by_items.try_push("b", 10));
  EXPECT_TRUE(by_items.full());
  EXPECT_FALSE(by_items.try_push("c", 10));
  EXPECT_EQ(by_items.drops(), 1u);

  BoundedQueue<std::string> by_bytes(100, 1000);
  EXPECT_TRUE(by_bytes.try_push("a", 600));
  EXPECT_FALSE(by_bytes.full());
  EXPECT_TRUE(by_bytes.try_push("b", 600));  // taken while under the cap: 1200, one item over
  EXPECT_TRUE(by_bytes.full());
  EXPECT_FALSE(by_bytes.try_push("c", 1));
  EXPECT_EQ(by_bytes.bytes(), 1200u);
  EXPECT_EQ(by_bytes.pop_for(std::chrono::milliseconds(0)), "a");  // popping gives its bytes back
  EXPECT_EQ(by_bytes.bytes(), 600u);
  EXPECT_TRUE(by_bytes.try_push("d", 1));
}

TEST(BoundedQueueTest, AnItemLargerThanTheCapStillEntersAnEmptyQueue) {
  BoundedQueue<int> queue(10, 100);
  EXPECT_TRUE(queue.try_push(1, 5000));  // a base mesh larger than the cap must not wait forever
  EXPECT_FALSE(queue.try_push(2, 1));
  EXPECT_EQ(queue.pop_for(std::chrono::milliseconds(0)), 1);
  EXPECT_EQ(queue.bytes(), 0u);
  queue.close();
  EXPECT_FALSE(queue.try_push(3, 1));
}

// A cycle of 65000-byte datagrams (about 10k vertices each) into a queue nobody reads: it stops at
// its byte cap plus one datagram's worth, far below its item count, and the rest are dropped
// before the session marks them seen.
TEST(IntakeTest, TheQueueHoldsAtMostItsByteCapPlusOneItem) {
  const auto stream = server::testing::synthetic_stream(400000, 16384);
  const server::Carousel carousel(proto::packetize(stream, 65000), 1, 100'000'000);
  const std::size_t cap = 1u << 20;
  WorkQueue queue(16384, cap);
  Intake intake({}, queue);
  std::size_t largest = 0;
  for (const auto& datagram : carousel.cycle()) {
    const auto before = queue.bytes();
    intake.on_datagram(datagram);
    largest = std::max(largest, queue.bytes() - before);
  }
  EXPECT_TRUE(queue.full());
  EXPECT_GT(queue.bytes(), cap);
  EXPECT_LE(queue.bytes(), cap + largest);
  EXPECT_LT(queue.size(), 16384u);
  EXPECT_LT(queue.size(), carousel.cycle().size() / 2);
  EXPECT_GT(intake.view().queue_drops, 0u);
  // What the queue counts is what the work holds: at least its decoded vertices.
  std::size_t vertices = 0;
  std::size_t bytes = 0;
  while (auto work = queue.pop_for(std::chrono::milliseconds(0))) {
    for (const auto& packet : work->event.vertices) vertices += packet.vertices.size();
    bytes += memory_bytes(*work);
  }
  EXPECT_GE(bytes, vertices * sizeof(proto::StreamVertex));
  EXPECT_GT(vertices, 0u);
}

}  // namespace
}  // namespace meshcast::client
