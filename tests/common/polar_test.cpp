#include "common/posture/polar.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "common/unicycle.hpp"
#include "validation_test_support.hpp"

namespace piconet::posture {
namespace {

double polar_run_to_goal(Pose p, const Pose& goal, double duration) {
  const double dt = 0.01;
  const long steps = std::lround(duration / dt);
  for (long k = 0; k < steps; ++k) p = integrate(p, polar(p, goal, {}), dt);
  return std::hypot(p.x - goal.x, p.y - goal.y);
}

TEST(Polar, ReachesTheOriginFromMinusTenMinusTen) {
  EXPECT_LT(polar_run_to_goal(Pose{-10, -10, 0}, Pose{0, 0, 0}, 20.0), 1e-2);
}

TEST(Polar, ReachesMinusTenTenFromMinusTenMinusTen) {
  EXPECT_LT(polar_run_to_goal(Pose{-10, -10, 0}, Pose{-10, 10, 0}, 20.0), 1e-2);
}

// Eq. (17) as printed: mu = atan(y/x) - theta + pi, phi = mu + theta, with
// atan in place of atan2 and no wrapping (x, y: the robot in the goal frame).
// It loses the quadrant of the vector to the goal; this is the evidence for
// the README's explanation of why the paper reports that the polar law does
// not reach (-10, 10).
Twist polar_as_printed(const Pose& p, const Pose& goal, const PolarGains& g) {
  const double x = p.x - goal.x;
  const double y = p.y - goal.y;
  const double psi = std::hypot(x, y);
  const double mu = std::atan(y / x) - p.theta + std::numbers::pi;
  const double phi = mu + p.theta;
  const double sinc_mu = std::abs(mu) < 1e-9 ? 1.0 : std::sin(mu) / mu;
  return {g.k_1 * psi * std::cos(mu),
          g.k_2 * mu + g.k_1 * sinc_mu * std::cos(mu) * (mu + g.k_3 * phi)};
}

TEST(Polar, TheLiteralEq17MissesBothGoalsWhereTheCorrectedLawReachesThem) {
  for (const Pose goal : {Pose{0, 0, 0}, Pose{-10, 10, 0}}) {
    Pose p{-10, -10, 0};
    for (long k = 0; k < 6000; ++k) p = integrate(p, polar_as_printed(p, goal, {}), 0.01);
    EXPECT_GT(std::hypot(p.x - goal.x, p.y - goal.y), 1.0) << goal.x << "," << goal.y;
    EXPECT_LT(polar_run_to_goal(Pose{-10, -10, 0}, goal, 60.0), 1e-6);
  }
}

TEST(Polar, ReachesAGoalWithAHeadingAlsoInThatHeading) {
  const double dt = 0.01;
  const Pose goal{2.0, -1.0, 2.5};
  Pose p{-3.0, 4.0, -1.0};
  for (long k = 0; k < 3000; ++k) p = integrate(p, polar(p, goal, {}), dt);
  EXPECT_LT(std::hypot(p.x - goal.x, p.y - goal.y), 1e-2);
  EXPECT_NEAR(wrap_angle(p.theta - goal.theta), 0.0, 1e-2);
}

TEST(Polar, CoordinatesOfEq17) {
  // Goal at (1, 1) heading pi/2; the robot 2 m to the goal's right, heading
  // along the goal's x axis: the goal lies on its left (mu = pi/2).
  const Pose goal{1.0, 1.0, std::numbers::pi / 2};
  const Pose robot{3.0, 1.0, std::numbers::pi / 2};
  const PolarCoordinates c = polar_coordinates(robot, goal);
  EXPECT_NEAR(c.psi, 2.0, 1e-12);
  EXPECT_NEAR(c.phi, std::numbers::pi / 2, 1e-12);
  EXPECT_NEAR(c.mu, std::numbers::pi / 2, 1e-12);
}

// The polar kinematics of Eq. (18), checked by finite differences along a
// short exact motion, and V = (mu^2 + k_3 phi^2)/2 decreasing as -k_2 mu^2.
TEST(Polar, KinematicsOfEq18AndLyapunovRate) {
  const PolarGains g{};
  const Pose goal{0.5, -0.5, 0.3};
  const Pose robot{-2.0, 1.0, -0.8};
  const Twist u = polar(robot, goal, g);
  const double h = 1e-6;
  const PolarCoordinates c = polar_coordinates(robot, goal);
  const PolarCoordinates cp = polar_coordinates(integrate(robot, u, h), goal);
  const PolarCoordinates cm = polar_coordinates(integrate(robot, u, -h), goal);
  const double psi_dot = (cp.psi - cm.psi) / (2 * h);
  const double mu_dot = wrap_angle(cp.mu - cm.mu) / (2 * h);
  const double phi_dot = wrap_angle(cp.phi - cm.phi) / (2 * h);
  EXPECT_NEAR(psi_dot, -u.v * std::cos(c.mu), 1e-6);
  EXPECT_NEAR(mu_dot, u.v * std::sin(c.mu) / c.psi - u.omega, 1e-6);
  EXPECT_NEAR(phi_dot, u.v * std::sin(c.mu) / c.psi, 1e-6);
  EXPECT_NEAR(c.mu * mu_dot + g.k_3 * c.phi * phi_dot, -g.k_2 * c.mu * c.mu, 1e-6);
}

TEST(Polar, MuZeroGuardGivesTheLimitValue) {
  // Robot on the goal's x axis heading at the goal: mu = 0 exactly.
  const PolarGains g{};
  const Twist at_zero = polar(Pose{-4.0, 0.0, 0.0}, Pose{0, 0, 0}, g);
  EXPECT_NEAR(at_zero.v, 4.0, 1e-12);
  EXPECT_NEAR(at_zero.omega, 0.0, 1e-12);  // mu = phi = 0
  // mu -> 0 with phi != 0: omega -> k_1 k_3 phi.
  const Pose goal{0, 0, 0.25};
  const Pose robot{-4.0 * std::cos(0.25), -4.0 * std::sin(0.25), 0.25};
  const Twist near_zero = polar(robot, goal, g);
  const PolarCoordinates c = polar_coordinates(robot, goal);
  EXPECT_NEAR(c.mu, 0.0, 1e-12);
  EXPECT_TRUE(std::isfinite(near_zero.omega));
  EXPECT_NEAR(near_zero.omega, g.k_1 * g.k_3 * c.phi, 1e-9);
}

TEST(Polar, AtTheGoalPositionTurnsInPlaceToTheGoalHeading) {
  const Twist u = polar(Pose{1.0, 2.0, 0.5}, Pose{1.0, 2.0, 0.0}, {});
  EXPECT_NEAR(u.v, 0.0, 0.0);
  EXPECT_TRUE(std::isfinite(u.omega));
  EXPECT_LT(u.omega, 0.0);  // towards heading 0
}

std::string polar_message(const PolarGains& g) { return piconet::test::validate_message(g); }

TEST(PolarGains, ValidateNamesTheField) {
  EXPECT_EQ(polar_message({}), "valid");
  EXPECT_EQ(polar_message({.k_1 = 0.0}), "k_1 = 0: must be > 0");
  EXPECT_EQ(polar_message({.k_2 = -3.0}), "k_2 = -3: must be > 0");
  EXPECT_EQ(polar_message({.k_3 = -2.0}), "k_3 = -2: must be > 0");
}

}  // namespace
}  // namespace piconet::posture
