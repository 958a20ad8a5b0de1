#include "common/pose.hpp"

namespace piconet {

Pose relative_pose(const Pose& frame, const Pose& pose) {
  const double dx = pose.x - frame.x;
  const double dy = pose.y - frame.y;
  const double c = std::cos(frame.theta);
  const double s = std::sin(frame.theta);
  return Pose{c * dx + s * dy, -s * dx + c * dy, wrap_angle(pose.theta - frame.theta)};
}

double sinc(double x) {
  if (std::abs(x) < 1e-4) {
    const double x2 = x * x;
    return 1.0 - x2 / 6.0 + x2 * x2 / 120.0;
  }
  return std::sin(x) / x;
}

}  // namespace piconet
