#include "net/timestamp.hpp"

#include <sys/time.h>

#include <gtest/gtest.h>

namespace piconet::net {
namespace {

TEST(Timestamp, WallClockIsMicrosecondsSinceTheEpoch) {
  // Recomputed independently with gettimeofday().
  timeval before{}, after{};
  ::gettimeofday(&before, nullptr);
  const auto us = wall_clock_us();
  ::gettimeofday(&after, nullptr);
  const std::int64_t lo = std::int64_t{before.tv_sec} * 1'000'000 + before.tv_usec;
  const std::int64_t hi = std::int64_t{after.tv_sec} * 1'000'000 + after.tv_usec;
  EXPECT_GE(us, lo - 1000);  // 1 ms of slack for clock granularity
  EXPECT_LE(us, hi + 1000);
}

TEST(Timestamp, SteadyClockNeverGoesBackAndMeasuresASleep) {
  const auto a = steady_clock_us();
  std::int64_t prev = a;
  for (int i = 0; i < 1000; ++i) {
    const auto t = steady_clock_us();
    EXPECT_GE(t, prev);
    prev = t;
  }
  timespec ts{0, 20'000'000};  // 20 ms
  ::nanosleep(&ts, nullptr);
  EXPECT_GE(steady_clock_us() - a, 20'000);
}

TEST(Timestamp, ElapsedSeconds) {
  EXPECT_NEAR(elapsed_seconds(1'000'000, 3'500'000), 2.5, 1e-12);
  EXPECT_NEAR(elapsed_seconds(5, 2), -3e-6, 1e-15);
}

}  // namespace
}  // namespace piconet::net
