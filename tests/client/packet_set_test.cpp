// Guards the session's held-packet bitmap (client/packet_set.hpp): exact membership, and memory
// that follows the packets held rather than the count announced.
#include "client/packet_set.hpp"

#include <gtest/gtest.h>

using meshcast::client::PacketSet;

TEST(PacketSet, HoldsExactlyWhatWasInserted) {
  PacketSet set;
  const std::uint32_t indices[] = {0, 1, 63, 64, 4095, 4096, 123456, 0xffffffffu};
  for (auto i : indices) EXPECT_FALSE(set.contains(i));
  for (auto i : indices) set.insert(i);
  for (auto i : indices) EXPECT_TRUE(set.contains(i)) << i;
  for (auto i : {2u, 62u, 65u, 4094u, 4097u, 123455u, 123457u, 0xfffffffeu}) EXPECT_FALSE(set.contains(i)) << i;
  set.insert(64);  // twice: still one member
  EXPECT_TRUE(set.contains(64));
  EXPECT_FALSE(set.contains(65));
}

// A forged announcement of 2^28 packets, then one packet at each end: two pages, not 32 MiB.
TEST(PacketSet, MemoryFollowsThePacketsHeld) {
  PacketSet set;
  EXPECT_EQ(set.pages(), 0u);
  set.insert(0);
  set.insert((1u << 28) - 1);
  EXPECT_EQ(set.pages(), 2u);
  EXPECT_LT(set.memory_bytes(), 4096u);
  // A real model's 8,800 packets of 188 vertices (1.66M): three pages.
  PacketSet real;
  for (std::uint32_t i = 0; i < 8800; ++i) real.insert(i);
  EXPECT_EQ(real.pages(), 3u);
  for (std::uint32_t i = 0; i < 8800; ++i) ASSERT_TRUE(real.contains(i));
  EXPECT_FALSE(real.contains(8800));
}
