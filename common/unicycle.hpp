#pragma once
// Unicycle kinematics, paper Eq. (3), integrated over one step with the input
// held constant (zero-order hold).

#include "common/pose.hpp"

namespace piconet {

/// Pose after `dt` seconds [s] from `start` under the constant twist `u`,
/// x' = v cos(theta), y' = v sin(theta), theta' = omega (paper Eq. 3).
/// Integration is exact (the closed-form circular arc, straight line when
/// omega*dt is small); theta of the result is wrapped to (-pi, pi].
Pose integrate(const Pose& start, const Twist& u, double dt);

}  // namespace piconet
