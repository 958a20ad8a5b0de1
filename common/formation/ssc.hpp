#pragma once
// Separation-separation controller (l-l), paper Eq. (8), (9), (43), corrected.
//
// Symbols (SI units): robots 1 and 2 (the two robots followed; robot 2 may
// itself be a follower of robot 1) with poses p_i [m, m, rad] and inputs
// u_i = (v_i [m/s], omega_i [rad/s]); follower pose p_f, input
// u_f = (v_f, omega_f); d [m] castor offset; l_i [m], phi_i [rad] separation
// and bearing of the follower's castor point from robot i (Eq. 6 with robot i
// as the leader, Eq. 8); gamma_i = theta_i + phi_i - theta_f [rad].
//
// Relative kinematics, Eq. (9), as Eq. (7) with robot i as the leader:
//
//   l_i' = v_f cos(gamma_i) + d omega_f sin(gamma_i) - v_i cos(phi_i),  i = 1, 2
//
// Eq. (9) as printed is correct. Control law: asking l_i' = k_i (l_id - l_i)
// with A_i = k_i (l_id - l_i) + v_i cos(phi_i) gives the linear system
// v_f cos(gamma_i) + d omega_f sin(gamma_i) = A_i, whose determinant is
// sin(gamma_2 - gamma_1); by Cramer's rule
//
//   v_f     = (A_1 sin(gamma_2) - A_2 sin(gamma_1)) / sin(gamma_2 - gamma_1)
//   omega_f = (A_2 cos(gamma_1) - A_1 cos(gamma_2)) / (d sin(gamma_2 - gamma_1))
//
// and the closed loop gives (l_id - l_i)' = -k_i (l_id - l_i), i = 1, 2.
//   Paper typos, Eq. (43): (a) omega_f's numerator has the term
//   + v_2 cos(phi_2f) cos(gamma_1); it must be - v_2 cos(phi_2f) cos(gamma_1):
//     omega_f = (k_1 (l_1d - l_1) cos(gamma_2) + v_1 cos(phi_1) cos(gamma_2)
//                - v_2 cos(phi_2) cos(gamma_1) - k_2 (l_2d - l_2) cos(gamma_1))
//               / (d sin(gamma_1 - gamma_2))
//   which is the Cramer form above; (b) v_f = (A_1 - d omega_f sin(gamma_1))
//   / cos(gamma_1) is the first equation solved for v_f: right once omega_f
//   is, but singular at cos(gamma_1) = 0, where the system itself is not.
//
// Singularity guard: gamma_1 - gamma_2 is the angle at the castor point
// between the directions from robot 1 and from robot 2 (gamma_1 - gamma_2 =
// (theta_1 + phi_1) - (theta_2 + phi_2)), so the system is singular exactly
// when P, p_1 and p_2 are collinear. When |sin(gamma_2 - gamma_1)| < min_sin
// the denominator sin(gamma_2 - gamma_1) is saturated to min_sin with its
// sign: replaced by +min_sin if it is >= 0 (an exact zero of either sign
// included) and by -min_sin otherwise. The inputs stay bounded by
// (|A_1| + |A_2|) / min_sin (and / (d min_sin) for omega_f), keep the sign of
// the exact solution and are continuous at the guard's edge; inside the
// guard the errors no longer decay exactly as e' = -k e.
//
// Eq. (49) says phi_1f^d = 3 pi / 2 = (240 deg); 3 pi / 2 is 270 deg. We take
// 240 deg = 4 pi / 3: with phi_2f^d = 2 pi / 3 = 120 deg and l_1d = l_2d = 2
// the two bearings are consistent (robots heading alike, robot 2 at
// 2 sqrt 3 directly to robot 1's right, the follower at (-1, -sqrt 3) in
// robot 1's frame), whereas for that layout 270 deg lies exactly halfway
// between the bearings of the two points at the desired separations (240
// and 300 deg) and would pick neither. The bearings enter no law: they only
// pick one of the two formation points (see ssc_formation_point).

#include "common/formation/sbc.hpp"
#include "common/pose.hpp"

namespace piconet::formation {

struct SscGains {
  double k_1 = 1.0;  ///< gain on l_1f > 0 [1/s] (Eq. 49)
  double k_2 = 1.0;  ///< gain on l_2f > 0 [1/s]
  /// Throws std::invalid_argument, e.g. "k_2 = 0: must be > 0".
  void validate() const;
};

struct SscTarget {
  double l_1d = 2.0;      ///< desired separation from robot 1 [m], >= 2d
  double l_2d = 2.0;      ///< desired separation from robot 2 [m], >= 2d
  double d = 1.0;         ///< castor offset [m]
  double min_sin = 1e-3;  ///< guard on |sin(gamma_1 - gamma_2)|, in (0, 1)
  /// Throws std::invalid_argument: "d = 0: must be > 0",
  /// "l_1d = 1.5: must be >= 2 d = 2 (collision limit of paper section 2)",
  /// "min_sin = 1: must be > 0 and < 1".
  void validate() const;
};

/// The law above: (v_f [m/s], omega_f [rad/s]) for the follower at `follower`
/// given the poses and held inputs of robots 1 and 2.
Twist ssc(const RobotState& robot_1, const RobotState& robot_2, const Pose& follower,
          const SscTarget& target, const SscGains& gains);

/// Time derivatives of the SSC outputs (l_1' [m/s], l_2' [m/s]), Eq. (9).
struct SeparationRates {
  double l_1_dot = 0.0;
  double l_2_dot = 0.0;
};

/// Eq. (9) at the current poses, with inputs u_1, u_2 (in the states) and u_f.
SeparationRates ssc_relative_dynamics(const RobotState& robot_1, const RobotState& robot_2,
                                      const Pose& follower, const Twist& u_f, double d);

}  // namespace piconet::formation
