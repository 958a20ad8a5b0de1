#pragma once
// Shared by the tests of the tracking laws: poses with a given tracking error
// and the error kinematics of Eq. (13).

#include <Eigen/Dense>
#include <cmath>

#include "common/feedforward.hpp"
#include "common/pose.hpp"

namespace piconet::tracking::test {

// The pose whose tracking error of Eq. (13) against `ref` is e.
inline Pose pose_with_error(const Reference& ref, const Eigen::Vector3d& e) {
  const double theta = ref.theta_d - e(2);
  return Pose{ref.x_d - e(0) * std::cos(theta) + e(1) * std::sin(theta),
              ref.y_d - e(0) * std::sin(theta) - e(1) * std::cos(theta), theta};
}

// Error kinematics of a unicycle with input u tracking a reference moving with (v_d, omega_d):
// e_1' = omega e_2 - v + v_d cos e_3, e_2' = -omega e_1 + v_d sin e_3, e_3' = omega_d - omega.
inline Eigen::Vector3d error_kinematics(const Reference& ref, const Eigen::Vector3d& e,
                                        const Twist& u) {
  return Eigen::Vector3d{u.omega * e(1) - u.v + ref.v_d * std::cos(e(2)),
                         -u.omega * e(0) + ref.v_d * std::sin(e(2)), ref.omega_d - u.omega};
}

}  // namespace piconet::tracking::test
