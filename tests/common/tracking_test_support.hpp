#pragma once
// Shared by the tests of the tracking laws: poses with a given tracking error,
// the error kinematics of Eq. (13) and the eigenvalues of the closed loop
// linearized about e = 0.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <complex>
#include <vector>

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

// Sorted by real part, then imaginary part.
inline std::vector<std::complex<double>> sorted(std::vector<std::complex<double>> v) {
  std::sort(v.begin(), v.end(), [](auto a, auto b) {
    return a.real() != b.real() ? a.real() < b.real() : a.imag() < b.imag();
  });
  return v;
}

// The eigenvalues of a 3x3 matrix, sorted (as sorted() does).
// Compiled once, in tracking_test_support.cpp: Eigen's eigenvalue solver is
// the heaviest template of these tests to instantiate.
std::vector<std::complex<double>> sorted_eigenvalues(const Eigen::Matrix3d& m);

// The eigenvalues of e' = rate(e) linearized about e = 0 (the Jacobian by
// central differences with step h), sorted.
template <typename Rate>
std::vector<std::complex<double>> linearized_eigenvalues(Rate&& rate, double h = 1e-6) {
  Eigen::Matrix3d jacobian;
  for (int j = 0; j < 3; ++j) {
    Eigen::Vector3d dp = Eigen::Vector3d::Zero();
    dp(j) = h;
    jacobian.col(j) = (rate(dp) - rate(-dp)) / (2 * h);
  }
  return sorted_eigenvalues(jacobian);
}

}  // namespace piconet::tracking::test
