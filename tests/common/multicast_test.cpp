// Guards group parsing ("ADDR:PORT", "[V6]:PORT", multicast only) behind --group.
#include "common/multicast.hpp"

#include <gtest/gtest.h>

using meshcast::common::parse_group;

TEST(MulticastTest, ParsesIpv4AndIpv6Groups) {
  std::string error;
  auto v4 = parse_group("239.255.0.1:5000", &error);
  ASSERT_TRUE(v4) << error;
  EXPECT_EQ(v4->address.to_string(), "239.255.0.1");
  EXPECT_EQ(v4->port, 5000);
  EXPECT_EQ(v4->to_string(), "239.255.0.1:5000");
  auto v6 = parse_group("[ff15::1]:6000", &error);
  ASSERT_TRUE(v6) << error;
  EXPECT_TRUE(v6->address.is_v6());
  EXPECT_EQ(v6->port, 6000);
  EXPECT_EQ(v6->to_string(), "[ff15::1]:6000");
}

TEST(MulticastTest, RejectsWhatIsNotAMulticastGroup) {
  for (const char* bad : {"10.0.0.1:5000", "239.255.0.1", "239.255.0.1:0", "239.255.0.1:70000", "239.255.0.1:x",
                          "ff15::1:5000", "[ff15::1]", "[2001:db8::1]:5000", "host:5000", ""}) {
    std::string error;
    EXPECT_FALSE(parse_group(bad, &error)) << bad;
    EXPECT_FALSE(error.empty()) << bad;
  }
  EXPECT_FALSE(parse_group("10.0.0.1:5000", nullptr));
}
