#pragma once
// Full-state linearization via dynamic feedback (Oriolo, De Luca, Vendittelli
// 2002), paper Eq. (32)-(35).
//
// One integrator xi is added on the forward speed (Eq. 27): v = xi, xi' = a.
// The output z = (x, y) then has z'' = r with
//
//   v     = xi                                           Eq. (32)
//   omega = (r_2 cos(theta) - r_1 sin(theta)) / xi
//   a     = xi' = r_1 cos(theta) + r_2 sin(theta)
//   x' = xi cos(theta),  y' = xi sin(theta)               Eq. (33)
//   r_1 = x_d'' + k_p1 (x_d - x) + k_d1 (x_d' - x')       Eq. (35)
//   r_2 = y_d'' + k_p2 (y_d - y) + k_d2 (y_d' - y')
//
// so each position error e = p_d - p obeys e'' + k_d e' + k_p e = 0 (Eq. 36
// Hurwitz for k_p, k_d > 0). Symbols: (x, y, theta) the pose [m, m, rad],
// xi the compensator state (the forward speed) [m/s], a its rate [m/s^2],
// r the auxiliary input (the commanded acceleration of (x, y)) [m/s^2],
// k_p [1/s^2], k_d [1/s], (x_d, y_d) and derivatives from the trajectory.
//
// Guard: omega is singular at xi = 0 (Eq. 30's decoupling matrix has
// determinant xi). The guard only keeps omega finite: omega's denominator is
// guarded_xi(xi) = xi if |xi| >= xi_min, else xi_min with the sign of xi
// (+xi_min for xi = +0, -xi_min for xi = -0). Everything else uses the
// state's own xi, also inside the band |xi| < xi_min: v = xi exactly
// (Eq. 32), x' = xi cos(theta), y' = xi sin(theta) in r (Eq. 33), and a does
// not depend on xi. So the law is Eq. (32)-(35) wherever |xi| >= xi_min and
// differs from it only in omega inside the band; the caller's state is
// stepped with a as usual.
//
// Paper corrections: Table 1 writes "zeta(0) = v(0)" for the initial
// compensator state; it is xi(0) = v_d(0) (and Table 1's v_d(0) = 0.0125
// m/s is not |p_d'(0)| of any of Eq. 44-46: 0.559, 10.05 and 0.5 m/s).
// Eq. (25) writes "xi = c + d r" for the compensator dynamics
// xi' = c + d r. Eq. (29) says "differentiating Eq. (27)"; it is Eq. (28).

#include "common/feedforward.hpp"
#include "common/pose.hpp"

namespace piconet::tracking {

struct DynamicFeedbackGains {
  double k_p1 = 1.0;  ///< > 0 [1/s^2] (Table 1)
  double k_p2 = 1.0;
  double k_d1 = 0.7;  ///< > 0 [1/s]
  double k_d2 = 0.7;
  double xi_min = 1e-3;  ///< singularity guard on |xi| [m/s], > 0
  void validate() const;
};

/// Compensator state owned by the caller: xi = v [m/s].
struct DynamicFeedbackState {
  double xi = 0.0;
};

struct DynamicFeedbackOutput {
  Twist twist;     ///< (v, omega) to hold over the step; v = xi (unguarded)
  double a = 0.0;  ///< xi' [m/s^2]; the caller steps xi += a*dt
};

/// xi with the guard applied: xi itself if |xi| >= xi_min, else xi_min with
/// the sign of xi (+xi_min for xi = 0).
double guarded_xi(double xi, double xi_min);

/// The compensator output of Eq. (32) for a given auxiliary input r [m/s^2]
/// (shared by the tracking law and the posture law of Eq. 20): v = xi,
/// omega = (r_2 cos(theta) - r_1 sin(theta)) / guarded_xi(xi, xi_min),
/// a = r_1 cos(theta) + r_2 sin(theta).
DynamicFeedbackOutput dynamic_compensator(double theta, double xi, Point r, double xi_min);

DynamicFeedbackOutput dynamic_feedback(const Pose& actual, const DynamicFeedbackState& state,
                                       const Reference& ref, const DynamicFeedbackGains& gains);

/// The state after one step of length dt [s]: xi + a dt (explicit Euler,
/// consistent with the input held over the step).
DynamicFeedbackState step(const DynamicFeedbackState& state, const DynamicFeedbackOutput& output,
                          double dt);

}  // namespace piconet::tracking
