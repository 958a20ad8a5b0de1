#include "common/feedforward.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "common/unicycle.hpp"

namespace piconet {
namespace {

// Integrates the unicycle with the feedforward alone from the exact start and
// returns the largest distance from the path over [0, duration].
double open_loop_deviation(const Trajectory& tr, Direction direction, double dt, double duration) {
  Reference ref = feedforward(0.0, tr, direction);
  Pose p{ref.x_d, ref.y_d, ref.theta_d};
  double worst = 0.0;
  const long steps = std::lround(duration / dt);
  for (long k = 0; k < steps; ++k) {
    // The exact arc with the midpoint input is second-order accurate.
    const Reference mid = feedforward((static_cast<double>(k) + 0.5) * dt, tr, direction);
    p = integrate(p, Twist{mid.v_d, mid.omega_d}, dt);
    ref = feedforward(static_cast<double>(k + 1) * dt, tr, direction);
    worst = std::max(worst, std::hypot(p.x - ref.x_d, p.y - ref.y_d));
  }
  return worst;
}

TEST(Feedforward, ReproducesThePathWhenIntegrated) {
  EXPECT_LT(open_loop_deviation(eight_trajectory(), Direction::kForward, 1e-2, 60.0), 1e-5);
  EXPECT_LT(open_loop_deviation(sine_trajectory(), Direction::kForward, 1e-3, 6.0), 1e-4);
  EXPECT_LT(open_loop_deviation(paper_circle_trajectory(), Direction::kForward, 1e-2, 60.0), 1e-6);
}

TEST(Feedforward, BackwardMotionAlsoReproducesThePath) {
  EXPECT_LT(open_loop_deviation(eight_trajectory(), Direction::kBackward, 1e-2, 60.0), 1e-5);
}

TEST(Feedforward, HeadingIsTheDirectionOfTheVelocity) {
  const Trajectory tr =
      lissajous_trajectory(Point{0, 0}, Point{2, 1}, Point{0.3, 0.7}, Point{0, 1});
  for (double t : {0.0, 0.9, 4.0, 11.0}) {
    const FlatOutput f = tr.at(t);
    const Reference r = feedforward(t, f, Direction::kForward);
    const double speed = std::hypot(f.dp.x, f.dp.y);
    EXPECT_NEAR(r.v_d, speed, 1e-12);
    EXPECT_NEAR(std::cos(r.theta_d) * speed, f.dp.x, 1e-12);
    EXPECT_NEAR(std::sin(r.theta_d) * speed, f.dp.y, 1e-12);
    EXPECT_NEAR(r.x_d, f.p.x, 0.0);
    EXPECT_NEAR(r.y_d, f.p.y, 0.0);
  }
}

TEST(Feedforward, TurnRateIsTheDerivativeOfTheHeading) {
  const Trajectory tr = eight_trajectory();
  const double h = 1e-5;
  for (double t : {1.0, 30.0, 120.0}) {
    const Reference r = feedforward(t, tr, Direction::kForward);
    const double dtheta = wrap_angle(feedforward(t + h, tr, Direction::kForward).theta_d -
                                     feedforward(t - h, tr, Direction::kForward).theta_d);
    EXPECT_NEAR(r.omega_d, dtheta / (2 * h), 1e-7) << t;
  }
}

TEST(Feedforward, BackwardFlipsHeadingAndSpeedSignButNotTurnRate) {
  const Trajectory tr = sine_trajectory();
  for (double t : {0.0, 0.4, 2.0}) {
    const Reference fwd = feedforward(t, tr, Direction::kForward);
    const Reference bwd = feedforward(t, tr, Direction::kBackward);
    EXPECT_NEAR(wrap_angle(bwd.theta_d - fwd.theta_d), std::numbers::pi, 1e-12);
    EXPECT_NEAR(bwd.v_d, -fwd.v_d, 1e-15);
    EXPECT_NEAR(bwd.omega_d, fwd.omega_d, 1e-15);
  }
}

TEST(Feedforward, StandstillKeepsThePreviousHeadingAndZeroTurnRate) {
  const Trajectory still = line_trajectory(Point{1.0, 2.0}, Point{0.0, 0.0});
  const Reference r = feedforward(3.0, still, Direction::kForward, 0.75);
  EXPECT_NEAR(r.theta_d, 0.75, 0.0);
  EXPECT_NEAR(r.omega_d, 0.0, 0.0);
  EXPECT_NEAR(r.v_d, 0.0, 0.0);
  EXPECT_NEAR(r.x_d, 1.0, 0.0);
  // Just above the threshold the formulas apply and stay finite.
  FlatOutput slow{Point{0, 0}, Point{1e-8, 0.0}, Point{0.0, 1e-8}};
  const Reference s = feedforward(0.0, slow, Direction::kForward, 0.75);
  EXPECT_NEAR(s.theta_d, 0.0, 0.0);
  EXPECT_NEAR(s.omega_d, 1.0, 1e-9);  // (y'' x' - x'' y') / |p'|^2
}

}  // namespace
}  // namespace piconet
