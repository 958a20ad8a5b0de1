#include "common/tracking/tracking_error.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace piconet::tracking {
namespace {

TEST(TrackingError, IsTheReferenceSeenFromTheRobot) {
  // Place the reference at e_1 ahead and e_2 to the left of the robot, then
  // recover e_1, e_2 from Eq. (13).
  const Pose robot{2.0, -1.0, 2.2};
  const double e_1 = 0.8;
  const double e_2 = -0.3;
  Reference ref;
  ref.x_d = robot.x + e_1 * std::cos(robot.theta) - e_2 * std::sin(robot.theta);
  ref.y_d = robot.y + e_1 * std::sin(robot.theta) + e_2 * std::cos(robot.theta);
  ref.theta_d = robot.theta + 0.4;
  const TrackingError e = tracking_error(robot, ref);
  EXPECT_NEAR(e.e_1, e_1, 1e-12);
  EXPECT_NEAR(e.e_2, e_2, 1e-12);
  EXPECT_NEAR(e.e_3, 0.4, 1e-12);
}

TEST(TrackingError, PreservesTheDistance) {
  const Pose robot{-4.0, 3.0, -0.7};
  const Pose desired{1.0, 1.0, 0.0};
  const TrackingError e = tracking_error(robot, desired);
  EXPECT_NEAR(std::hypot(e.e_1, e.e_2), std::hypot(5.0, -2.0), 1e-12);
}

TEST(TrackingError, WrapsTheHeadingError) {
  const TrackingError e = tracking_error(Pose{0, 0, 3.0}, Pose{0, 0, -3.0});
  EXPECT_NEAR(e.e_3, 2.0 * std::numbers::pi - 6.0, 1e-12);
  const TrackingError same =
      tracking_error(Pose{0, 0, std::numbers::pi}, Pose{0, 0, -std::numbers::pi});
  EXPECT_NEAR(std::sin(same.e_3), 0.0, 1e-15);
  EXPECT_NEAR(std::cos(same.e_3), 1.0, 1e-15);
}

}  // namespace
}  // namespace piconet::tracking
