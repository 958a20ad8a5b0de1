#include "common/posture/smooth_time_varying.hpp"

#include <cmath>

#include "common/tracking/tracking_error.hpp"
#include "common/validation.hpp"

namespace piconet::posture {

void SmoothTimeVaryingGains::validate() const {
  require_positive("k_1", k_1);
  require_positive("k_3", k_3);
  require_positive("k_4", k_4);
  require_positive("k_5", k_5);
  require_positive("k_6", k_6);
}

SmoothTimeVaryingState initial_state(const Pose& actual, const Pose& goal) {
  return SmoothTimeVaryingState{relative_pose(goal, actual).x};
}

SmoothTimeVaryingOutput smooth_time_varying(const Pose& actual, const Pose& goal, double t,
                                            const SmoothTimeVaryingState& state,
                                            const SmoothTimeVaryingGains& gains) {
  const Pose p = relative_pose(goal, actual);
  const tracking::TrackingError e = tracking::tracking_error(p, Pose{state.x_d, 0.0, 0.0});
  const double g = std::tanh(0.5 * gains.k_6 * e.e_2) * std::sin(t);
  const double v_d = -gains.k_5 * state.x_d + g;
  SmoothTimeVaryingOutput out;
  out.x_d_dot = v_d;
  out.twist.v = v_d * std::cos(e.e_3) + gains.k_1 * e.e_1;
  out.twist.omega = gains.k_4 * v_d * sinc(e.e_3) * e.e_2 + gains.k_3 * e.e_3;
  return out;
}

SmoothTimeVaryingState step(const SmoothTimeVaryingState& state,
                            const SmoothTimeVaryingOutput& output, double dt) {
  return SmoothTimeVaryingState{state.x_d + output.x_d_dot * dt};
}

}  // namespace piconet::posture
