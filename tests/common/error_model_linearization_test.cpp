#include "common/tracking/error_model_linearization.hpp"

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
                           const ErrorModelGains& gains) {
  return test::error_kinematics(ref, e,
                                error_model_linearization(pose_with_error(ref, e), ref, gains));
}

TEST(ErrorModelLinearization, ZeroErrorGivesTheFeedforward) {
  Reference ref;
  ref.x_d = 2.0;
  ref.theta_d = 1.0;
  ref.v_d = 0.4;
  ref.omega_d = 0.2;
  const Twist u = error_model_linearization(Pose{2.0, 0.0, 1.0}, ref, {});
  EXPECT_NEAR(u.v, 0.4, 1e-15);
  EXPECT_NEAR(u.omega, 0.2, 1e-15);
}

TEST(ErrorModelLinearization, RecomputedFromEq24) {
  Reference ref;
  ref.x_d = 1.0;
  ref.y_d = 1.0;
  ref.theta_d = 0.3;
  ref.v_d = 0.9;
  ref.omega_d = -0.1;
  const Pose robot{0.2, 1.5, -0.4};
  const TrackingError e = tracking_error(robot, ref);
  const ErrorModelGains g{};
  const Twist u = error_model_linearization(robot, ref, g);
  EXPECT_NEAR(u.v, 0.9 * std::cos(e.e_3) + 10.0 * e.e_1, 1e-12);
  EXPECT_NEAR(u.omega, -0.1 + 0.9 * (0.0064 * e.e_2 + 0.16 * std::sin(e.e_3)), 1e-12);
}

// On a straight line about e = 0: e_1' = -K_x e_1 and
// e_2'' + v_d K_theta e_2' + v_d^2 K_y e_2 = 0 (Kanayama's characteristic equation).
TEST(ErrorModelLinearization, LinearizedEigenvaluesOnAStraightLine) {
  const ErrorModelGains gains{.K_x = 2.0, .K_y = 0.5, .K_theta = 0.6};
  Reference ref;
  ref.theta_d = 0.7;
  ref.v_d = 1.5;
  const std::vector<std::complex<double>> got = test::linearized_eigenvalues(
      [&](const Eigen::Vector3d& e) { return error_rate(ref, e, gains); });
  const double p = ref.v_d * gains.K_theta;        // 0.9
  const double q = ref.v_d * ref.v_d * gains.K_y;  // 1.125
  const double im = std::sqrt(q - p * p / 4);      // complex pair
  EXPECT_NEAR(got[0].real(), -gains.K_x, 1e-7);
  EXPECT_NEAR(got[1].real(), -p / 2, 1e-7);
  EXPECT_NEAR(got[1].imag(), -im, 1e-7);
  EXPECT_NEAR(got[2].real(), -p / 2, 1e-7);
  EXPECT_NEAR(got[2].imag(), im, 1e-7);
}

TEST(ErrorModelLinearization, ClosedLoopErrorDecaysOnALine) {
  // Table 1 gains, v_d = 2 m/s: the lateral mode has natural frequency
  // v_d sqrt(K_y) = 0.16 rad/s and is critically damped.
  const Trajectory tr = line_trajectory(Point{0, 0}, Point{2.0, 0.0});
  const double dt = 0.01;
  Pose p{0.2, 0.5, 0.3};
  double error = 0.0;
  for (long k = 0; k <= 8000; ++k) {
    const Reference ref = feedforward(static_cast<double>(k) * dt, tr, Direction::kForward);
    error = std::hypot(p.x - ref.x_d, p.y - ref.y_d);
    p = integrate(p, error_model_linearization(p, ref, {}), dt);
  }
  EXPECT_LT(error, 1e-3);
}

std::string error_model_message(const ErrorModelGains& g) {
  return piconet::test::validate_message(g);
}

TEST(ErrorModelGains, ValidateNamesTheField) {
  EXPECT_EQ(error_model_message({}), "valid");
  EXPECT_EQ(error_model_message({.K_x = -10.0}), "K_x = -10: must be > 0");
  EXPECT_EQ(error_model_message({.K_y = 0.0}), "K_y = 0: must be > 0");
  EXPECT_EQ(error_model_message({.K_theta = -0.16}), "K_theta = -0.16: must be > 0");
}

}  // namespace
}  // namespace piconet::tracking
