#pragma once
// Feedforward from the flat outputs, paper Eq. (10)-(12).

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
/// `previous_theta_d` and omega_d is 0 (documented guard).
Reference feedforward(double t, const FlatOutput& flat, Direction direction,
                      double previous_theta_d = 0.0, double min_speed = 1e-9);

}  // namespace piconet
