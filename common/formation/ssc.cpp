#include "common/formation/ssc.hpp"

#include <cmath>

#include "common/formation/relative.hpp"
#include "common/formation/target_validation.hpp"
#include "common/validation.hpp"

namespace piconet::formation {

void SscGains::validate() const {
  require_positive("k_1", k_1);
  require_positive("k_2", k_2);
}

void SscTarget::validate() const {
  require_positive("d", d);
  detail::require_at_least_two_d("l_1d", l_1d, d);
  detail::require_at_least_two_d("l_2d", l_2d, d);
  // min_sin = 1 would replace every denominator: the law would be gone.
  if (!(min_sin > 0.0 && min_sin < 1.0)) detail::fail("min_sin", min_sin, "must be > 0 and < 1");
}

Twist ssc(const RobotState& robot_1, const RobotState& robot_2, const Pose& follower,
          const SscTarget& target, const SscGains& gains) {
  const SscRelative z = ssc_relative(robot_1.pose, robot_2.pose, follower, target.d);
  const double A_1 = gains.k_1 * (target.l_1d - z.l_1) + robot_1.twist.v * std::cos(z.phi_1);
  const double A_2 = gains.k_2 * (target.l_2d - z.l_2) + robot_2.twist.v * std::cos(z.phi_2);
  double det = std::sin(z.gamma_2 - z.gamma_1);
  if (std::abs(det) < target.min_sin) det = det >= 0.0 ? target.min_sin : -target.min_sin;
  const double v_f = (A_1 * std::sin(z.gamma_2) - A_2 * std::sin(z.gamma_1)) / det;
  const double omega_f = (A_2 * std::cos(z.gamma_1) - A_1 * std::cos(z.gamma_2)) / (target.d * det);
  return {v_f, omega_f};
}

SeparationRates ssc_relative_dynamics(const RobotState& robot_1, const RobotState& robot_2,
                                      const Pose& follower, const Twist& u_f, double d) {
  const SscRelative z = ssc_relative(robot_1.pose, robot_2.pose, follower, d);
  auto rate = [&](double gamma, double phi, double v_i) {
    return u_f.v * std::cos(gamma) + d * u_f.omega * std::sin(gamma) - v_i * std::cos(phi);
  };
  return {rate(z.gamma_1, z.phi_1, robot_1.twist.v), rate(z.gamma_2, z.phi_2, robot_2.twist.v)};
}

}  // namespace piconet::formation
