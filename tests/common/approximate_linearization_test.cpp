#include "common/tracking/approximate_linearization.hpp"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <complex>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/tracking/tracking_error.hpp"
#include "common/unicycle.hpp"
#include "tracking_test_support.hpp"
#include "validation_test_support.hpp"

namespace piconet::tracking {
namespace {

using test::pose_with_error;

Eigen::Vector3d error_rate(const Reference& ref, const Eigen::Vector3d& e,
                           const ApproximateLinearizationGains& gains) {
  return test::error_kinematics(ref, e,
                                approximate_linearization(pose_with_error(ref, e), ref, gains));
}

Reference linearization_reference(double v_d, double omega_d) {
  Reference ref;
  ref.x_d = 1.0;
  ref.y_d = -2.0;
  ref.theta_d = 0.6;
  ref.v_d = v_d;
  ref.omega_d = omega_d;
  return ref;
}

TEST(ApproximateLinearization, ZeroErrorGivesTheFeedforward) {
  const Reference ref = linearization_reference(0.7, -0.3);
  const Twist u = approximate_linearization(Pose{ref.x_d, ref.y_d, ref.theta_d}, ref, {});
  EXPECT_NEAR(u.v, 0.7, 1e-15);
  EXPECT_NEAR(u.omega, -0.3, 1e-15);
}

TEST(ApproximateLinearization, RecomputedFromTheErrorAndTheGainsOfEq15) {
  const Reference ref = linearization_reference(-0.9, 0.4);
  const ApproximateLinearizationGains gains{.zeta = 0.7, .b = 3.0};
  const Pose robot{0.5, -1.2, 1.4};
  const TrackingError e = tracking_error(robot, ref);
  const double a = std::sqrt(0.4 * 0.4 + 3.0 * 0.81);
  const double k = 2.0 * 0.7 * a;
  const double k_2 = 3.0 * 0.9;  // b |v_d|
  const Twist u = approximate_linearization(robot, ref, gains);
  EXPECT_NEAR(u.v, -0.9 * std::cos(e.e_3) + k * e.e_1, 1e-12);
  EXPECT_NEAR(u.omega, 0.4 - k_2 * e.e_2 + k * e.e_3, 1e-12);  // k_2 sign(v_d) = -k_2
}

// About e = 0 with constant (v_d, omega_d) the closed loop is linear and time
// invariant; its eigenvalues are the roots of
// (lambda + 2 zeta a)(lambda^2 + 2 zeta a lambda + a^2).
void expect_designed_eigenvalues(double v_d, double omega_d) {
  const ApproximateLinearizationGains gains{.zeta = 0.5, .b = 2.0};
  const Reference ref = linearization_reference(v_d, omega_d);
  const std::vector<std::complex<double>> got = test::linearized_eigenvalues(
      [&](const Eigen::Vector3d& e) { return error_rate(ref, e, gains); });
  const double a = std::sqrt(omega_d * omega_d + gains.b * v_d * v_d);
  const double z = gains.zeta;
  const std::vector<std::complex<double>> want = test::sorted(
      {{-2 * z * a, 0.0}, {-z * a, a * std::sqrt(1 - z * z)}, {-z * a, -a * std::sqrt(1 - z * z)}});
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(got[i].real(), want[i].real(), 1e-7) << "v_d " << v_d << " omega_d " << omega_d;
    EXPECT_NEAR(got[i].imag(), want[i].imag(), 1e-7) << "v_d " << v_d << " omega_d " << omega_d;
  }
}

TEST(ApproximateLinearization, LinearizedEigenvaluesOnAStraightLineAreTheDesignedRoots) {
  expect_designed_eigenvalues(0.8, 0.0);
  expect_designed_eigenvalues(-1.5, 0.0);  // backward
}

TEST(ApproximateLinearization, LinearizedEigenvaluesOnACircleAreTheDesignedRoots) {
  expect_designed_eigenvalues(0.5, 0.05);
  expect_designed_eigenvalues(1.0, -2.0);
}

TEST(ApproximateLinearization, ClosedLoopErrorDecaysOnTheEight) {
  const Trajectory tr = eight_trajectory();
  const double dt = 0.01;
  Reference ref = feedforward(0.0, tr, Direction::kForward);
  Pose p{ref.x_d - 0.5, ref.y_d + 0.5, ref.theta_d + 0.4};
  const double initial = std::hypot(0.5, 0.5);
  double error_at_20 = 0.0;
  double error = 0.0;
  for (long k = 0; k <= 6000; ++k) {
    ref = feedforward(static_cast<double>(k) * dt, tr, Direction::kForward, ref.theta_d);
    error = std::hypot(p.x - ref.x_d, p.y - ref.y_d);
    if (k == 2000) error_at_20 = error;
    p = integrate(p, approximate_linearization(p, ref, {}), dt);
  }
  EXPECT_LT(error_at_20, 0.05 * initial);
  EXPECT_LT(error, 1e-3);
}

// v_d = 0 (a reference at rest, Eq. 12's guard): no sign(v_d) is taken, the
// gains of Eq. (15) vanish with a, and the law returns finite inputs.
TEST(ApproximateLinearization, ReferenceAtRestGivesFiniteInputs) {
  Reference ref = feedforward(0.0, line_trajectory(Point{1, 1}, Point{0, 0}), Direction::kForward);
  const Twist u = approximate_linearization(Pose{0.0, 0.5, 0.3}, ref, {});
  EXPECT_NEAR(u.v, 0.0, 1e-15);
  EXPECT_NEAR(u.omega, 0.0, 1e-15);
  ref.omega_d = 0.2;  // turning on the spot: a = |omega_d|, k_1 = k_3 = 2 zeta a
  const Twist turn = approximate_linearization(Pose{1.0, 1.0, 0.0}, ref, {});
  EXPECT_NEAR(turn.v, 0.0, 1e-15);
  EXPECT_NEAR(turn.omega, 0.2, 1e-15);
}

std::string linearization_message(const ApproximateLinearizationGains& g) {
  return piconet::test::validate_message(g);
}

TEST(ApproximateLinearizationGains, ValidateNamesTheField) {
  EXPECT_EQ(linearization_message({}), "valid");
  EXPECT_EQ(linearization_message({.zeta = 0.0}), "zeta = 0: must be > 0");
  EXPECT_EQ(linearization_message({.b = -2.0}), "b = -2: must be > 0");
}

}  // namespace
}  // namespace piconet::tracking
