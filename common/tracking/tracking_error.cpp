#include "common/tracking/tracking_error.hpp"

#include <cmath>

namespace piconet::tracking {

TrackingError tracking_error(const Pose& actual, const Pose& desired) {
  const double dx = desired.x - actual.x;
  const double dy = desired.y - actual.y;
  const double c = std::cos(actual.theta);
  const double s = std::sin(actual.theta);
  return TrackingError{c * dx + s * dy, -s * dx + c * dy, wrap_angle(desired.theta - actual.theta)};
}

TrackingError tracking_error(const Pose& actual, const Reference& ref) {
  return tracking_error(actual, Pose{ref.x_d, ref.y_d, ref.theta_d});
}

}  // namespace piconet::tracking
