#include "common/feedforward.hpp"

#include <cmath>

namespace piconet {

Reference feedforward(double t, const FlatOutput& flat, Direction direction,
                      double previous_theta_d, double min_speed) {
  const double s = direction == Direction::kForward ? 1.0 : -1.0;
  const double dx = flat.dp.x;
  const double dy = flat.dp.y;
  const double speed_squared = dx * dx + dy * dy;
  const double speed = std::sqrt(speed_squared);
  Reference ref;
  ref.t = t;
  ref.x_d = flat.p.x;
  ref.y_d = flat.p.y;
  ref.v_d = s * speed;
  ref.flat = flat;
  if (speed < min_speed) {
    ref.theta_d = previous_theta_d;
    ref.omega_d = 0.0;
    return ref;
  }
  ref.theta_d = std::atan2(s * dy, s * dx);
  ref.omega_d = (flat.ddp.y * dx - flat.ddp.x * dy) / speed_squared;
  return ref;
}

Reference feedforward(double t, const Trajectory& trajectory, Direction direction,
                      double previous_theta_d, double min_speed) {
  return feedforward(t, trajectory.at(t), direction, previous_theta_d, min_speed);
}

}  // namespace piconet
