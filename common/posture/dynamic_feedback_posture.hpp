#pragma once
// Posture stabilization by dynamic feedback linearization (De Luca, Oriolo,
// Vendittelli 2000), paper Eq. (20) with the compensator of Eq. (32).
//
// In the goal frame (the goal at (0, 0) heading 0), with the robot at
// (x, y, theta) and the compensator state xi (the forward speed):
//
//   x' = xi cos(theta),  y' = xi sin(theta)                    Eq. (33)
//   r_1 = -k_p1 x - k_d1 x'                                    Eq. (20)
//   r_2 = -k_p2 y - k_d2 y'
//   v = xi,  omega = (r_2 cos(theta) - r_1 sin(theta)) / xi,
//   a = xi' = r_1 cos(theta) + r_2 sin(theta)                  Eq. (32)
//
// so x'' + k_d1 x' + k_p1 x = 0 and y'' + k_d2 y' + k_p2 y = 0: the position
// converges exponentially to the goal (the final heading is not controlled
// by this law; it is the direction of the slowest mode, here the goal's x
// axis or its opposite). Units: k_p [1/s^2], k_d [1/s], xi [m/s].
//
// Singularity xi = 0: the robot starts at rest, where omega is undefined and
// the decoupling matrix of Eq. (30) is singular. Treatment:
//  - initial_state() starts xi at +xi_0 if the goal lies ahead of the robot
//    (cos of the bearing to the goal seen from the robot >= 0) and at -xi_0
//    if it lies behind, so the first motion points towards the goal;
//  - during the run, as in the tracking law, the guard only keeps omega
//    finite: omega's denominator is tracking::guarded_xi(xi) (xi_min with
//    the sign of xi where |xi| < xi_min), while v = xi and
//    (x', y') = xi (cos(theta), sin(theta)) use the state's own xi, also
//    inside the band. Near the goal xi tends to 0 with the position error and
//    the robot stops with it (no creep at +-xi_min): the Fig. 18 and 19 runs
//    (60 s, dt 0.01 s) end 1.4e-14 and 2.0e-9 m from the goal.
//
// Paper corrections: Eq. (20) prints r_1 = -k_p1 (x) - k_d1 (x'): these are
// the coordinates of the robot relative to the goal (not the world frame
// unless the goal is the origin) and x' is xi cos(theta) of Eq. (33).

#include "common/pose.hpp"
#include "common/tracking/dynamic_feedback.hpp"

namespace piconet::posture {

struct DynamicFeedbackPostureGains {
  double k_p1 = 2.0;     ///< Eq. (53) [1/s^2], > 0
  double k_d1 = 3.0;     ///< [1/s], > 0
  double k_p2 = 12.0;    ///< [1/s^2], > 0
  double k_d2 = 7.0;     ///< [1/s], > 0
  double xi_min = 1e-3;  ///< singularity guard on |xi| [m/s], > 0
  double xi_0 = 1.0;     ///< |xi(0)| of initial_state() [m/s], > 0
  void validate() const;
};

/// xi(0) = +-xi_0, the sign pointing the first motion towards the goal.
tracking::DynamicFeedbackState initial_state(const Pose& actual, const Pose& goal,
                                             const DynamicFeedbackPostureGains& gains);

tracking::DynamicFeedbackOutput dynamic_feedback_posture(
    const Pose& actual, const Pose& goal, const tracking::DynamicFeedbackState& state,
    const DynamicFeedbackPostureGains& gains);

}  // namespace piconet::posture
