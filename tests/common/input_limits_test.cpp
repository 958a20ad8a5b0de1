// Input limits: the applied input stays within them, keeps the commanded
// curvature and sign, and is the command itself, bit for bit, within them.
#include "common/input_limits.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "property_test_support.hpp"

namespace piconet {
namespace {

TEST(InputLimits, WithinTheLimitsTheCommandIsAppliedAsIs) {
  const InputLimits limits{1.0, 2.0};
  for (const Twist u : {Twist{0.0, 0.0}, Twist{1.0, 2.0}, Twist{-1.0, -2.0}, Twist{0.3, -1.9}}) {
    const Twist a = saturate(u, limits);
    EXPECT_EQ(a, u);
  }
  EXPECT_EQ(saturate(Twist{50.0, -120.0}, InputLimits{}), (Twist{50.0, -120.0}));
}

TEST(InputLimits, BothLimitsHoldAndTheCurvatureIsKept) {
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> cmd(-200.0, 200.0), lim(0.05, 5.0);
  for (int i = 0; i < test::cases(2000); ++i) {
    InputLimits limits;
    if (rng() % 4 != 0) limits.v_max = lim(rng);
    if (rng() % 4 != 0) limits.omega_max = lim(rng);
    const Twist u{cmd(rng), cmd(rng)};
    const Twist a = saturate(u, limits);
    EXPECT_LE(std::abs(a.v), limits.v_max.value_or(INFINITY));
    EXPECT_LE(std::abs(a.omega), limits.omega_max.value_or(INFINITY));
    // The same direction in (v, omega): a = s u with 0 < s <= 1.
    EXPECT_NEAR(a.v * u.omega - a.omega * u.v, 0.0,
                1e-12 * (std::abs(u.v) + std::abs(u.omega)) * (std::abs(a.v) + std::abs(a.omega)));
    EXPECT_GE(a.v * u.v, 0.0);
    EXPECT_GE(a.omega * u.omega, 0.0);
    EXPECT_LE(std::abs(a.v), std::abs(u.v));
    EXPECT_LE(std::abs(a.omega), std::abs(u.omega));
    // And the largest such input: one of the limits is reached.
    const bool v_at = limits.v_max && std::abs(a.v) >= *limits.v_max * (1 - 1e-12);
    const bool w_at = limits.omega_max && std::abs(a.omega) >= *limits.omega_max * (1 - 1e-12);
    const bool within = (!limits.v_max || std::abs(u.v) <= *limits.v_max) &&
                        (!limits.omega_max || std::abs(u.omega) <= *limits.omega_max);
    EXPECT_TRUE(within || v_at || w_at) << u.v << " " << u.omega;
  }
}

TEST(InputLimits, ATurnOnTheSpotStaysOne) {
  const Twist a = saturate(Twist{0.0, 10.0}, InputLimits{1.0, 2.0});
  EXPECT_EQ(a.v, 0.0);
  EXPECT_DOUBLE_EQ(a.omega, 2.0);
}

}  // namespace
}  // namespace piconet
