// common::RepeatedFailure: a failure at every attempt is one warning when it starts, one a
// minute while it lasts, and one line when it ends.
#include "common/repeated_failure.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <vector>

#include "tests/support/log_capture.hpp"

namespace {

using meshcast::common::RepeatedFailure;
using meshcast::testing::LogCapture;
using namespace std::chrono_literals;

TEST(RepeatedFailure, LogsTheStartOncePerIntervalAndTheEnd) {
  LogCapture log;
  RepeatedFailure failure("[main] send", "sending again", 60s);
  const auto t0 = RepeatedFailure::Clock::now();
  EXPECT_FALSE(failure.failing());
  for (int i = 0; i < 100; ++i) failure.failed("Network is unreachable", t0 + i * 100ms);  // 10 s
  EXPECT_TRUE(failure.failing());
  failure.failed("Network is unreachable", t0 + 61s);
  failure.failed("Network is unreachable", t0 + 62s);
  failure.succeeded();
  failure.succeeded();
  EXPECT_FALSE(failure.failing());
  failure.failed("No buffer space available", t0 + 70s);
  failure.succeeded();
  EXPECT_EQ(log.lines(), (std::vector<std::string>{
                             "warning: [main] send: Network is unreachable",
                             "warning: [main] send: Network is unreachable "
                             "(still failing: 100 more since the last warning)",
                             "info: [main] send: sending again after 102 failures",
                             "warning: [main] send: No buffer space available",
                             "info: [main] send: sending again after 1 failure",
                         }));
}

TEST(RepeatedFailure, SuccessAloneLogsNothing) {
  LogCapture log;
  RepeatedFailure failure("status", "written again", 60s);
  failure.succeeded();
  EXPECT_TRUE(log.lines().empty());
}

}  // namespace
