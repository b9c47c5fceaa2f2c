// Guards SessionChangeLog: a few changes a minute one line each, a storm one warning and a count, which comes
// out when its minute is over (or at exit) even if no change follows.
#include "client/session_change_log.hpp"

#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/support/log_capture.hpp"

using meshcast::client::SessionChangeLog;
using namespace std::chrono_literals;

TEST(SessionChangeLog, AStormIsOneWarningAndACount) {
  meshcast::testing::LogCapture log;
  SessionChangeLog changes;
  const auto t0 = SessionChangeLog::Clock::time_point{} + 1h;
  for (unsigned i = 0; i < SessionChangeLog::kPerMinute + 100; ++i)
    changes.changed("m" + std::to_string(i), t0 + i * 1ms);
  changes.changed("later", t0 + 61s);
  const auto lines = log.lines();
  ASSERT_EQ(lines.size(), SessionChangeLog::kPerMinute + 3);
  EXPECT_EQ(lines.front(), "info: session changed to m0");
  EXPECT_EQ(lines[SessionChangeLog::kPerMinute - 1], "info: session changed to m9");
  EXPECT_EQ(lines[SessionChangeLog::kPerMinute].rfind("warning: session changed to m10: more than 10 changes", 0), 0u);
  EXPECT_EQ(lines[SessionChangeLog::kPerMinute + 1],
            "info: 100 more session changes in that minute, not logged one by one");
  EXPECT_EQ(lines.back(), "info: session changed to later");
}

TEST(SessionChangeLog, AFewAMinuteAreEachALine) {
  meshcast::testing::LogCapture log;
  SessionChangeLog changes;
  const auto t0 = SessionChangeLog::Clock::time_point{} + 1h;
  for (int i = 0; i < 30; ++i) changes.changed("m", t0 + i * 10s);  // 6 a minute
  EXPECT_EQ(log.lines(), std::vector<std::string>(30, "info: session changed to m"));
}

// The count comes out once the minute is over, whether or not another change comes.
TEST(SessionChangeLog, AStormThatStopsIsCountedWhenItsMinuteIsOver) {
  meshcast::testing::LogCapture log;
  SessionChangeLog changes;
  const auto t0 = SessionChangeLog::Clock::time_point{} + 1h;
  for (unsigned i = 0; i < SessionChangeLog::kPerMinute + 5; ++i) changes.changed("m", t0 + i * 1ms);
  changes.tick(t0 + 30s);
  ASSERT_EQ(log.lines().size(), SessionChangeLog::kPerMinute + 1) << "the minute is not over yet";
  changes.tick(t0 + 60s);
  changes.tick(t0 + 61s);
  changes.flush(t0 + 90s);
  const auto lines = log.lines();
  ASSERT_EQ(lines.size(), SessionChangeLog::kPerMinute + 2);
  EXPECT_EQ(lines.back(), "info: 5 more session changes in that minute, not logged one by one");
}

// At exit the minute not yet over says its count, once.
TEST(SessionChangeLog, FlushAtExitCountsTheMinuteSoFar) {
  meshcast::testing::LogCapture log;
  SessionChangeLog changes;
  const auto t0 = SessionChangeLog::Clock::time_point{} + 1h;
  for (unsigned i = 0; i < SessionChangeLog::kPerMinute + 7; ++i) changes.changed("m", t0 + i * 1s);
  changes.flush(t0 + 20s);
  changes.flush(t0 + 21s);
  const auto lines = log.lines();
  ASSERT_EQ(lines.size(), SessionChangeLog::kPerMinute + 2);
  EXPECT_EQ(lines.back(), "info: 7 more session changes in the last 20 s, not logged one by one");
  // And a quiet client says nothing.
  SessionChangeLog quiet;
  quiet.tick(t0 + 2min);
  quiet.flush(t0 + 3min);
  EXPECT_EQ(log.lines().size(), lines.size());
}
