#include "common/tracking/cascaded.hpp"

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
                           const CascadedGains& gains) {
  return test::error_kinematics(ref, e, cascaded(pose_with_error(ref, e), ref, gains));
}

Reference cascaded_reference(double v_d, double omega_d) {
  Reference ref;
  ref.x_d = -1.0;
  ref.y_d = 3.0;
  ref.theta_d = -2.0;
  ref.v_d = v_d;
  ref.omega_d = omega_d;
  return ref;
}

TEST(Cascaded, ZeroErrorGivesTheFeedforward) {
  const Reference ref = cascaded_reference(0.5, 0.05);
  for (bool use_sin : {false, true}) {
    const Twist u =
        cascaded(Pose{ref.x_d, ref.y_d, ref.theta_d}, ref, CascadedGains{.use_sin_e3 = use_sin});
    EXPECT_NEAR(u.v, 0.5, 1e-15);
    EXPECT_NEAR(u.omega, 0.05, 1e-15);
  }
}

TEST(Cascaded, Eq22UsesTheHeadingErrorAndEq23ItsSine) {
  const Reference ref = cascaded_reference(0.8, -0.3);
  const Pose robot{-0.2, 2.1, -1.1};
  const TrackingError e = tracking_error(robot, ref);
  const CascadedGains g22{};
  const CascadedGains g23{.use_sin_e3 = true};
  const Twist u22 = cascaded(robot, ref, g22);
  const Twist u23 = cascaded(robot, ref, g23);
  const double v = 0.8 + g22.c_2 * e.e_1 - g22.c_3 * (-0.3) * e.e_2;
  EXPECT_NEAR(u22.v, v, 1e-12);
  EXPECT_NEAR(u23.v, v, 1e-12);
  EXPECT_NEAR(u22.omega, -0.3 + g22.c_1 * e.e_3, 1e-12);
  EXPECT_NEAR(u23.omega, -0.3 + g22.c_1 * std::sin(e.e_3), 1e-12);
}

// With e_3 = 0, V = e_1^2 + (1 + c_3) e_2^2 decreases as V' = -2 c_2 e_1^2
// (the cascade argument of Lefeber et al.).
TEST(Cascaded, LyapunovFunctionOfThePositionErrorDecreases) {
  const CascadedGains gains{};
  const Reference ref = cascaded_reference(0.6, 0.4);
  for (const Eigen::Vector3d& e :
       {Eigen::Vector3d{0.3, -0.2, 0.0}, Eigen::Vector3d{-1.0, 2.0, 0.0}}) {
    const Eigen::Vector3d rate = error_rate(ref, e, gains);
    const double v_dot = 2 * e(0) * rate(0) + 2 * (1 + gains.c_3) * e(1) * rate(1);
    EXPECT_NEAR(v_dot, -2 * gains.c_2 * e(0) * e(0), 1e-12);
  }
}

// About e = 0 the loop is block triangular: eigenvalue -c_1 (heading) and the
// roots of lambda^2 + c_2 lambda + (1 + c_3) omega_d^2. On Eq. (46)
// (v_d = 0.5 m/s, omega_d = 0.05 rad/s) the slow root is about -1.1e-3 1/s:
// the lateral error needs ~900 s per e-fold, which is why the paper sees the
// law "fail" on that circle.
TEST(Cascaded, LinearizedEigenvaluesShowTheSlowLateralModeOfEq46) {
  const CascadedGains gains{};
  const double v_d = 0.5;
  const double omega_d = 0.05;
  const Reference ref = cascaded_reference(v_d, omega_d);
  std::vector<double> got;
  for (const std::complex<double>& lambda : test::linearized_eigenvalues(
           [&](const Eigen::Vector3d& e) { return error_rate(ref, e, gains); })) {
    EXPECT_NEAR(lambda.imag(), 0.0, 1e-9);
    got.push_back(lambda.real());
  }
  const double q = (1 + gains.c_3) * omega_d * omega_d;
  const double disc = std::sqrt(gains.c_2 * gains.c_2 - 4 * q);
  EXPECT_NEAR(got[0], -gains.c_1, 1e-6);
  EXPECT_NEAR(got[1], (-gains.c_2 - disc) / 2, 1e-7);
  EXPECT_NEAR(got[2], (-gains.c_2 + disc) / 2, 1e-9);
  EXPECT_LT(got[2], -1.0e-3);
  EXPECT_GT(got[2], -1.2e-3);
}

// Input held over dt: the heading error is multiplied by (1 - c_1 dt) per step
// on a straight line, so the loop is stable only for dt < 2 / c_1.
TEST(Cascaded, HeldHeadingInputContractsByOneMinusC1Dt) {
  const CascadedGains gains{};
  const Trajectory line = line_trajectory(Point{0, 0}, Point{1.0, 0.0});
  for (double dt : {0.005, 0.01}) {
    const Reference r0 = feedforward(0.0, line, Direction::kForward);
    const Pose p0{0.0, 0.0, -1e-4};
    const Pose p1 = integrate(p0, cascaded(p0, r0, gains), dt);
    const Reference r1 = feedforward(dt, line, Direction::kForward);
    const double ratio = tracking_error(p1, r1).e_3 / tracking_error(p0, r0).e_3;
    EXPECT_NEAR(ratio, 1 - gains.c_1 * dt, 1e-6) << dt;
  }
  EXPECT_LT(std::abs(1 - gains.c_1 * 0.005), 1.0);
  EXPECT_GT(std::abs(1 - gains.c_1 * 0.01), 1.0);
}

TEST(Cascaded, ClosedLoopErrorDecaysOnAPersistentlyExcitingCircle) {
  // omega_d = 1 rad/s: lateral mode roots of lambda^2 + 1.355 lambda + 0.586.
  const Trajectory tr = circle_trajectory(Point{0, 0}, 1.0, 1.0, 0.0);
  const double dt = 0.005;
  for (bool use_sin : {false, true}) {
    Reference ref = feedforward(0.0, tr, Direction::kForward);
    Pose p{ref.x_d + 0.3, ref.y_d - 0.2, ref.theta_d - 0.5};
    double error = 0.0;
    for (long k = 0; k <= 6000; ++k) {
      ref = feedforward(static_cast<double>(k) * dt, tr, Direction::kForward, ref.theta_d);
      error = std::hypot(p.x - ref.x_d, p.y - ref.y_d);
      p = integrate(p, cascaded(p, ref, CascadedGains{.use_sin_e3 = use_sin}), dt);
    }
    EXPECT_LT(error, 1e-3) << use_sin;
  }
}

std::string cascaded_message(const CascadedGains& g) { return piconet::test::validate_message(g); }

TEST(CascadedGains, ValidateNamesTheField) {
  EXPECT_EQ(cascaded_message({}), "valid");
  EXPECT_EQ(cascaded_message({.c_1 = 0.0}), "c_1 = 0: must be > 0");
  EXPECT_EQ(cascaded_message({.c_2 = -1.355}), "c_2 = -1.355: must be > 0");
  EXPECT_EQ(cascaded_message({.c_3 = -1.0}), "c_3 = -1: must be > -1");
  EXPECT_EQ(cascaded_message({.c_3 = -0.999}), "valid");
}

}  // namespace
}  // namespace piconet::tracking
