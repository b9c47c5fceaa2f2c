// SilenceWatch: a broadcast gone quiet is reported once, and its end once.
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

}  // namespace
}  // namespace meshcast::client
