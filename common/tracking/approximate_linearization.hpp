#pragma once
// Approximate linearization (Oriolo, De Luca, Vendittelli 2002), paper Eq. (21)
// with the gains of Eq. (15).
//
//   v     = v_d cos(e_3) + k_1 e_1
//   omega = omega_d + b v_d e_2 + k_3 e_3
//   k_1 = k_3 = 2 zeta a,  a = sqrt(omega_d^2 + b v_d^2),  k_2 = b |v_d|
//
// with e = (e_1, e_2, e_3) the tracking error of Eq. (13) [m, m, rad],
// (v_d, omega_d) the feedforward of Eq. (11)-(12) [m/s, rad/s], zeta the
// damping [-] and b [1/m^2] the gain that sets the natural frequency a [1/s]
// of the linearized error. About e = 0 the closed-loop error has the
// characteristic polynomial (lambda + 2 zeta a)(lambda^2 + 2 zeta a lambda + a^2).
//
// Paper corrections: Eq. (21) writes the lateral term "k_2 sign(v_d) e_2"
// with k_2 = b |v_d| from Eq. (15); the product is b v_d e_2, written so here
// (no sign() of 0 needed). Eq. (21) writes cos(theta), sin(theta) for the
// robot's heading theta_l and the raw difference theta_d - theta_l; the
// heading error e_3 is wrapped.

#include "common/feedforward.hpp"
#include "common/pose.hpp"

namespace piconet::tracking {

struct ApproximateLinearizationGains {
  double zeta = 0.5;  ///< damping, > 0 (Table 1)
  double b = 2.0;     ///< [1/m^2] > 0 (Table 1)
  /// Throws std::invalid_argument naming the field and the rule.
  void validate() const;
};

Twist approximate_linearization(const Pose& actual, const Reference& ref,
                                const ApproximateLinearizationGains& gains);

}  // namespace piconet::tracking
