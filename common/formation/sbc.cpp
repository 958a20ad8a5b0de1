#include "common/formation/sbc.hpp"

#include <cmath>
#include <numbers>

#include "common/formation/relative.hpp"
#include "common/formation/target_validation.hpp"
#include "common/validation.hpp"

namespace piconet::formation {

void SbcGains::validate() const {
  require_positive("k_1", k_1);
  require_positive("k_2", k_2);
}

void SbcTarget::validate() const {
  require_positive("d", d);
  detail::require_at_least_two_d("l_d", l_d, d);
  detail::require_finite("phi_d", phi_d);
}

double bearing_error(double phi_d, double phi) {
  const double e = wrap_angle(phi_d - phi);
  return e <= kHalfTurnThreshold ? e + 2.0 * std::numbers::pi : e;
}

Twist sbc(const RobotState& leader, const Pose& follower, const SbcTarget& target,
          const SbcGains& gains) {
  const SeparationBearing z = separation_bearing(leader.pose, follower, target.d);
  const double gamma = relative_heading(leader.pose, follower, z.phi);
  const double v_l = leader.twist.v;
  const double omega_l = leader.twist.omega;
  const double A = gains.k_1 * (target.l_d - z.l) + v_l * std::cos(z.phi);
  const double B =
      z.l * gains.k_2 * bearing_error(target.phi_d, z.phi) - v_l * std::sin(z.phi) + z.l * omega_l;
  const double c = std::cos(gamma);
  const double s = std::sin(gamma);
  return {A * c - B * s, (A * s + B * c) / target.d};
}

SeparationBearingRate sbc_relative_dynamics(const RobotState& leader, const Pose& follower,
                                            const Twist& u_f, double d) {
  const SeparationBearing z = separation_bearing(leader.pose, follower, d);
  const double gamma = relative_heading(leader.pose, follower, z.phi);
  const double v_l = leader.twist.v;
  const double c = std::cos(gamma);
  const double s = std::sin(gamma);
  const double l_dot = u_f.v * c + d * u_f.omega * s - v_l * std::cos(z.phi);
  const double phi_dot =
      (v_l * std::sin(z.phi) - u_f.v * s + d * u_f.omega * c) / z.l - leader.twist.omega;
  return {l_dot, phi_dot};
}

}  // namespace piconet::formation
