#pragma once
// Separation-bearing controller (l-phi), paper Eq. (7), (37)-(42), corrected.

#include "common/pose.hpp"

namespace piconet::formation {

/// A robot as another robot sees it: its pose and the input it holds.
struct RobotState {
  Pose pose;
  Twist twist;
};

struct SbcGains {
  double k_1 = 1.0;  ///< separation gain > 0 [1/s] (Eq. 47)
  double k_2 = 1.0;  ///< bearing gain > 0 [1/s]
  void validate() const;
};

struct SbcTarget {
  double l_d = 2.0;                                ///< desired separation [m], > 2d
  double phi_d = 1.0471975511965976;               ///< desired bearing [rad]
  double d = 1.0;                                  ///< castor offset [m], > 0
};

Twist sbc(const RobotState& leader, const Pose& follower, const SbcTarget& target,
          const SbcGains& gains);

}  // namespace piconet::formation
