#pragma once
// Smooth time-varying posture stabilization, paper Eq. (14)-(16) with Eq. (50)-(51).
#include "common/pose.hpp"

namespace piconet::posture {

struct SmoothTimeVaryingGains {
  double k_1 = 0.5;  ///< Eq. (51)
  double k_3 = 1.0;
  double k_4 = 2.0;
  double k_5 = 1.0;
  double k_6 = 50.0;
  void validate() const;
};

/// Compensator state owned by the caller (the virtual reference x_d of Eq. 50,
/// in the goal frame) [m].
struct SmoothTimeVaryingState {
  double x_d = 0.0;
};

struct SmoothTimeVaryingOutput {
  Twist twist;
  double x_d_dot = 0.0;  ///< the caller steps x_d += x_d_dot*dt
};

SmoothTimeVaryingOutput smooth_time_varying(const Pose& actual, const Pose& goal, double t,
                                            const SmoothTimeVaryingState& state,
                                            const SmoothTimeVaryingGains& gains);

}  // namespace piconet::posture
