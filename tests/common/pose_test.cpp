#include "common/pose.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace piconet {
namespace {

TEST(WrapAngle, KeepsAnglesInsideTheHalfOpenInterval) {
  EXPECT_NEAR(wrap_angle(0.3), 0.3, 0.0);
  EXPECT_NEAR(wrap_angle(-3.0), -3.0, 0.0);
  EXPECT_NEAR(wrap_angle(std::numbers::pi), std::numbers::pi, 0.0);
}

TEST(WrapAngle, MapsMinusPiToPi) {
  EXPECT_NEAR(wrap_angle(-std::numbers::pi), std::numbers::pi, 1e-15);
}

TEST(WrapAngle, RemovesWholeTurns) {
  for (int turns = -5; turns <= 5; ++turns) {
    for (double a = -3.1; a <= 3.1; a += 0.37) {
      const double wrapped = wrap_angle(a + 2.0 * std::numbers::pi * turns);
      EXPECT_NEAR(wrapped, a, 1e-12) << "turns " << turns << " a " << a;
    }
  }
}

TEST(WrapAngle, ResultIsInRangeAndHasTheSameSineAndCosine) {
  for (double a = -50.0; a <= 50.0; a += 0.731) {
    const double w = wrap_angle(a);
    EXPECT_GT(w, -std::numbers::pi);
    EXPECT_LE(w, std::numbers::pi);
    EXPECT_NEAR(std::sin(w), std::sin(a), 1e-12);
    EXPECT_NEAR(std::cos(w), std::cos(a), 1e-12);
  }
}

TEST(Sinc, IsOneAtZeroAndMatchesSinOverXElsewhere) {
  EXPECT_NEAR(sinc(0.0), 1.0, 0.0);
  for (double x : {1e-3, 0.1, 1.0, -2.0, 3.0}) EXPECT_NEAR(sinc(x), std::sin(x) / x, 1e-15);
}

TEST(Sinc, IsContinuousAcrossTheSeriesSwitch) {
  // Both sides of |x| = 1e-4 agree with the exact value to rounding.
  for (double x : {0.99e-4, 1.01e-4, -0.99e-4, 1e-8}) {
    const double exact = 1.0 - x * x / 6.0 + x * x * x * x / 120.0 - std::pow(x, 6) / 5040.0;
    EXPECT_NEAR(sinc(x), exact, 1e-16);
  }
}

TEST(RelativePose, IsTheInverseOfPlacingAPoseInAFrame) {
  const Pose frame{1.5, -2.0, 2.5};
  const Pose local{0.7, 3.1, -2.9};
  // Place `local` in the world: p = frame + R(frame.theta) local.
  const double c = std::cos(frame.theta);
  const double s = std::sin(frame.theta);
  const Pose world{frame.x + c * local.x - s * local.y, frame.y + s * local.x + c * local.y,
                   frame.theta + local.theta};
  const Pose back = relative_pose(frame, world);
  EXPECT_NEAR(back.x, local.x, 1e-12);
  EXPECT_NEAR(back.y, local.y, 1e-12);
  EXPECT_NEAR(back.theta, local.theta, 1e-12);
}

}  // namespace
}  // namespace piconet
