#pragma once
// Reference trajectories (x_d(t), y_d(t)) with analytic derivatives.

#include "common/pose.hpp"

namespace piconet {

/// Flat output of the unicycle and its first two time derivatives.
struct FlatOutput {
  Point p;    ///< (x_d, y_d) [m]
  Point dp;   ///< (x_d', y_d') [m/s]
  Point ddp;  ///< (x_d'', y_d'') [m/s^2]
};

/// One coordinate of a reference: c(t) = offset + rate*t + amplitude*sin(frequency*t + phase).
/// Every trajectory of the paper and the general circle, line and Lissajous
/// forms are two of these.
struct HarmonicAxis {
  double offset = 0.0;     ///< [m]
  double rate = 0.0;       ///< [m/s]
  double amplitude = 0.0;  ///< [m]
  double frequency = 0.0;  ///< [rad/s]
  double phase = 0.0;      ///< [rad]
};

/// A reference trajectory in the plane.
struct Trajectory {
  HarmonicAxis x;
  HarmonicAxis y;
  /// Position, velocity and acceleration at time t [s].
  FlatOutput at(double t) const;
};

/// Paper Eq. (44): x_d = 10 sin(t/20), y_d = 10 sin(t/40) (figure eight,
/// starts at the origin, period 2 pi 40 = 251.3 s).
Trajectory eight_trajectory();
/// Paper Eq. (45): x_d = t, y_d = 10 sin(t) (starts at the origin; speed
/// up to 10.05 m/s).
Trajectory sine_trajectory();
/// Paper Eq. (46): x_d = 10 cos(t/20), y_d = 10 sin(t/20): a circle of
/// radius 10 m about the origin starting at (10, 0) (the paper's "begins at
/// the origin (10, 0)" means the point (10, 0)), period 2 pi 20 = 125.66 s.
Trajectory paper_circle_trajectory();
/// A circle of `radius` [m] about `center`, angular rate `rate` [rad/s]
/// (negative: clockwise), starting at angle `phase` [rad].
Trajectory circle_trajectory(Point center, double radius, double rate, double phase);
/// A straight line from `start` with constant `velocity` [m/s].
Trajectory line_trajectory(Point start, Point velocity);
/// x = c_x + a_x sin(w_x t + p_x), y = c_y + a_y sin(w_y t + p_y).
Trajectory lissajous_trajectory(Point center, Point amplitude, Point frequency, Point phase);

}  // namespace piconet
