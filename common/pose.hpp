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
/// everywhere an angle difference enters a control law.
double wrap_angle(double angle);

}  // namespace piconet
