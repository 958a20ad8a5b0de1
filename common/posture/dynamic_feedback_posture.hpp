#pragma once
// Posture stabilization by dynamic feedback linearization, paper Eq. (20) with Eq. (32).
#include "common/pose.hpp"
#include "common/tracking/dynamic_feedback.hpp"

namespace piconet::posture {

struct DynamicFeedbackPostureGains {
  double k_p1 = 2.0;  ///< Eq. (53)
  double k_d1 = 3.0;
  double k_p2 = 12.0;
  double k_d2 = 7.0;
  double xi_min = 1e-3;  ///< singularity guard on |xi| [m/s], > 0
  void validate() const;
};

tracking::DynamicFeedbackOutput dynamic_feedback_posture(
    const Pose& actual, const Pose& goal, const tracking::DynamicFeedbackState& state,
    const DynamicFeedbackPostureGains& gains);

}  // namespace piconet::posture
