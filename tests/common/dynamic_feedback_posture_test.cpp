#include "common/posture/dynamic_feedback_posture.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "common/unicycle.hpp"
#include "validation_test_support.hpp"

namespace piconet::posture {
namespace {

double posture_run_to_goal(Pose p, const Pose& goal, double duration) {
  const DynamicFeedbackPostureGains gains{};
  const double dt = 0.01;
  tracking::DynamicFeedbackState state = initial_state(p, goal, gains);
  const long steps = std::lround(duration / dt);
  for (long k = 0; k < steps; ++k) {
    const tracking::DynamicFeedbackOutput out = dynamic_feedback_posture(p, goal, state, gains);
    p = integrate(p, out.twist, dt);
    state = tracking::step(state, out, dt);
  }
  return std::hypot(p.x - goal.x, p.y - goal.y);
}

TEST(DynamicFeedbackPosture, ReachesTheOriginFromMinusTenMinusTen) {
  EXPECT_LT(posture_run_to_goal(Pose{-10, -10, 0}, Pose{0, 0, 0}, 15.0), 1e-2);
}

TEST(DynamicFeedbackPosture, ReachesMinusTenTenFromMinusTenMinusTen) {
  EXPECT_LT(posture_run_to_goal(Pose{-10, -10, 0}, Pose{-10, 10, 0}, 15.0), 1e-2);
}

TEST(DynamicFeedbackPosture, ReachesAGoalBehindTheRobot) {
  EXPECT_LT(posture_run_to_goal(Pose{3, 1, 0.3}, Pose{-2, 0, 1.0}, 15.0), 1e-2);
}

TEST(DynamicFeedbackPosture, InitialStatePointsTowardsTheGoal) {
  const DynamicFeedbackPostureGains gains{};
  EXPECT_NEAR(initial_state(Pose{-10, -10, 0}, Pose{0, 0, 0}, gains).xi, gains.xi_0, 0.0);
  EXPECT_NEAR(initial_state(Pose{-10, -10, std::numbers::pi}, Pose{0, 0, 0}, gains).xi, -gains.xi_0,
              0.0);
  // Goal frame rotated by pi: what is ahead stays ahead.
  EXPECT_NEAR(initial_state(Pose{-10, 0, 0}, Pose{0, 0, std::numbers::pi}, gains).xi, gains.xi_0,
              0.0);
}

// In goal coordinates x'' + k_d1 x' + k_p1 x = 0 and y'' + k_d2 y' + k_p2 y = 0
// (Eq. 20 with Eq. 32-34). Start with xi = 1 along x, so x'(0) = 1, y'(0) = 0.
TEST(DynamicFeedbackPosture, GoalCoordinatesObeyTheDesignedSecondOrderEquations) {
  const DynamicFeedbackPostureGains gains{};        // roots -1, -2 and -3, -4
  const Pose goal{1.0, 2.0, std::numbers::pi / 2};  // goal x axis = world y axis
  const double dt = 1e-4;
  // Goal-frame start (x, y) = (-2, 0.5), heading 0 in the goal frame.
  Pose p{goal.x - 0.5, goal.y - 2.0, std::numbers::pi / 2};
  tracking::DynamicFeedbackState state{1.0};
  // Overdamped roots l1, l2: z(t) = A e^{l1 t} + B e^{l2 t}.
  auto analytic = [](double l1, double l2, double z0, double dz0, double t) {
    const double a = (dz0 - l2 * z0) / (l1 - l2);
    const double b = z0 - a;
    return a * std::exp(l1 * t) + b * std::exp(l2 * t);
  };
  for (long k = 0; k <= 15000; ++k) {
    const double t = static_cast<double>(k) * dt;
    if (k % 5000 == 0) {
      const Pose local = relative_pose(goal, p);
      EXPECT_NEAR(local.x, analytic(-1.0, -2.0, -2.0, 1.0, t), 5e-4) << t;
      EXPECT_NEAR(local.y, analytic(-3.0, -4.0, 0.5, 0.0, t), 5e-4) << t;
    }
    const tracking::DynamicFeedbackOutput out = dynamic_feedback_posture(p, goal, state, gains);
    p = integrate(p, out.twist, dt);
    state = tracking::step(state, out, dt);
  }
}

TEST(DynamicFeedbackPosture, AtRestTheGuardGivesFiniteInputsAndVEqualsXi) {
  const DynamicFeedbackPostureGains gains{};
  const tracking::DynamicFeedbackOutput out =
      dynamic_feedback_posture(Pose{-10, -10, 0}, Pose{0, 0, 0}, {0.0}, gains);
  // v = xi = 0: the guard is only in omega's denominator.
  EXPECT_NEAR(out.twist.v, 0.0, 0.0);
  EXPECT_TRUE(std::isfinite(out.twist.omega));
  // p' = xi (cos, sin) = 0, so r = (-k_p1 x, -k_p2 y) = (20, 120): a = r_1,
  // omega = r_2 / xi_min.
  EXPECT_NEAR(out.a, 2.0 * 10, 1e-12);
  EXPECT_NEAR(out.twist.omega, 12.0 * 10 / gains.xi_min, 1e-6);
  const tracking::DynamicFeedbackOutput in_band =
      dynamic_feedback_posture(Pose{-10, -10, 0}, Pose{0, 0, 0}, {-4e-4}, gains);
  EXPECT_NEAR(in_band.twist.v, -4e-4, 0.0);
  EXPECT_NEAR(in_band.a, 2.0 * 10 - 3.0 * (-4e-4), 1e-12);
  EXPECT_NEAR(in_band.twist.omega, 12.0 * 10 / -gains.xi_min, 1e-6);
}

// The Fig. 18 and 19 runs (60 s, dt 0.01 s): xi enters the guard band as the
// robot nears the goal and the run still ends at the law's own error, with
// no creep at +-xi_min (which left 6e-6 and 1.1e-5 m when the guard also
// set v).
TEST(DynamicFeedbackPosture, InsideTheGuardBandTheRobotStopsAtTheGoal) {
  const DynamicFeedbackPostureGains gains{};
  const double dt = 0.01;
  for (const Pose& goal : {Pose{0, 0, 0}, Pose{-10, 10, 0}}) {
    Pose p{-10, -10, 0};
    tracking::DynamicFeedbackState state = initial_state(p, goal, gains);
    long in_band = 0;
    for (long k = 0; k < 6000; ++k) {
      if (std::abs(state.xi) < gains.xi_min) ++in_band;
      const tracking::DynamicFeedbackOutput out = dynamic_feedback_posture(p, goal, state, gains);
      EXPECT_NEAR(out.twist.v, state.xi, 0.0);
      p = integrate(p, out.twist, dt);
      state = tracking::step(state, out, dt);
    }
    EXPECT_GT(in_band, 1000) << goal.y;
    EXPECT_LT(std::hypot(p.x - goal.x, p.y - goal.y), 1e-8) << goal.y;
  }
}

std::string posture_message(const DynamicFeedbackPostureGains& g) {
  return piconet::test::validate_message(g);
}

TEST(DynamicFeedbackPostureGains, ValidateNamesTheField) {
  EXPECT_EQ(posture_message({}), "valid");
  EXPECT_EQ(posture_message({.k_p1 = -1.0}), "k_p1 = -1: must be > 0");
  EXPECT_EQ(posture_message({.k_d1 = 0.0}), "k_d1 = 0: must be > 0");
  EXPECT_EQ(posture_message({.k_p2 = -12.0}), "k_p2 = -12: must be > 0");
  EXPECT_EQ(posture_message({.k_d2 = -7.0}), "k_d2 = -7: must be > 0");
  EXPECT_EQ(posture_message({.xi_min = -1e-3}), "xi_min = -0.001: must be > 0");
  EXPECT_EQ(posture_message({.xi_0 = 0.0}), "xi_0 = 0: must be > 0");
}

}  // namespace
}  // namespace piconet::posture
