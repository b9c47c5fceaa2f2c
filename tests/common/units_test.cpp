// Guards the rate, duration and size parsers behind every command line and config file,
// and the CLI11 validators beside them (common/cli_units.hpp).
#include "common/units.hpp"

#include <gtest/gtest.h>

#include "common/cli_units.hpp"

using namespace std::chrono_literals;
using meshcast::common::parse_duration;
using meshcast::common::parse_rate;
using meshcast::common::parse_size;

TEST(UnitsTest, RatesAreDecimalBitsPerSecond) {
  EXPECT_EQ(parse_rate("10M"), 10'000'000u);
  EXPECT_EQ(parse_rate("1.5G"), 1'500'000'000u);
  EXPECT_EQ(parse_rate("500k"), 500'000u);
  EXPECT_EQ(parse_rate("500K"), 500'000u);
  EXPECT_EQ(parse_rate("2000000"), 2'000'000u);
  EXPECT_EQ(parse_rate("0"), 0u);
  EXPECT_EQ(parse_rate("10Mbps"), 10'000'000u);
  EXPECT_EQ(parse_rate("10 Mbit/s"), 10'000'000u);
  EXPECT_EQ(parse_rate(" 64k "), 64'000u);
}

TEST(UnitsTest, MalformedRatesAreRejected) {
  for (const char* bad : {"", "M", "-10M", "+5", "10X", "10MM", "1e6", "ten", "10 M extra", "nan", "inf"}) {
    EXPECT_FALSE(parse_rate(bad)) << bad;
  }
  EXPECT_FALSE(parse_rate("99999999999T"));  // beyond 64 bits
}

TEST(UnitsTest, Durations) {
  EXPECT_EQ(parse_duration("500ms"), 500ms);
  EXPECT_EQ(parse_duration("2s"), 2s);
  EXPECT_EQ(parse_duration("1.5s"), 1500ms);
  EXPECT_EQ(parse_duration("100us"), 100us);
  EXPECT_EQ(parse_duration("2m"), 2min);
  EXPECT_EQ(parse_duration("1h"), 1h);
  EXPECT_EQ(parse_duration("3"), 3s);
  EXPECT_EQ(parse_duration("0.25"), 250ms);
  for (const char* bad : {"", "s", "-1s", "5 parsecs", "1x", "ms5"}) EXPECT_FALSE(parse_duration(bad)) << bad;
}

TEST(UnitsTest, SizesAreBinaryBytes) {
  EXPECT_EQ(parse_size("1200"), 1200u);
  EXPECT_EQ(parse_size("64M"), 64u << 20);
  EXPECT_EQ(parse_size("64k"), 64u << 10);
  EXPECT_EQ(parse_size("2KiB"), 2048u);
  EXPECT_EQ(parse_size("1G"), 1u << 30);
  EXPECT_EQ(parse_size("1MB"), 1u << 20);
  EXPECT_EQ(parse_size("512B"), 512u);
  for (const char* bad : {"", "k", "-5", "12Q", "1.2.3", "64Mi B"}) EXPECT_FALSE(parse_size(bad)) << bad;
}

TEST(UnitsTest, FormatRate) {
  EXPECT_EQ(meshcast::common::format_rate(10e6), "10 Mbit/s");
  EXPECT_EQ(meshcast::common::format_rate(1.25e9), "1.25 Gbit/s");
  EXPECT_EQ(meshcast::common::format_rate(512), "512 bit/s");
}

// The validators as a tool sees them: a value in the range passes, anything else is one line.
TEST(CliUnitsTest, FiniteRangeRefusesNaN) {
  CLI::App app{"test", "tool"};
  double loss = 0;
  app.add_option("--loss", loss)->check(meshcast::common::finite_range(0.0, 1.0));
  const auto parse = [&](const char* value) {
    const char* argv[] = {"tool", "--loss", value};
    try {
      app.parse(3, argv);
    } catch (const CLI::ParseError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(parse("0.25"), "");
  EXPECT_EQ(loss, 0.25);
  EXPECT_EQ(parse("1"), "");
  EXPECT_EQ(parse("nan"), "--loss: not a number: nan");
  EXPECT_EQ(parse("-NaN"), "--loss: not a number: -NaN");
  EXPECT_NE(parse("1.5").find("not in range"), std::string::npos);
  EXPECT_NE(parse("inf").find("not in range"), std::string::npos);
}

TEST(CliUnitsTest, NotNegativeRefusesWhatCli11WouldWrap) {
  CLI::App app{"test", "tool"};
  std::uint64_t seed = 0;
  app.add_option("--seed", seed)->check(meshcast::common::not_negative());
  const char* wrapped[] = {"tool", "--seed", "-1"};
  EXPECT_THROW(app.parse(3, wrapped), CLI::ValidationError);
  const char* top[] = {"tool", "--seed", "18446744073709551615"};
  app.parse(3, top);
  EXPECT_EQ(seed, 18446744073709551615u);
}
