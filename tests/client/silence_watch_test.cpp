// SilenceWatch: a broadcast gone quiet is reported once, and its end once; rejoins come soon, then less often.
#include "client/silence_watch.hpp"

#include <gtest/gtest.h>

namespace meshcast::client {
namespace {

using namespace std::chrono_literals;
using Change = SilenceWatch::Change;

TEST(SilenceWatch, NothingSinceJoiningIsReportedOnceThenTheFirstDatagram) {
  const auto t0 = SilenceWatch::Clock::now();
  SilenceWatch watch(t0, 30s);
  EXPECT_EQ(watch.update(std::nullopt, t0 + 29s), Change::none);
  EXPECT_EQ(watch.update(std::nullopt, t0 + 30s), Change::never_heard);
  EXPECT_EQ(watch.update(std::nullopt, t0 + 90s), Change::none);
  EXPECT_EQ(watch.update(t0 + 95s, t0 + 96s), Change::heard_again);
  EXPECT_EQ(watch.last_silence(), 95s);
  EXPECT_EQ(watch.update(t0 + 96s, t0 + 97s), Change::none);
}

TEST(SilenceWatch, ABroadcastThatStopsIsReportedOnceItHasBeenQuietForTheInterval) {
  const auto t0 = SilenceWatch::Clock::now();
  SilenceWatch watch(t0, 30s);
  EXPECT_EQ(watch.update(t0 + 1s, t0 + 2s), Change::none);
  EXPECT_EQ(watch.update(t0 + 10s, t0 + 39s), Change::none);
  EXPECT_EQ(watch.update(t0 + 10s, t0 + 40s), Change::went_quiet);
  EXPECT_EQ(watch.update(t0 + 10s, t0 + 100s), Change::none);
  EXPECT_EQ(watch.update(t0 + 110s, t0 + 111s), Change::heard_again);
  EXPECT_EQ(watch.last_silence(), 100s);
  // Quiet again: a second report.
  EXPECT_EQ(watch.update(t0 + 110s, t0 + 140s), Change::went_quiet);
}

// Joining anew: once the silence has lasted the first wait, then after twice the wait before,
// at most every interval; a datagram starts the count again.
TEST(SilenceWatch, RejoinsComeSoonThenLessOftenUpToTheInterval) {
  const auto t0 = SilenceWatch::Clock::now();
  SilenceWatch watch(t0, 30s);
  EXPECT_EQ(watch.rejoin_due(std::nullopt, t0 + 4s, 5s), 0u);
  EXPECT_EQ(watch.rejoin_due(std::nullopt, t0 + 5s, 5s), 1u);
  EXPECT_EQ(watch.rejoin_due(std::nullopt, t0 + 14s, 5s), 0u);
  EXPECT_EQ(watch.rejoin_due(std::nullopt, t0 + 15s, 5s), 2u);  // 10 s after the first
  EXPECT_EQ(watch.rejoin_due(std::nullopt, t0 + 35s, 5s), 3u);  // 20 s
  EXPECT_EQ(watch.rejoin_due(std::nullopt, t0 + 64s, 5s), 0u);
  EXPECT_EQ(watch.rejoin_due(std::nullopt, t0 + 65s, 5s), 4u);  // 30 s, the most
  EXPECT_EQ(watch.rejoin_due(std::nullopt, t0 + 95s, 5s), 5u);
  // Datagrams came after the fifth rejoin, then stopped at 100 s: soon again.
  EXPECT_EQ(watch.rejoin_due(t0 + 96s, t0 + 97s, 5s), 0u);
  EXPECT_EQ(watch.rejoin_due(t0 + 100s, t0 + 104s, 5s), 0u);
  EXPECT_EQ(watch.rejoin_due(t0 + 100s, t0 + 105s, 5s), 1u);
  EXPECT_EQ(watch.rejoin_due(t0 + 100s, t0 + 115s, 5s), 2u);
}

// A first wait longer than the interval (a very slow broadcast) is the interval.
TEST(SilenceWatch, TheFirstWaitIsAtMostTheInterval) {
  const auto t0 = SilenceWatch::Clock::now();
  SilenceWatch watch(t0, 30s);
  EXPECT_EQ(watch.rejoin_due(std::nullopt, t0 + 29s, 60s), 0u);
  EXPECT_EQ(watch.rejoin_due(std::nullopt, t0 + 30s, 60s), 1u);
  EXPECT_EQ(watch.rejoin_due(std::nullopt, t0 + 60s, 60s), 2u);
}

}  // namespace
}  // namespace meshcast::client
