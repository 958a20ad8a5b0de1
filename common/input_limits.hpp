#pragma once
// What a real robot's motors can do: the largest forward speed and turn rate
// it follows. The laws of the paper command whatever their equations give
// (the dynamic-feedback posture law starts from rest at (-10, -10) with a
// turn rate of about 120 rad/s); a robot with limits applies the command
// scaled down so that both hold:
//
//   s = min(1, v_max / |v|, omega_max / |omega|),   u_applied = s (v, omega)
//
// One factor for both keeps the curvature omega / v of the commanded path
// (the robot drives the same arc, slower), the usual choice for a
// differential drive (it is what clipping each wheel's speed does when both
// wheels exceed their limit by the same ratio). The laws are not told: a
// compensator state (xi) integrates as if the command had been applied, so a
// long saturation winds it up, as on the robot.

#include <optional>

#include "common/pose.hpp"

namespace piconet {

struct InputLimits {
  std::optional<double> v_max;      ///< |v| <= v_max [m/s], > 0
  std::optional<double> omega_max;  ///< |omega| <= omega_max [rad/s], > 0

  bool any() const { return v_max.has_value() || omega_max.has_value(); }
  /// Throws std::invalid_argument "v_max = -1: must be > 0" (each limit
  /// given must be > 0 and finite).
  void validate() const;
  friend bool operator==(const InputLimits&, const InputLimits&) = default;
};

/// The input a robot with `limits` applies when commanded `u`: `u` itself
/// when it is within them (bit for bit), else s u with the factor above, each
/// component then clamped to its limit against rounding. Limits are > 0
/// (InputLimits::validate(); the scenario reader and the follower refuse others).
Twist saturate(const Twist& u, const InputLimits& limits);

}  // namespace piconet
