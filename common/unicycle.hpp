#pragma once
// Unicycle kinematics, paper Eq. (3), integrated over one step with the input
// held constant (zero-order hold).

#include "common/pose.hpp"

namespace piconet {

/// Pose after `dt` seconds [s] from `start` under the constant twist `u`,
/// x' = v cos(theta), y' = v sin(theta), theta' = omega (paper Eq. 3).
/// Integration is exact (the closed-form circular arc, straight line when
/// omega*dt is small); theta of the result is wrapped to (-pi, pi].
///
/// With phi = omega*dt the arc is written in the form that has no 1/omega:
///   x(dt) = x + v dt sinc(phi/2) cos(theta + phi/2)
///   y(dt) = y + v dt sinc(phi/2) sin(theta + phi/2)
///   theta(dt) = wrap(theta + phi)
/// (the chord of the arc has length v dt sinc(phi/2) and the direction of the
/// mean heading). sinc() switches to its Taylor series for small arguments,
/// which is the guard for omega*dt -> 0.
Pose integrate(const Pose& start, const Twist& u, double dt);

}  // namespace piconet
