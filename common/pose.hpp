#pragma once
// Poses, twists and the one angle helper of the project.

#include <cmath>
#include <numbers>

namespace piconet {

/// Configuration of a unicycle in the world frame: position of the midpoint
/// of the rear axle (x, y) [m] and heading theta [rad], paper Eq. (3).
struct Pose {
  double x = 0.0;
  double y = 0.0;
  double theta = 0.0;
  friend bool operator==(const Pose&, const Pose&) = default;
};

/// Inputs of a unicycle: forward speed v [m/s] and turn rate omega [rad/s].
struct Twist {
  double v = 0.0;
  double omega = 0.0;
  friend bool operator==(const Twist&, const Twist&) = default;
};

/// A point of the plane [m].
struct Point {
  double x = 0.0;
  double y = 0.0;
  friend bool operator==(const Point&, const Point&) = default;
};

/// Wraps an angle to (-pi, pi]. The only angle-wrapping helper: use it
/// everywhere an angle difference enters a control law. (Inline: every
/// step of every robot calls it several times.)
inline double wrap_angle(double angle) {
  constexpr double kPi = std::numbers::pi;
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  if (angle > -kPi && angle <= kPi) return angle;
  double wrapped = std::fmod(angle + kPi, kTwoPi);
  if (wrapped <= 0.0) wrapped += kTwoPi;
  return wrapped - kPi;
}

/// `pose` expressed in the frame of `frame`: position R(frame.theta)^T
/// (pose - frame) [m] and heading wrap(pose.theta - frame.theta) [rad]. The
/// posture laws work in the goal's frame, where the goal is (0, 0, 0).
Pose relative_pose(const Pose& frame, const Pose& pose);

/// sin(x)/x, with the value 1 at x = 0: below |x| < 1e-4 the Taylor series
/// 1 - x^2/6 + x^4/120 is used (its error is below 1e-20 there), so laws that
/// divide by an angle (sin(e_3)/e_3, sin(mu)cos(mu)/mu, the arc of a step)
/// stay finite and smooth through 0.
double sinc(double x);

}  // namespace piconet
