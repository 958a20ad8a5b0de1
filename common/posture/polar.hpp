#pragma once
// Posture stabilization in polar coordinates (Aicardi et al.), paper Eq. (17)-(19).
#include "common/pose.hpp"

namespace piconet::posture {

struct PolarGains {
  double k_1 = 1.0;  ///< Eq. (52)
  double k_2 = 3.0;
  double k_3 = 2.0;
  void validate() const;
};

Twist polar(const Pose& actual, const Pose& goal, const PolarGains& gains);

}  // namespace piconet::posture
