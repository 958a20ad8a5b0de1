// Running error statistics against a two-pass computation.
#include "common/error_stats.hpp"
#include "property_test_support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <random>
#include <vector>

namespace piconet {
namespace {

using test::cases;

struct TwoPass {
  double mean, var, max;
};

// Mean first, then the mean squared deviation, in long double.
TwoPass two_pass(const std::vector<double>& xs) {
  long double sum = 0.0L;
  for (double x : xs) sum += x;
  const long double mean = sum / static_cast<long double>(xs.size());
  long double ss = 0.0L;
  for (double x : xs) ss += (x - mean) * (x - mean);
  return {static_cast<double>(mean), static_cast<double>(ss / static_cast<long double>(xs.size())),
          *std::max_element(xs.begin(), xs.end())};
}

TEST(RunningErrorStats, MatchesTwoPassOnRandomRuns) {
  std::mt19937_64 rng(31);
  std::uniform_int_distribution<int> length(1, 2000);
  std::exponential_distribution<double> error(3.0);
  for (int i = 0; i < cases(50); ++i) {
    std::vector<double> xs(static_cast<std::size_t>(length(rng)));
    for (double& x : xs) x = error(rng);
    RunningErrorStats stats;
    for (double x : xs) stats.add(x);
    const ErrorSummary s = stats.summary();
    const TwoPass ref = two_pass(xs);
    EXPECT_EQ(s.count, xs.size());
    EXPECT_NEAR(s.mean, ref.mean, 1e-12 * (1.0 + ref.mean));
    EXPECT_NEAR(s.var, ref.var, 1e-11 * (1.0 + ref.var));
    EXPECT_NEAR(s.std, std::sqrt(ref.var), 1e-11 * (1.0 + ref.var));
    EXPECT_NEAR(s.std * s.std, s.var, 1e-14);
    EXPECT_DOUBLE_EQ(s.max, ref.max);
    EXPECT_DOUBLE_EQ(s.final, xs.back());
  }
}

// A large offset with a tiny spread: the naive E[x^2] - E[x]^2 loses every
// digit here (1e8^2 = 1e16 leaves no room for a variance of 1e-6); Welford
// keeps it.
TEST(RunningErrorStats, IsStableUnderALargeOffset) {
  std::mt19937_64 rng(32);
  std::uniform_real_distribution<double> spread(-1e-3, 1e-3);
  std::vector<double> xs(10000);
  for (double& x : xs) x = 1e8 + spread(rng);
  RunningErrorStats stats;
  for (double x : xs) stats.add(x);
  const TwoPass ref = two_pass(xs);
  EXPECT_NEAR(stats.summary().var, ref.var, 1e-3 * ref.var);
  EXPECT_NEAR(stats.summary().var, 1e-6 / 3.0, 0.05 * 1e-6 / 3.0);  // uniform on +-1e-3
}

TEST(RunningErrorStats, EmptyAndSingleSample) {
  RunningErrorStats stats;
  const ErrorSummary empty = stats.summary();
  EXPECT_EQ(empty.count, 0u);
  EXPECT_EQ(empty.mean, 0.0);
  EXPECT_EQ(empty.var, 0.0);
  EXPECT_EQ(empty.max, 0.0);
  stats.add(0.25);
  const ErrorSummary one = stats.summary();
  EXPECT_NEAR(one.mean, 0.25, 1e-15);
  EXPECT_NEAR(one.var, 0.0, 1e-15);
  EXPECT_NEAR(one.std, 0.0, 1e-15);
  EXPECT_NEAR(one.max, 0.25, 1e-15);
  EXPECT_NEAR(one.final, 0.25, 1e-15);
}

// Population (divide by N), not sample (N - 1), statistics: {1, 3} has
// var 1, std 1; max and final are the largest and the last.
TEST(RunningErrorStats, IsThePopulationVariance) {
  RunningErrorStats stats;
  stats.add(3.0);
  stats.add(1.0);
  const ErrorSummary s = stats.summary();
  EXPECT_NEAR(s.mean, 2.0, 1e-15);
  EXPECT_NEAR(s.var, 1.0, 1e-15);
  EXPECT_NEAR(s.std, 1.0, 1e-15);
  EXPECT_NEAR(s.max, 3.0, 1e-15);
  EXPECT_NEAR(s.final, 1.0, 1e-15);
}

TEST(Percentile, NearestRankOfTheSortedSamples) {
  EXPECT_EQ(percentile({}, 50), 0.0);
  EXPECT_EQ(percentile({3.0}, 0), 3.0);
  EXPECT_EQ(percentile({3.0}, 100), 3.0);
  // 1..10 shuffled: the p-th percentile is the ceil(p n / 100)-th smallest.
  const std::vector<double> s = {7, 2, 9, 1, 10, 4, 3, 8, 6, 5};
  EXPECT_EQ(percentile(s, 50), 5.0);
  EXPECT_EQ(percentile(s, 51), 6.0);
  EXPECT_EQ(percentile(s, 99), 10.0);
  EXPECT_EQ(percentile(s, 100), 10.0);
  EXPECT_EQ(percentile(s, 0), 1.0);  // rank clamped to the first
}

}  // namespace
}  // namespace piconet
