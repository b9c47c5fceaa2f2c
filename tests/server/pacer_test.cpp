// Guards the token bucket: long-run rate (headers counted), bursts bounded by the
// bucket, no credit hoarded while idle, late wake-ups within the catch-up cost no rate.
#include "server/pacer.hpp"

#include <deque>
#include <random>

#include <gtest/gtest.h>

using meshcast::server::Pacer;
using namespace std::chrono_literals;

namespace {

Pacer::Clock::time_point t0() { return Pacer::Clock::time_point(1h); }

// Sends `payload`-byte datagrams as soon as allowed for `duration`, waking `lateness`
// after each wait (simulated time). Returns the wire bytes sent.
std::uint64_t run(Pacer& pacer, std::size_t payload, std::chrono::nanoseconds duration,
                  std::chrono::nanoseconds lateness, std::size_t overhead = 28) {
  auto now = t0();
  std::uint64_t wire = 0;
  while (now < t0() + duration) {
    if (pacer.try_send(payload, now)) {
      wire += payload + overhead;
    } else {
      now += pacer.wait(payload, now) + lateness;
    }
  }
  return wire;
}

}  // namespace

TEST(PacerTest, StartsWithAFullBucketThenHoldsBack) {
  Pacer pacer(8'000'000, 4 * 1228, 28, t0());  // 1 byte per µs
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(pacer.try_send(1200, t0())) << i;
  EXPECT_FALSE(pacer.try_send(1200, t0()));
  EXPECT_EQ(pacer.wait(1200, t0()), 1228us);
  EXPECT_FALSE(pacer.try_send(1200, t0() + 1227us));
  EXPECT_TRUE(pacer.try_send(1200, t0() + 1228us));
}

TEST(PacerTest, WaitIsZeroExactlyWhenASendWouldSucceed) {
  Pacer pacer(1'000'000, 3000, 28, t0());
  std::mt19937 rng(3);
  auto now = t0();
  for (int i = 0; i < 2000; ++i) {
    now += std::chrono::microseconds(rng() % 3000);
    const std::size_t size = 100 + rng() % 1100;
    const bool may = pacer.wait(size, now) == 0ns;
    EXPECT_EQ(pacer.try_send(size, now), may);
  }
}

TEST(PacerTest, LongRunRateCountsHeaders) {
  for (std::uint64_t rate : {1'000'000ull, 10'000'000ull, 200'000'000ull, 1'000'000'000ull}) {
    for (std::size_t overhead : {28u, 48u}) {
      const std::uint64_t burst = 4 * 1248;
      Pacer pacer(rate, burst, overhead, t0());
      // The bucket starts full: one burst on top of the rate.
      const auto wire = run(pacer, 1200, 10s, 0ns, overhead) - burst;
      const double achieved = static_cast<double>(wire) * 8 / 10.0;
      EXPECT_NEAR(achieved / static_cast<double>(rate), 1.0, 0.001) << rate << " overhead " << overhead;
    }
  }
}

TEST(PacerTest, LateWakeUpsWithinTheCatchUpCostNoRate) {
  const std::uint64_t rate = 200'000'000;
  const auto burst = meshcast::server::default_burst_bytes(rate, 1228);
  // 3 ms late on every wake-up: far beyond the 250 µs burst, within the 20 ms catch-up.
  Pacer with(rate, burst, 28, t0(), 20ms);
  EXPECT_NEAR(static_cast<double>(run(with, 1200, 2s, 3ms)) * 8 / 2.0 / rate, 1.0, 0.01);
  // Without catch-up the same lateness costs most of the rate: the test can tell.
  Pacer without(rate, burst, 28, t0());
  EXPECT_LT(static_cast<double>(run(without, 1200, 2s, 3ms)) * 8 / 2.0 / rate, 0.5);
}

TEST(PacerTest, WaitForTokensWaitsForABurst) {
  Pacer pacer(8'000'000, 4 * 1228, 28, t0(), 20ms);  // 1 byte per µs
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(pacer.try_send(1200, t0()));
  EXPECT_EQ(pacer.wait(1200, t0()), 1228us);
  EXPECT_EQ(pacer.wait_for_tokens(4 * 1228, t0()), 4 * 1228us);
  // Then four go at once, and no more: an on-time wake-up sends one burst.
  const auto later = t0() + 4 * 1228us;
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(pacer.try_send(1200, later)) << i;
  EXPECT_FALSE(pacer.try_send(1200, later));
}

TEST(PacerTest, BurstsStayWithinTheBucket) {
  const std::uint64_t rate = 10'000'000;
  const std::uint64_t burst = 4 * 1228;
  Pacer pacer(rate, burst, 28, t0());
  // Random sends and pauses; over every window, bytes <= rate × window + bucket + one datagram.
  std::mt19937 rng(11);
  std::deque<std::pair<Pacer::Clock::time_point, std::uint64_t>> sent;
  auto now = t0();
  for (int i = 0; i < 20000; ++i) {
    now += std::chrono::microseconds(rng() % 2000);
    while (pacer.try_send(1200, now)) sent.emplace_back(now, 1228);
  }
  for (std::size_t a = 0; a < sent.size(); a += 37) {
    std::uint64_t bytes = 0;
    for (std::size_t b = a; b < sent.size() && b < a + 400; ++b) {
      bytes += sent[b].second;
      const double window_s = std::chrono::duration<double>(sent[b].first - sent[a].first).count();
      ASSERT_LE(static_cast<double>(bytes), window_s * rate / 8 + burst + 1228 + 1) << a << ".." << b;
    }
  }
}

TEST(PacerTest, IdleTimeDoesNotHoardCredit) {
  Pacer pacer(1'000'000, 2 * 1228, 28, t0());
  EXPECT_TRUE(pacer.try_send(1200, t0()));
  EXPECT_TRUE(pacer.try_send(1200, t0()));
  // An hour idle refills the bucket, not more.
  const auto later = t0() + 1h;
  EXPECT_TRUE(pacer.try_send(1200, later));
  EXPECT_TRUE(pacer.try_send(1200, later));
  EXPECT_FALSE(pacer.try_send(1200, later));
}

TEST(PacerTest, ADatagramLargerThanTheBucketStillGoes) {
  Pacer pacer(1'000'000, 500, 28, t0());
  EXPECT_TRUE(pacer.try_send(9000, t0()));
  // The debt is paid first: (9028 - 500) bytes at 125 kB/s, then the bucket refills to 500.
  EXPECT_FALSE(pacer.try_send(9000, t0() + 60ms));
  EXPECT_TRUE(pacer.try_send(9000, t0() + 73ms));
}

TEST(PacerTest, RejectsZeroRate) { EXPECT_THROW(Pacer(0, 1000, 28, t0()), std::invalid_argument); }
