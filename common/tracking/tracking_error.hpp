#pragma once
// Tracking error in the robot frame, paper Eq. (13).
//
//   e_1 =  cos(theta) (x_d - x) + sin(theta) (y_d - y)
//   e_2 = -sin(theta) (x_d - x) + cos(theta) (y_d - y)
//   e_3 =  wrap(theta_d - theta)
//
// (x, y, theta) the actual pose [m, m, rad], (x_d, y_d, theta_d) the desired
// one. The paper rotates theta_d - theta with the third row of the matrix and
// leaves it unwrapped; every law here uses the wrapped difference, so a
// heading error of 2 pi is no error.

#include "common/feedforward.hpp"
#include "common/pose.hpp"

namespace piconet::tracking {

/// e = R(theta)^T (p_d - p): e_1 along the heading [m], e_2 to the left [m],
/// e_3 = wrap(theta_d - theta) [rad].
struct TrackingError {
  double e_1 = 0.0;
  double e_2 = 0.0;
  double e_3 = 0.0;
};

TrackingError tracking_error(const Pose& actual, const Reference& ref);

/// The same for a desired pose given directly.
TrackingError tracking_error(const Pose& actual, const Pose& desired);

}  // namespace piconet::tracking
