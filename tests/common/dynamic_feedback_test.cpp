#include "common/tracking/dynamic_feedback.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "common/unicycle.hpp"
#include "validation_test_support.hpp"

namespace piconet::tracking {
namespace {

TEST(DynamicFeedback, ZeroErrorGivesTheFeedforwardAndTheTrajectoryAcceleration) {
  const Trajectory tr = eight_trajectory();
  for (double t : {0.0, 10.0, 77.0}) {
    const Reference ref = feedforward(t, tr, Direction::kForward);
    const DynamicFeedbackOutput out =
        dynamic_feedback(Pose{ref.x_d, ref.y_d, ref.theta_d}, {ref.v_d}, ref, {});
    EXPECT_NEAR(out.twist.v, ref.v_d, 1e-15);
    EXPECT_NEAR(out.twist.omega, ref.omega_d, 1e-14);
    // r = p_d'': a is its component along the heading, d|p_d'|/dt.
    const FlatOutput& f = ref.flat;
    EXPECT_NEAR(out.a, (f.dp.x * f.ddp.x + f.dp.y * f.ddp.y) / ref.v_d, 1e-14);
  }
}

TEST(DynamicFeedback, TracksTheEightWithTable1Gains) {
  const Trajectory tr = eight_trajectory();
  const double dt = 0.01;
  Reference ref = feedforward(0.0, tr, Direction::kForward);
  Pose p{ref.x_d, ref.y_d, ref.theta_d};
  DynamicFeedbackState state{ref.v_d};  // xi(0) = v_d(0), Table 1
  const long steps = std::lround(2 * std::numbers::pi * 40 / dt);
  double error = 0.0;
  double worst = 0.0;
  for (long k = 0; k <= steps; ++k) {
    ref = feedforward(static_cast<double>(k) * dt, tr, Direction::kForward, ref.theta_d);
    error = std::hypot(p.x - ref.x_d, p.y - ref.y_d);
    worst = std::max(worst, error);
    const DynamicFeedbackOutput out = dynamic_feedback(p, state, ref, {});
    p = integrate(p, out.twist, dt);
    state = step(state, out, dt);
  }
  EXPECT_LT(error, 1e-3);
  EXPECT_LT(worst, 1e-3);
}

TEST(DynamicFeedback, ConvergesFromAnOffsetStart) {
  const Trajectory tr = eight_trajectory();
  const double dt = 0.01;
  Reference ref = feedforward(0.0, tr, Direction::kForward);
  Pose p{-1.0, 0.5, 0.0};
  DynamicFeedbackState state{ref.v_d};
  double error = 0.0;
  for (long k = 0; k <= 6000; ++k) {
    ref = feedforward(static_cast<double>(k) * dt, tr, Direction::kForward, ref.theta_d);
    error = std::hypot(p.x - ref.x_d, p.y - ref.y_d);
    const DynamicFeedbackOutput out = dynamic_feedback(p, state, ref, {});
    p = integrate(p, out.twist, dt);
    state = step(state, out, dt);
  }
  EXPECT_LT(error, 1e-3);
}

// Each coordinate of the position error obeys e'' + k_d e' + k_p e = 0
// (Eq. 34-36). Straight reference along x; the robot starts beside it with
// the reference speed. Compared with the analytic solution for 2 s.
TEST(DynamicFeedback, PositionErrorObeysTheDesignedSecondOrderEquation) {
  const DynamicFeedbackGains gains{.k_p1 = 1.0, .k_p2 = 4.0, .k_d1 = 0.7, .k_d2 = 2.5};
  const Trajectory tr = line_trajectory(Point{0, 0}, Point{1.0, 0.0});
  const double dt = 1e-4;
  const double e1_0 = 0.2;   // x_d - x
  const double e2_0 = -0.3;  // y_d - y
  Pose p{-e1_0, -e2_0, 0.0};
  DynamicFeedbackState state{1.0};  // so e'(0) = 0
  // e(t) for lambda^2 + k_d lambda + k_p with e(0) = e0, e'(0) = 0.
  auto analytic = [](double k_p, double k_d, double e0, double t) {
    const double disc = k_d * k_d - 4 * k_p;
    if (disc < 0) {
      const double s = -k_d / 2;
      const double w = std::sqrt(-disc) / 2;
      return e0 * std::exp(s * t) * (std::cos(w * t) - s / w * std::sin(w * t));
    }
    const double l1 = (-k_d + std::sqrt(disc)) / 2;
    const double l2 = (-k_d - std::sqrt(disc)) / 2;
    return e0 * (l2 * std::exp(l1 * t) - l1 * std::exp(l2 * t)) / (l2 - l1);
  };
  const long steps = 20000;
  for (long k = 0; k <= steps; ++k) {
    const double t = static_cast<double>(k) * dt;
    const Reference ref = feedforward(t, tr, Direction::kForward);
    if (k % 5000 == 0) {
      EXPECT_NEAR(ref.x_d - p.x, analytic(1.0, 0.7, e1_0, t), 2e-4) << t;
      EXPECT_NEAR(ref.y_d - p.y, analytic(4.0, 2.5, e2_0, t), 2e-4) << t;
    }
    const DynamicFeedbackOutput out = dynamic_feedback(p, state, ref, gains);
    p = integrate(p, out.twist, dt);
    state = step(state, out, dt);
  }
}

TEST(DynamicFeedback, GuardedXiKeepsTheSignAndTheMagnitudeXiMin) {
  EXPECT_NEAR(guarded_xi(0.0, 1e-3), 1e-3, 0.0);
  EXPECT_TRUE(std::signbit(guarded_xi(-0.0, 1e-3)));
  EXPECT_NEAR(guarded_xi(-0.0, 1e-3), -1e-3, 0.0);
  EXPECT_NEAR(guarded_xi(5e-4, 1e-3), 1e-3, 0.0);
  EXPECT_NEAR(guarded_xi(-5e-4, 1e-3), -1e-3, 0.0);
  EXPECT_NEAR(guarded_xi(1e-3, 1e-3), 1e-3, 0.0);
  EXPECT_NEAR(guarded_xi(-0.2, 1e-3), -0.2, 0.0);
}

// Inside the band |xi| < xi_min the guard changes only omega's denominator:
// v = xi exactly (Eq. 32), p' = xi (cos, sin) in r, a unchanged. Recomputed
// here from Eq. (32)-(35).
TEST(DynamicFeedback, InsideTheGuardBandOnlyOmegasDenominatorIsGuarded) {
  const DynamicFeedbackGains gains{};
  const Reference ref = feedforward(1.0, eight_trajectory(), Direction::kForward);
  const Pose robot{ref.x_d - 0.1, ref.y_d + 0.05, ref.theta_d + 0.2};
  const FlatOutput& f = ref.flat;
  const double c = std::cos(robot.theta);
  const double s = std::sin(robot.theta);
  for (double xi : {0.0, 5e-4, -1e-9, -9.99e-4}) {
    const Point r{f.ddp.x + gains.k_p1 * (f.p.x - robot.x) + gains.k_d1 * (f.dp.x - xi * c),
                  f.ddp.y + gains.k_p2 * (f.p.y - robot.y) + gains.k_d2 * (f.dp.y - xi * s)};
    const double denominator = std::signbit(xi) ? -gains.xi_min : gains.xi_min;
    const DynamicFeedbackOutput out = dynamic_feedback(robot, {xi}, ref, gains);
    EXPECT_NEAR(out.twist.v, xi, 0.0) << xi;
    EXPECT_NEAR(out.twist.omega, (r.y * c - r.x * s) / denominator, 1e-9) << xi;
    EXPECT_NEAR(out.a, r.x * c + r.y * s, 1e-12) << xi;
    EXPECT_TRUE(std::isfinite(out.twist.omega)) << xi;
  }
  // Outside the band nothing is guarded.
  const double xi = 2e-3;
  const Point r{f.ddp.x + gains.k_p1 * (f.p.x - robot.x) + gains.k_d1 * (f.dp.x - xi * c),
                f.ddp.y + gains.k_p2 * (f.p.y - robot.y) + gains.k_d2 * (f.dp.y - xi * s)};
  const DynamicFeedbackOutput out = dynamic_feedback(robot, {xi}, ref, gains);
  EXPECT_NEAR(out.twist.v, xi, 0.0);
  EXPECT_NEAR(out.twist.omega, (r.y * c - r.x * s) / xi, 1e-9);
}

TEST(DynamicFeedback, StepIntegratesTheCompensator) {
  const DynamicFeedbackState next = step({0.5}, DynamicFeedbackOutput{{0.5, 0.0}, 2.0}, 0.01);
  EXPECT_NEAR(next.xi, 0.52, 1e-15);
}

std::string dynamic_feedback_message(const DynamicFeedbackGains& g) {
  return piconet::test::validate_message(g);
}

TEST(DynamicFeedbackGains, ValidateNamesTheField) {
  EXPECT_EQ(dynamic_feedback_message({}), "valid");
  EXPECT_EQ(dynamic_feedback_message({.k_p1 = -1.0}), "k_p1 = -1: must be > 0");
  EXPECT_EQ(dynamic_feedback_message({.k_p2 = 0.0}), "k_p2 = 0: must be > 0");
  EXPECT_EQ(dynamic_feedback_message({.k_d1 = -0.7}), "k_d1 = -0.7: must be > 0");
  EXPECT_EQ(dynamic_feedback_message({.k_d2 = -2.0}), "k_d2 = -2: must be > 0");
  EXPECT_EQ(dynamic_feedback_message({.xi_min = 0.0}), "xi_min = 0: must be > 0");
}

}  // namespace
}  // namespace piconet::tracking
