#pragma once
// Full-state linearization via dynamic feedback (Oriolo et al.), paper Eq. (32)-(35).
#include "common/feedforward.hpp"
#include "common/pose.hpp"

namespace piconet::tracking {

struct DynamicFeedbackGains {
  double k_p1 = 1.0;  ///< > 0 [1/s^2] (Table 1)
  double k_p2 = 1.0;
  double k_d1 = 0.7;  ///< > 0 [1/s]
  double k_d2 = 0.7;
  double xi_min = 1e-3;  ///< singularity guard on |xi| [m/s], > 0
  void validate() const;
};

/// Compensator state owned by the caller: xi = v [m/s].
struct DynamicFeedbackState {
  double xi = 0.0;
};

struct DynamicFeedbackOutput {
  Twist twist;     ///< (v, omega) to hold over the step; v = xi
  double a = 0.0;  ///< xi' [m/s^2]; the caller steps xi += a*dt
};

DynamicFeedbackOutput dynamic_feedback(const Pose& actual, const DynamicFeedbackState& state,
                                       const Reference& ref, const DynamicFeedbackGains& gains);

}  // namespace piconet::tracking
