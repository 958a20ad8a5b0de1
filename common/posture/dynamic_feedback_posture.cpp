#include "common/posture/dynamic_feedback_posture.hpp"

#include <cmath>

#include "common/validation.hpp"

namespace piconet::posture {

void DynamicFeedbackPostureGains::validate() const {
  require_positive("k_p1", k_p1);
  require_positive("k_d1", k_d1);
  require_positive("k_p2", k_p2);
  require_positive("k_d2", k_d2);
  require_positive("xi_min", xi_min);
  require_positive("xi_0", xi_0);
}

tracking::DynamicFeedbackState initial_state(const Pose& actual, const Pose& goal,
                                             const DynamicFeedbackPostureGains& gains) {
  const Pose p = relative_pose(goal, actual);
  // Component of the vector robot -> goal along the robot's heading.
  const double ahead = -p.x * std::cos(p.theta) - p.y * std::sin(p.theta);
  return tracking::DynamicFeedbackState{ahead >= 0.0 ? gains.xi_0 : -gains.xi_0};
}

tracking::DynamicFeedbackOutput dynamic_feedback_posture(
    const Pose& actual, const Pose& goal, const tracking::DynamicFeedbackState& state,
    const DynamicFeedbackPostureGains& gains) {
  const Pose p = relative_pose(goal, actual);
  const double xi = state.xi;
  const double dx = xi * std::cos(p.theta);
  const double dy = xi * std::sin(p.theta);
  const Point r{-gains.k_p1 * p.x - gains.k_d1 * dx, -gains.k_p2 * p.y - gains.k_d2 * dy};
  return tracking::dynamic_compensator(p.theta, xi, r, gains.xi_min);
}

}  // namespace piconet::posture
