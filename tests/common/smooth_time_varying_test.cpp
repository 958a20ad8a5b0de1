#include "common/posture/smooth_time_varying.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/unicycle.hpp"
#include "validation_test_support.hpp"

namespace piconet::posture {
namespace {

// Largest distance from the goal in each window of `window` seconds.
std::vector<double> window_maxima(Pose p, const Pose& goal, double duration, double window) {
  const SmoothTimeVaryingGains gains{};
  const double dt = 0.01;
  SmoothTimeVaryingState state = initial_state(p, goal);
  const long steps = std::lround(duration / dt);
  const long per_window = std::lround(window / dt);
  std::vector<double> maxima;
  double worst = 0.0;
  for (long k = 0; k < steps; ++k) {
    const double t = static_cast<double>(k) * dt;
    worst = std::max(worst, std::hypot(p.x - goal.x, p.y - goal.y));
    if ((k + 1) % per_window == 0) {
      maxima.push_back(worst);
      worst = 0.0;
    }
    const SmoothTimeVaryingOutput out = smooth_time_varying(p, goal, t, state, gains);
    p = integrate(p, out.twist, dt);
    state = step(state, out, dt);
  }
  return maxima;
}

// The law converges slowly (the lateral error is removed at a rate that
// vanishes with it): from (-10, -10) the error falls below 0.25 m within
// 50 s and its envelope keeps shrinking (about 0.07 m after 300 s).
void expect_converging(const Pose& goal) {
  const std::vector<double> m = window_maxima(Pose{-10, -10, 0}, goal, 300.0, 50.0);
  ASSERT_EQ(m.size(), 6u);
  EXPECT_LT(m[1], 0.25);
  for (std::size_t i = 2; i < m.size(); ++i) EXPECT_LT(m[i], m[i - 1]) << "window " << i;
  EXPECT_LT(m.back(), 0.1);
}

TEST(SmoothTimeVarying, ErrorToTheOriginDecreasesOverTime) { expect_converging(Pose{0, 0, 0}); }

TEST(SmoothTimeVarying, ErrorToMinusTenTenDecreasesOverTime) {
  expect_converging(Pose{-10, 10, 0});
}

TEST(SmoothTimeVarying, RestsAtTheGoal) {
  const SmoothTimeVaryingOutput out =
      smooth_time_varying(Pose{1, 2, 0.5}, Pose{1, 2, 0.5}, 1.3, {0.0}, {});
  EXPECT_NEAR(out.twist.v, 0.0, 1e-15);
  EXPECT_NEAR(out.twist.omega, 0.0, 1e-15);
  EXPECT_NEAR(out.x_d_dot, 0.0, 1e-15);
}

// Recomputed from Eq. (13), (16), (50) in the goal frame.
TEST(SmoothTimeVarying, RecomputedFromTheEquations) {
  const SmoothTimeVaryingGains g{};
  const Pose goal{1.0, -1.0, std::numbers::pi / 2};
  // Goal frame: (x, y, theta) = (-1.5, 0.02, 0.3).
  const Pose robot{goal.x - 0.02, goal.y - 1.5, std::numbers::pi / 2 + 0.3};
  const double x = -1.5, y = 0.02, th = 0.3, t = 2.0, x_d = -1.2;
  const double e_1 = std::cos(th) * (x_d - x) - std::sin(th) * y;
  const double e_2 = -std::sin(th) * (x_d - x) - std::cos(th) * y;
  const double e_3 = -th;
  const double ek = std::exp(g.k_6 * e_2);
  const double v_d = -g.k_5 * x_d + (ek - 1) / (ek + 1) * std::sin(t);
  const SmoothTimeVaryingOutput out = smooth_time_varying(robot, goal, t, {x_d}, g);
  EXPECT_NEAR(out.x_d_dot, v_d, 1e-12);
  EXPECT_NEAR(out.twist.v, v_d * std::cos(e_3) + g.k_1 * e_1, 1e-12);
  EXPECT_NEAR(out.twist.omega, g.k_4 * v_d * std::sin(e_3) / e_3 * e_2 + g.k_3 * e_3, 1e-12);
}

TEST(SmoothTimeVarying, HeadingErrorZeroGuardIsFiniteAndContinuous) {
  const Pose goal{0, 0, 0};
  const Pose robot{-1.0, 0.5, 0.0};  // e_3 = 0 exactly
  const SmoothTimeVaryingOutput at_zero = smooth_time_varying(robot, goal, 1.0, {-0.8}, {});
  const SmoothTimeVaryingOutput near_zero =
      smooth_time_varying(Pose{-1.0, 0.5, 1e-9}, goal, 1.0, {-0.8}, {});
  EXPECT_TRUE(std::isfinite(at_zero.twist.omega));
  EXPECT_NEAR(at_zero.twist.omega, near_zero.twist.omega, 1e-8);
  EXPECT_NEAR(at_zero.twist.v, near_zero.twist.v, 1e-8);
}

TEST(SmoothTimeVarying, InitialStateIsTheRobotCoordinateAlongTheGoalAxis) {
  EXPECT_NEAR(initial_state(Pose{-10, -10, 0}, Pose{0, 0, 0}).x_d, -10.0, 1e-12);
  EXPECT_NEAR(initial_state(Pose{-10, -10, 0}, Pose{-10, 10, std::numbers::pi / 2}).x_d, -20.0,
              1e-12);
}

TEST(SmoothTimeVarying, StepIntegratesTheVirtualReference) {
  EXPECT_NEAR(step({1.0}, SmoothTimeVaryingOutput{{}, -2.0}, 0.01).x_d, 0.98, 1e-15);
}

std::string smooth_message(const SmoothTimeVaryingGains& g) {
  return piconet::test::validate_message(g);
}

TEST(SmoothTimeVaryingGains, ValidateNamesTheField) {
  EXPECT_EQ(smooth_message({}), "valid");
  EXPECT_EQ(smooth_message({.k_1 = -0.5}), "k_1 = -0.5: must be > 0");
  EXPECT_EQ(smooth_message({.k_3 = 0.0}), "k_3 = 0: must be > 0");
  EXPECT_EQ(smooth_message({.k_4 = -2.0}), "k_4 = -2: must be > 0");
  EXPECT_EQ(smooth_message({.k_5 = 0.0}), "k_5 = 0: must be > 0");
  EXPECT_EQ(smooth_message({.k_6 = -50.0}), "k_6 = -50: must be > 0");
}

}  // namespace
}  // namespace piconet::posture
