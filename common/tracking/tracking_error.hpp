#pragma once
// Tracking error in the robot frame, paper Eq. (13).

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

}  // namespace piconet::tracking
