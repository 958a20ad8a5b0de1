#pragma once
// Feedforward from the flat outputs, paper Eq. (10)-(12).
//
//   theta_d = atan2(s y_d', s x_d')                        Eq. (10)
//   v_d     = s sqrt(x_d'^2 + y_d'^2)                      Eq. (11)
//   omega_d = (y_d'' x_d' - x_d'' y_d') / (x_d'^2 + y_d'^2) Eq. (12)
//
// with s = +1 for forward and s = -1 for backward motion. Eq. (10) as
// printed holds for forward motion only: a robot that runs the path
// backwards points the other way, theta_d = atan2(-y_d', -x_d') = Eq. (10)
// + pi (wrapped). omega_d does not depend on s. Symbols: (x_d, y_d) desired
// position [m], primes are time derivatives, theta_d desired heading [rad],
// v_d desired forward speed [m/s], omega_d desired turn rate [rad/s].

#include "common/pose.hpp"
#include "common/trajectory.hpp"

namespace piconet {

/// Sign of v_d in Eq. (11): forward or backward motion along the path.
enum class Direction { kForward, kBackward };

/// The desired state and inputs of the leader at one time.
struct Reference {
  double t = 0.0;        ///< time [s]
  double x_d = 0.0;      ///< [m]
  double y_d = 0.0;      ///< [m]
  double theta_d = 0.0;  ///< Eq. (10) [rad]
  double v_d = 0.0;      ///< Eq. (11) [m/s]
  double omega_d = 0.0;  ///< Eq. (12) [rad/s]
  FlatOutput flat;       ///< the flat output it was computed from
};

/// Eq. (10)-(12). Where the speed vanishes (|p'| below `min_speed` [m/s]),
/// theta_d and omega_d are undefined in the paper: theta_d is kept at
/// `previous_theta_d` and omega_d is 0 (documented guard); v_d is still
/// s |p'| (a value below min_speed).
Reference feedforward(double t, const FlatOutput& flat, Direction direction,
                      double previous_theta_d = 0.0, double min_speed = 1e-9);

/// feedforward(t, trajectory.at(t), direction, ...).
Reference feedforward(double t, const Trajectory& trajectory, Direction direction,
                      double previous_theta_d = 0.0, double min_speed = 1e-9);

}  // namespace piconet
