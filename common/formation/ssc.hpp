#pragma once
// Separation-separation controller (l-l), paper Eq. (8), (9), (43), corrected.

#include "common/formation/sbc.hpp"
#include "common/pose.hpp"

namespace piconet::formation {

struct SscGains {
  double k_1 = 1.0;  ///< gain on l_1f > 0 [1/s] (Eq. 49)
  double k_2 = 1.0;  ///< gain on l_2f > 0 [1/s]
  void validate() const;
};

struct SscTarget {
  double l_1d = 2.0;  ///< desired separation from robot 1 [m]
  double l_2d = 2.0;  ///< desired separation from robot 2 [m]
  double d = 1.0;     ///< castor offset [m]
  double min_sin = 1e-3;  ///< guard on |sin(gamma_1 - gamma_2)|
};

Twist ssc(const RobotState& robot_1, const RobotState& robot_2, const Pose& follower,
          const SscTarget& target, const SscGains& gains);

}  // namespace piconet::formation
