#pragma once
// Cascaded systems controller (Lefeber, Robertsson, Nijmeijer 2001), paper
// Eq. (22) and Eq. (23).
//
//   v     = v_d + c_2 e_1 - c_3 omega_d e_2
//   omega = omega_d + c_1 e_3          (Eq. 22)
//   omega = omega_d + c_1 sin(e_3)     (Eq. 23)
//
// e = (e_1, e_2, e_3) the tracking error of Eq. (13) [m, m, rad] (e_3
// wrapped), (v_d, omega_d) the feedforward [m/s, rad/s], c_1 > 0 [1/s] the
// heading gain, c_2 > 0 [1/s] the longitudinal gain, c_3 > -1 [-] the weight
// of the cross term. With e_3 = 0 the position error obeys V' = -2 c_2 e_1^2
// for V = e_1^2 + (1 + c_3) e_2^2, so e_2 decays only when omega_d is
// persistently exciting. With the input held over a step dt the heading error
// is multiplied by (1 - c_1 dt) each step: the loop needs dt < 2 / c_1
// (9.2 ms for Table 1's c_1 = 216.9).

#include "common/feedforward.hpp"
#include "common/pose.hpp"

namespace piconet::tracking {

struct CascadedGains {
  double c_1 = 216.9;       ///< > 0 [1/s] (Table 1)
  double c_2 = 1.355;       ///< > 0 [1/s]
  double c_3 = -0.414;      ///< > -1
  bool use_sin_e3 = false;  ///< false: Eq. (22), true: Eq. (23)
  void validate() const;
};

Twist cascaded(const Pose& actual, const Reference& ref, const CascadedGains& gains);

}  // namespace piconet::tracking
