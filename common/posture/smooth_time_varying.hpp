#pragma once
// Smooth time-varying posture stabilization (Samson; Canudas de Wit, Khennouf,
// Samson, Sordalen 1994), paper Eq. (14)-(16) with Eq. (50)-(51).
//
// The law is the nonlinear tracking law of Eq. (16) applied to a virtual
// reference that the controller generates itself (Eq. 50). Everything is
// written in the goal frame (the goal at (0, 0) heading 0), with the robot at
// (x, y, theta):
//
//   y_d = 0, theta_d = 0, omega_d = 0                          Eq. (50)
//   v_d = x_d' = -k_5 x_d + g(e, t)
//   g(e, t) = (exp(k_6 e_2) - 1) / (exp(k_6 e_2) + 1) sin(t) = tanh(k_6 e_2 / 2) sin(t)
//   e = Eq. (13) with p_d = (x_d, 0, 0):
//     e_1 = cos(theta) (x_d - x) - sin(theta) y
//     e_2 = -sin(theta) (x_d - x) - cos(theta) y
//     e_3 = wrap(-theta)
//   v     = v_d cos(e_3) + k_1 e_1                             Eq. (16)
//   omega = k_4 v_d sinc(e_3) e_2 + k_3 e_3
//
// with sinc(e_3) = sin(e_3)/e_3 (1 at e_3 = 0: the guard of Eq. 16's
// quotient). The time t [s] enters through sin(t) (t in seconds read as
// radians, a period of 2 pi s). Symbols: x_d the virtual reference [m]
// (compensator state, owned and stepped by the caller), e_1, e_2 [m], e_3
// [rad], k_1, k_3, k_5 [1/s], k_4 [1/m^2 . m] = [1/m], k_6 [1/m]. The gains
// are the constants of Eq. (51), not the scheduled gains of Eq. (15).
//
// Initial state: x_d(0) = x(0), the robot's own coordinate along the goal's
// x axis (see initial_state()), so the virtual reference starts level with
// the robot and the law starts from e_1 = -sin(theta) ... only the lateral
// offset y to remove.
//
// Paper corrections: Eq. (16) writes cos(theta), sin(theta) where the robot's
// heading theta_l is meant (it is the rotation of Eq. 13), and theta_d -
// theta_l unwrapped; here e_3 is wrapped. Eq. (14)-(15) name the lateral
// gain k_2 (= b |v_d|) while Eq. (16) and Eq. (51) name it k_4; k_4 is used.

#include "common/pose.hpp"

namespace piconet::posture {

struct SmoothTimeVaryingGains {
  double k_1 = 0.5;   ///< Eq. (51) [1/s], > 0
  double k_3 = 1.0;   ///< [1/s], > 0
  double k_4 = 2.0;   ///< [1/m], > 0
  double k_5 = 1.0;   ///< [1/s], > 0
  double k_6 = 50.0;  ///< [1/m], > 0
  void validate() const;
};

/// Compensator state owned by the caller (the virtual reference x_d of Eq. 50,
/// in the goal frame) [m].
struct SmoothTimeVaryingState {
  double x_d = 0.0;
};

struct SmoothTimeVaryingOutput {
  Twist twist;
  double x_d_dot = 0.0;  ///< the caller steps x_d += x_d_dot*dt
};

/// x_d(0) = the x coordinate of `actual` in the goal frame.
SmoothTimeVaryingState initial_state(const Pose& actual, const Pose& goal);

SmoothTimeVaryingOutput smooth_time_varying(const Pose& actual, const Pose& goal, double t,
                                            const SmoothTimeVaryingState& state,
                                            const SmoothTimeVaryingGains& gains);

/// The state after one step of length dt [s]: x_d + x_d' dt.
SmoothTimeVaryingState step(const SmoothTimeVaryingState& state,
                            const SmoothTimeVaryingOutput& output, double dt);

}  // namespace piconet::posture
