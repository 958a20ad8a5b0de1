#include "common/unicycle.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace piconet {
namespace {

// One classical RK4 step of Eq. (3), theta left unwrapped.
Pose rk4_step(const Pose& p, const Twist& u, double h) {
  auto f = [&](const Pose& q) {
    return Pose{u.v * std::cos(q.theta), u.v * std::sin(q.theta), u.omega};
  };
  auto add = [](const Pose& a, const Pose& b, double s) {
    return Pose{a.x + s * b.x, a.y + s * b.y, a.theta + s * b.theta};
  };
  const Pose k1 = f(p);
  const Pose k2 = f(add(p, k1, h / 2));
  const Pose k3 = f(add(p, k2, h / 2));
  const Pose k4 = f(add(p, k3, h));
  return Pose{p.x + h / 6 * (k1.x + 2 * k2.x + 2 * k3.x + k4.x),
              p.y + h / 6 * (k1.y + 2 * k2.y + 2 * k3.y + k4.y),
              p.theta + h / 6 * (k1.theta + 2 * k2.theta + 2 * k3.theta + k4.theta)};
}

TEST(Integrate, FollowsTheCircleAboutTheInstantaneousCentre) {
  const Pose start{1.0, -2.0, 0.4};
  const Twist u{1.5, 0.8};
  const double radius = u.v / u.omega;
  // Centre of the circle: to the left of the heading at distance v/omega.
  const double cx = start.x - radius * std::sin(start.theta);
  const double cy = start.y + radius * std::cos(start.theta);
  for (double dt : {0.01, 0.5, 2.0, 7.0}) {
    const Pose end = integrate(start, u, dt);
    const double theta = start.theta + u.omega * dt;
    EXPECT_NEAR(end.x, cx + radius * std::sin(theta), 1e-12) << dt;
    EXPECT_NEAR(end.y, cy - radius * std::cos(theta), 1e-12) << dt;
    EXPECT_NEAR(std::cos(end.theta), std::cos(theta), 1e-12);
    EXPECT_NEAR(std::sin(end.theta), std::sin(theta), 1e-12);
  }
}

TEST(Integrate, AgreesWithFineRungeKutta) {
  const Pose start{-3.0, 0.5, -2.0};
  const Twist u{-0.7, 1.9};
  const double dt = 0.8;
  Pose p = start;
  const int n = 2000;
  for (int i = 0; i < n; ++i) p = rk4_step(p, u, dt / n);
  const Pose end = integrate(start, u, dt);
  EXPECT_NEAR(end.x, p.x, 1e-12);
  EXPECT_NEAR(end.y, p.y, 1e-12);
  EXPECT_NEAR(end.theta, wrap_angle(p.theta), 1e-12);
}

TEST(Integrate, TwoHalfStepsEqualOneStep) {
  const Pose start{0.2, 0.3, 3.0};
  const Twist u{2.0, -1.3};
  const Pose whole = integrate(start, u, 1.2);
  const Pose halves = integrate(integrate(start, u, 0.6), u, 0.6);
  EXPECT_NEAR(whole.x, halves.x, 1e-12);
  EXPECT_NEAR(whole.y, halves.y, 1e-12);
  EXPECT_NEAR(whole.theta, halves.theta, 1e-12);
}

TEST(Integrate, WrapsTheHeading) {
  const Pose end = integrate(Pose{0.0, 0.0, 3.0}, Twist{0.0, 1.0}, 1.0);
  EXPECT_NEAR(end.theta, 4.0 - 2.0 * std::numbers::pi, 1e-12);
  EXPECT_GT(end.theta, -std::numbers::pi);
  EXPECT_LE(end.theta, std::numbers::pi);
}

TEST(Integrate, StraightLineWhenOmegaIsZero) {
  const Pose end = integrate(Pose{1.0, 1.0, std::numbers::pi / 6}, Twist{2.0, 0.0}, 3.0);
  EXPECT_NEAR(end.x, 1.0 + 6.0 * std::cos(std::numbers::pi / 6), 1e-12);
  EXPECT_NEAR(end.y, 1.0 + 6.0 * std::sin(std::numbers::pi / 6), 1e-12);
  EXPECT_NEAR(end.theta, std::numbers::pi / 6, 1e-15);
}

TEST(Integrate, SmallTurnRateGuardIsContinuous) {
  // omega*dt below the series switch of sinc: the arc and its chord agree
  // with the second-order expansion of the circle.
  const Pose start{0.0, 0.0, 0.0};
  for (double omega : {1e-12, 1e-7, -3e-5, 2.1e-4}) {
    const Twist u{1.0, omega};
    const double dt = 1.0;
    const Pose end = integrate(start, u, dt);
    const double phi = omega * dt;
    EXPECT_TRUE(std::isfinite(end.x) && std::isfinite(end.y));
    EXPECT_NEAR(end.x, dt * (1.0 - phi * phi / 6.0), 1e-15) << omega;
    EXPECT_NEAR(end.y, dt * phi / 2.0 * (1.0 - phi * phi / 12.0), 1e-15) << omega;
  }
}

}  // namespace
}  // namespace piconet
