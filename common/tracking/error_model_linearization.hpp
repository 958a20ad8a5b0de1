#pragma once
// Linearization of the error model (Kanayama, Kimura, Miyazaki, Noguchi 1990),
// paper Eq. (24).
//
//   v     = v_d cos(e_3) + K_x e_1
//   omega = omega_d + v_d (K_y e_2 + K_theta sin(e_3))
//
// e = (e_1, e_2, e_3) the tracking error of Eq. (13) [m, m, rad],
// (v_d, omega_d) the feedforward [m/s, rad/s], K_x > 0 [1/s],
// K_y > 0 [1/m^2], K_theta > 0 [1/m]. Locally asymptotically stable for
// v_d > 0; about e = 0 on a straight line the lateral error obeys
// e_2'' + v_d K_theta e_2' + v_d^2 K_y e_2 = 0 (Kanayama's critical damping
// is K_theta = 2 sqrt(K_y); Table 1's 0.16 = 2 sqrt(0.0064)).

#include "common/feedforward.hpp"
#include "common/pose.hpp"

namespace piconet::tracking {

struct ErrorModelGains {
  double K_x = 10.0;      ///< > 0 [1/s] (Table 1)
  double K_y = 0.0064;    ///< > 0 [1/m^2]
  double K_theta = 0.16;  ///< > 0 [1/m]
  void validate() const;
};

Twist error_model_linearization(const Pose& actual, const Reference& ref,
                                const ErrorModelGains& gains);

}  // namespace piconet::tracking
