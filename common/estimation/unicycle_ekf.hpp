#pragma once
// An extended Kalman filter of a followed robot's unicycle state from a
// follower's range-bearing measurements (common/estimation/range_bearing_sensor.hpp).
//
// Why an EKF on the unicycle: the followed robot is a unicycle (paper Eq. 3)
// whose input is held over each step, so its motion over a step is the exact
// arc of common/unicycle.hpp, a smooth function of (x, y, theta, v, omega);
// the measurement is a smooth function of its position (and heading). Both are
// mildly nonlinear over one step of 5 ms and a few metres of range, where the
// first-order linearisation of the EKF is accurate (the unit test checks the
// Jacobians and the filter's consistency); an unscented filter would cost 11
// sigma points per step for no measured gain, and a particle filter far more.
// The unknown inputs are modelled as random walks (white acceleration), the
// "constant turn rate and velocity" model of target tracking.
//
// State s = (x, y, theta, v, omega): the followed robot's pose [m, m, rad] at
// t_k and the twist [m/s, rad/s] it holds. Per step of dt:
//   predict: s <- f(s) = (integrate((x, y, theta), (v, omega), dt), v, omega)
//            with phi = omega dt, h = phi / 2, mean heading a = theta + h:
//              x' = x + v dt sinc(h) cos(a),  y' = y + v dt sinc(h) sin(a),
//              theta' = theta + phi;
//            P <- F P F^T + Q, F = df/ds (transition_jacobian), Q the random
//            walk of the inputs, which are held over a step and change only
//            between steps (zero-order hold, as every robot here applies them):
//              Q = diag(0, 0, 0, accel_sigma^2 dt, angular_accel_sigma^2 dt);
//   update:  z = (r, beta[, psi]) from the follower's pose, h(s) the noise-free
//            measurement, H = dh/ds (measurement_jacobian), innovation
//            y = z - h(s) with its angles wrapped, S = H P H^T + R,
//            K = P H^T S^-1, s <- s + K y, P <- (I - K H) P (I - K H)^T + K R K^T
//            (Joseph form: symmetric and positive whatever the rounding).
// Initialised from the first measurement: the position it gives, with the
// covariance J R J^T of the polar-to-Cartesian map; the heading measured if
// the sensor measures it, else the follower's own heading with a standard
// deviation of kInitialHeadingSigma; v = omega = 0 with kInitialSpeedSigma and
// kInitialTurnRateSigma. Without a heading measurement theta is observable
// only while the robot moves (its path's direction).

#include <Eigen/Dense>

#include "common/estimation/range_bearing_sensor.hpp"
#include "common/formation/sbc.hpp"
#include "common/pose.hpp"

namespace piconet::estimation {

using EkfState = Eigen::Matrix<double, 5, 1>;
using EkfCovariance = Eigen::Matrix<double, 5, 5>;
/// Up to three measurement rows: range, bearing, relative heading.
using MeasurementVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 3, 1>;
using MeasurementJacobian = Eigen::Matrix<double, Eigen::Dynamic, 5, 0, 3, 5>;

inline constexpr double kInitialHeadingSigma = 0.5;   ///< [rad]
inline constexpr double kInitialSpeedSigma = 1.0;     ///< [m/s]
inline constexpr double kInitialTurnRateSigma = 1.0;  ///< [rad/s]

/// f(s): the state after dt [s] with the twist held (theta wrapped).
EkfState transition(const EkfState& s, double dt);
/// df/ds at s.
EkfCovariance transition_jacobian(const EkfState& s, double dt);
/// h(s): (r, beta) seen from `own`, and psi when `with_heading`.
MeasurementVector measurement(const EkfState& s, const Pose& own, bool with_heading);
/// dh/ds at s; s's position must differ from own's.
MeasurementJacobian measurement_jacobian(const EkfState& s, const Pose& own, bool with_heading);
/// The measurement as a vector in h()'s order.
MeasurementVector as_vector(const RangeBearing& z);

class UnicycleEkf {
 public:
  /// The noise model of `spec` (its sigmas); the filter starts uninitialised.
  explicit UnicycleEkf(const SensingSpec& spec);

  bool initialized() const { return initialized_; }
  /// Starts from the first measurement (see above).
  void initialize(const Pose& own, const RangeBearing& z);
  /// Starts from a given state and covariance.
  void initialize(const EkfState& s, const EkfCovariance& p);
  /// One step of dt [s] with the twist held. Initialised only.
  void predict(double dt);
  /// Takes one measurement from `own`. Initialised only.
  void update(const Pose& own, const RangeBearing& z);

  const EkfState& state() const { return s_; }
  const EkfCovariance& covariance() const { return p_; }
  /// The estimate as the laws take it: pose (theta wrapped) and twist.
  formation::RobotState estimate() const;
  /// Normalised estimation error squared e^T P^-1 e, e = truth - s (theta wrapped):
  /// chi-square with 5 degrees of freedom when the filter is consistent.
  double nees(const EkfState& truth) const;

 private:
  SensingSpec spec_;
  bool initialized_ = false;
  EkfState s_ = EkfState::Zero();
  EkfCovariance p_ = EkfCovariance::Identity();
};

}  // namespace piconet::estimation
