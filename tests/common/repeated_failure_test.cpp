// common::RepeatedFailure: a failure at every attempt is one warning when it starts, one a
// minute while it lasts, and one line when it ends.
#include "common/repeated_failure.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>

namespace {

using meshcast::common::RepeatedFailure;
using namespace std::chrono_literals;

// The default logger, writing "level: message" lines into a string for one test.
class LogCapture {
 public:
  LogCapture() : previous_(spdlog::default_logger()) {
    auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(text_);
    sink->set_pattern("%l: %v");
    spdlog::set_default_logger(std::make_shared<spdlog::logger>("capture", sink));
  }
  ~LogCapture() { spdlog::set_default_logger(previous_); }
  std::vector<std::string> lines() const {
    std::vector<std::string> out;
    std::istringstream in(text_.str());
    for (std::string line; std::getline(in, line);) out.push_back(line);
    return out;
  }

 private:
  std::shared_ptr<spdlog::logger> previous_;
  std::ostringstream text_;
};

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
