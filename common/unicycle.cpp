#include "common/unicycle.hpp"

#include <cmath>

namespace piconet {

Pose integrate(const Pose& start, const Twist& u, double dt) {
  const double phi = u.omega * dt;
  const double chord = u.v * dt * sinc(0.5 * phi);
  const double mean_heading = start.theta + 0.5 * phi;
  return Pose{start.x + chord * std::cos(mean_heading), start.y + chord * std::sin(mean_heading),
              wrap_angle(start.theta + phi)};
}

}  // namespace piconet
