// Guards client::ForgeryWatch: datagrams whose signature fails are a warning with their count, at
// most once a minute, and the last count of a flood that stops still comes out.
#include "client/forgery_watch.hpp"

#include <gtest/gtest.h>

#include <string>

namespace meshcast::client {
namespace {

using namespace std::chrono_literals;
using Clock = ForgeryWatch::Clock;

const std::string kWhy =
    ": someone on the group sends forgeries, or a server signs with another key than --verify-key's";

TEST(ForgeryWatch, AFloodIsOneWarningAMinuteWithItsCount) {
  const auto t0 = Clock::time_point{} + 1h;
  ForgeryWatch watch(t0, 60s);
  EXPECT_FALSE(watch.update(0, t0 + 1s));
  const auto first = watch.update(500, t0 + 2s);
  ASSERT_TRUE(first);
  EXPECT_EQ(*first, "500 datagrams failed signature verification in the last 1 s, and were dropped" + kWhy);
  for (int s = 3; s < 62; ++s) EXPECT_FALSE(watch.update(500 + 100 * (s - 2), t0 + s * 1s)) << s;
  const auto next = watch.update(6500, t0 + 62s);
  ASSERT_TRUE(next);
  EXPECT_EQ(*next, "6000 datagrams failed signature verification in the last 60 s, and were dropped" + kWhy);
  // At the first status rewrite after joining, the interval is short.
  ForgeryWatch early(t0, 60s);
  const auto first_look = early.update(43, t0 + 25ms);
  ASSERT_TRUE(first_look);
  EXPECT_EQ(*first_look, "43 datagrams failed signature verification in the last 25 ms, and were dropped" + kWhy);
}

TEST(ForgeryWatch, TheLastCountOfAFloodThatStopsComesOutWhenItsMinuteIsOver) {
  const auto t0 = Clock::time_point{} + 1h;
  ForgeryWatch watch(t0, 60s);
  ASSERT_TRUE(watch.update(500, t0 + 2s));
  EXPECT_FALSE(watch.update(800, t0 + 10s));
  for (int s = 11; s < 62; ++s) EXPECT_FALSE(watch.update(800, t0 + s * 1s)) << s;
  const auto last = watch.update(800, t0 + 62s);
  ASSERT_TRUE(last);
  EXPECT_EQ(*last, "300 datagrams failed signature verification in the last 60 s, and were dropped" + kWhy);
  // Quiet, then one: its interval starts at the last quiet look, not at the last warning.
  EXPECT_FALSE(watch.update(800, t0 + 199s));
  const auto one = watch.update(801, t0 + 200s);
  ASSERT_TRUE(one);
  EXPECT_EQ(*one, "1 datagram failed signature verification in the last 1 s, and was dropped" + kWhy);
}

}  // namespace
}  // namespace meshcast::client
