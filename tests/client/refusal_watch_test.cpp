// client::RefusalWatch: datagrams that come but that no session can be built from are one
// warning after a while, naming each kind with its likely cause, then one every interval.
#include "client/refusal_watch.hpp"

#include <gtest/gtest.h>

#include <string>

namespace meshcast::client {
namespace {

using namespace std::chrono_literals;
using Clock = RefusalWatch::Clock;

TEST(RefusalWatch, WarnsOnceRefusalsHaveLastedThenEveryInterval) {
  RefusalWatch watch(10s, 300s);
  const auto t0 = Clock::now();
  SessionCounters c;
  EXPECT_FALSE(watch.update(SessionState::listening, c, t0));
  c.packets_forged = 5;
  EXPECT_FALSE(watch.update(SessionState::listening, c, t0 + 1s));  // the first refusals
  c.packets_forged = 50;
  EXPECT_FALSE(watch.update(SessionState::listening, c, t0 + 10s));
  c.packets_forged = 60;
  const auto first = watch.update(SessionState::listening, c, t0 + 11s);
  ASSERT_TRUE(first);
  EXPECT_EQ(*first,
            "datagrams refused for 10 s, and no session yet: 60 forged (their signature "
            "fails with --verify-key: is it the server's public key?)");
  c.packets_forged = 70;
  EXPECT_FALSE(watch.update(SessionState::listening, c, t0 + 100s));
  c.packets_unsigned = 3;
  const auto again = watch.update(SessionState::listening, c, t0 + 311s);
  ASSERT_TRUE(again);
  EXPECT_NE(again->find("refused for 310 s, and no session yet: 10 forged (their"), std::string::npos) << *again;
  EXPECT_NE(again->find("; 3 unsigned (a sender on the group does not sign: give the server --sign-key, or drop "
                        "--verify-key here)"),
            std::string::npos)
      << *again;
}

TEST(RefusalWatch, NamesTheBufferAndTheCommonestInvalidReason) {
  RefusalWatch watch(10s, 300s);
  const auto t0 = Clock::now();
  SessionCounters c;
  c.packets_buffer_dropped = 4;
  c.base_over_buffer = 20480;
  c.packets_invalid = 3;
  c.invalid_by_error[static_cast<std::size_t>(proto::Error::bad_version)] = 2;
  c.invalid_by_error[static_cast<std::size_t>(proto::Error::bad_crc)] = 1;
  EXPECT_FALSE(watch.update(SessionState::listening, c, t0));
  c.packets_buffer_dropped = 8;
  const auto line = watch.update(SessionState::listening, c, t0 + 12s);
  ASSERT_TRUE(line);
  EXPECT_NE(line->find(": 8 over --buffer (the base mesh alone is 20480 bytes: raise --buffer); 3 invalid (mostly "
                       "unsupported version: a server of another meshcast version?)"),
            std::string::npos)
      << *line;
}

// Datagrams held until their announcement comes (a tune-in mid-cycle), or refusals once a
// session is adopted (noise beside a broadcast the client builds), are no cause for it.
TEST(RefusalWatch, SaysNothingWhileNothingIsRefusedOrOnceASessionIsAdopted) {
  RefusalWatch watch(10s, 300s);
  const auto t0 = Clock::now();
  SessionCounters c;
  c.packets_received = 1000;
  EXPECT_FALSE(watch.update(SessionState::listening, c, t0));
  EXPECT_FALSE(watch.update(SessionState::listening, c, t0 + 60s));
  c.packets_invalid = 10;
  EXPECT_FALSE(watch.update(SessionState::listening, c, t0 + 61s));
  EXPECT_FALSE(watch.update(SessionState::building, c, t0 + 62s));
  c.packets_invalid = 100;
  EXPECT_FALSE(watch.update(SessionState::building, c, t0 + 90s));
  // Listening again (a server gone, then noise): counted from there.
  EXPECT_FALSE(watch.update(SessionState::listening, c, t0 + 100s));
  c.packets_invalid = 101;
  EXPECT_FALSE(watch.update(SessionState::listening, c, t0 + 101s));
  c.packets_invalid = 102;
  const auto line = watch.update(SessionState::listening, c, t0 + 112s);
  ASSERT_TRUE(line);
  EXPECT_NE(line->find("refused for 11 s, and no session yet: 2 invalid (mostly "), std::string::npos) << *line;
}

}  // namespace
}  // namespace meshcast::client
