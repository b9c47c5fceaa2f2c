// SilenceWatch: a broadcast gone quiet is reported once, and its end once; a rejoin is due every interval of it.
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

// Joining anew: once the silence has lasted the interval, then every interval more; a
// datagram starts the count again.
TEST(SilenceWatch, ARejoinIsDueEveryIntervalOfSilence) {
  const auto t0 = SilenceWatch::Clock::now();
  SilenceWatch watch(t0, 30s);
  EXPECT_EQ(watch.rejoin_due(std::nullopt, t0 + 29s), 0u);
  EXPECT_EQ(watch.rejoin_due(std::nullopt, t0 + 30s), 1u);
  EXPECT_EQ(watch.rejoin_due(std::nullopt, t0 + 31s), 0u);
  EXPECT_EQ(watch.rejoin_due(std::nullopt, t0 + 59s), 0u);
  EXPECT_EQ(watch.rejoin_due(std::nullopt, t0 + 60s), 2u);
  // Datagrams came after the second rejoin, then stopped at 70 s.
  EXPECT_EQ(watch.rejoin_due(t0 + 61s, t0 + 62s), 0u);
  EXPECT_EQ(watch.rejoin_due(t0 + 70s, t0 + 99s), 0u);
  EXPECT_EQ(watch.rejoin_due(t0 + 70s, t0 + 100s), 1u);
  EXPECT_EQ(watch.rejoin_due(t0 + 70s, t0 + 130s), 2u);
}

}  // namespace
}  // namespace meshcast::client
