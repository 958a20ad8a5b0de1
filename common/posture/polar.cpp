#include "common/posture/polar.hpp"

#include <cmath>

#include "common/validation.hpp"

namespace piconet::posture {

void PolarGains::validate() const {
  require_positive("k_1", k_1);
  require_positive("k_2", k_2);
  require_positive("k_3", k_3);
}

PolarCoordinates polar_coordinates(const Pose& actual, const Pose& goal) {
  const Pose p = relative_pose(goal, actual);
  PolarCoordinates c;
  c.psi = std::hypot(p.x, p.y);
  if (c.psi < kPsiMin) {  // at the goal position: only the heading is left
    c.phi = 0.0;
    c.mu = wrap_angle(-p.theta);
    return c;
  }
  c.phi = wrap_angle(std::atan2(-p.y, -p.x));
  c.mu = wrap_angle(c.phi - p.theta);
  return c;
}

Twist polar(const Pose& actual, const Pose& goal, const PolarGains& gains) {
  const PolarCoordinates c = polar_coordinates(actual, goal);
  const double cos_mu = std::cos(c.mu);
  return Twist{gains.k_1 * c.psi * cos_mu,
               gains.k_2 * c.mu + gains.k_1 * sinc(c.mu) * cos_mu * (c.mu + gains.k_3 * c.phi)};
}

}  // namespace piconet::posture
