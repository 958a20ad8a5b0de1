#pragma once
// Relative coordinates of a follower, paper Eq. (6) and (8).

#include "common/pose.hpp"

namespace piconet::formation {

/// The follower's reference point P (the paper's "front castor"), d [m] ahead
/// of the rear-axle midpoint along the heading. (Paper Eq. (5) writes the
/// relation the wrong way round; Eq. (6) uses this one.)
Point castor_point(const Pose& follower, double d);

/// Separation l [m] and bearing phi [rad] of the follower's castor point seen
/// from the leader's rear-axle midpoint, phi measured in the leader's frame
/// and wrapped to (-pi, pi] (Eq. 6).
struct SeparationBearing {
  double l = 0.0;
  double phi = 0.0;
};

SeparationBearing separation_bearing(const Pose& leader, const Pose& follower, double d);

/// Where the castor point of a follower must be to hold (l_d, phi_d) behind `leader`.
Point desired_castor_point(const Pose& leader, double l_d, double phi_d);

}  // namespace piconet::formation
