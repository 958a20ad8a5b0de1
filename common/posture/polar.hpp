#pragma once
// Posture stabilization in polar coordinates (Aicardi, Casalino, Bicchi,
// Balestrino 1995), paper Eq. (17)-(19).
//
// In the goal frame (the goal at (0, 0) heading 0), with the robot at
// (x, y, theta):
//
//   psi = sqrt(x^2 + y^2)                                    Eq. (17)
//   phi = wrap(atan2(-y, -x))       angle of the vector robot -> goal
//   mu  = wrap(phi - theta)         the same angle seen from the robot's axis
//
//   psi' = -v cos(mu),  mu' = v sin(mu)/psi - omega,  phi' = v sin(mu)/psi   Eq. (18)
//
//   v     = k_1 psi cos(mu)                                   Eq. (19)
//   omega = k_2 mu + k_1 sinc(mu) cos(mu) (mu + k_3 phi)
//
// where sinc(mu) = sin(mu)/mu (1 at mu = 0: the guard of sin(mu)cos(mu)/mu).
// Guard: at the goal position (psi < kPsiMin) phi and mu are undefined; there
// phi = 0 and mu = wrap(-theta), so the law turns the robot in place to the
// goal heading (v = 0, omega = k_2 mu + k_1 sinc(mu) cos(mu) mu).
// V = (mu^2 + k_3 phi^2)/2 gives V' = -k_2 mu^2. Symbols: psi distance to
// the goal [m], mu, phi [rad], k_1 [1/s], k_2 [1/s], k_3 [-].
//
// Paper corrections: Eq. (17) writes mu = tan^-1(y/x) - theta + pi, which
// loses the quadrant; the angle of the vector from the robot to the goal is
// atan2(-y, -x) = atan2(y, x) + pi, and both mu and phi are wrapped to
// (-pi, pi]. The paper calls phi "the angle of the pointing vector with
// respect to the x-axis of the robot"; it is measured from the goal's x axis.

#include "common/pose.hpp"

namespace piconet::posture {

struct PolarGains {
  double k_1 = 1.0;  ///< Eq. (52) [1/s], > 0
  double k_2 = 3.0;  ///< [1/s], > 0
  double k_3 = 2.0;  ///< [-], > 0
  void validate() const;
};

/// Below this distance to the goal [m] the goal position is reached.
inline constexpr double kPsiMin = 1e-9;

/// The polar coordinates of Eq. (17) of `actual` relative to `goal`.
struct PolarCoordinates {
  double psi = 0.0;  ///< [m]
  double mu = 0.0;   ///< [rad]
  double phi = 0.0;  ///< [rad]
};

PolarCoordinates polar_coordinates(const Pose& actual, const Pose& goal);

Twist polar(const Pose& actual, const Pose& goal, const PolarGains& gains);

}  // namespace piconet::posture
