#pragma once
// Separation-bearing controller (l-phi), paper Eq. (7), (37)-(42), corrected.
//
// Symbols (SI units): leader pose p_l = (x_l, y_l, theta_l) [m, m, rad] and
// input u_l = (v_l [m/s], omega_l [rad/s]); follower pose p_f and input
// u_f = (v_f, omega_f); d [m] castor offset; l [m] separation and phi [rad]
// bearing of the follower's castor point from the leader (Eq. 6, see
// common/formation/relative.hpp); gamma = theta_l + phi - theta_f [rad].
//
// Relative kinematics, Eq. (7), derived from P - p_l = l e(theta_l + phi),
// e(a) = (cos a, sin a), P = p_f + d e(theta_f), and the unicycle Eq. (3):
// project P' - p_l' = v_f e(theta_f) + d omega_f e'(theta_f) - v_l e(theta_l)
// on e(theta_l + phi) and on its normal:
//
//   l'     = v_f cos(gamma) + d omega_f sin(gamma) - v_l cos(phi)
//   phi'   = (v_l sin(phi) - v_f sin(gamma) + d omega_f cos(gamma)) / l - omega_l
//   theta_f' = omega_f
//
// Eq. (7) as printed is correct. In the compact form of Eq. (37),
// z' = G u_f + F u_l with z = (l, phi):
//
//   G = [ cos(gamma)        d sin(gamma)     ]    F = [ -cos(phi)      0 ]
//       [ -sin(gamma) / l   d cos(gamma) / l ]        [ sin(phi) / l  -1 ]
//
// det G = d / l, as the paper's text says.
//   Paper typo, Eq. (38): G is printed as a 3x2 matrix with a third row
//   "l_lf l_lf"; the l belongs in the denominators of the second row as above.
//
// Control law, Eq. (40)-(41): u_f = G^-1 (p - F u_l) with
// p = (k_1 (l_d - l), k_2 e_phi) (e_phi the wrapped bearing error below).
// Writing
//
//   A = k_1 (l_d - l) + v_l cos(phi)
//   B = l k_2 e_phi - v_l sin(phi) + l omega_l,  e_phi = bearing_error(phi_d, phi)
//
// the equations read v_f cos(gamma) + d omega_f sin(gamma) = A and
// -v_f sin(gamma) + d omega_f cos(gamma) = B, a rotation of (v_f, d omega_f)
// by gamma, whose exact inverse is
//
//   v_f     = A cos(gamma) - B sin(gamma)
//   omega_f = (A sin(gamma) + B cos(gamma)) / d
//
// The closed loop then gives (l_d - l)' = -k_1 (l_d - l) and
// (phi_d - phi)' = -k_2 e_phi for constant targets.
//   Paper typos, Eq. (42): (a) it writes k_b and k_d for the gains k_1 and k_2
//   of Eq. (41) (k_b on the separation, k_d on the bearing) and l_1f, phi_1f
//   for l_lf, phi_lf; (b) it computes rho = A / cos(gamma),
//   v_f = rho - d omega_f tan(gamma),
//   omega_f = (cos(gamma) / d) (B + rho sin(gamma)). This is algebraically the
//   same law, but divides by cos(gamma), which vanishes whenever the line
//   from the leader to the castor point is perpendicular to the follower's
//   heading; the form above has no
//   singularity (G is invertible for every gamma since det G = d / l > 0 and
//   neither v_f nor omega_f divides by l).
// The bearing error is wrapped (the paper uses phi_d - phi): the measured
// phi is wrapped, so without it the error would jump by 2 pi when phi passes
// +-pi, as it does in the bearing switch of Eq. (48) (phi_d: pi/3 ->
// pi + pi/3, reached at the measured phi = -2 pi/3).
//
// Half-turn rule. A switch by pi (Eq. 48) puts the error at +-pi, where the
// sign of wrap(phi_d - phi) is that of a rounding residual (1e-14 rad) and
// the follower would swing either way. So a bearing error within
// kHalfTurnTolerance = 1e-9 rad of +-pi always turns the positive way: the
// error is taken positive, so phi increases towards phi_d (the follower
// swings counterclockwise about its leader). Exact arithmetic,
// in IEEE-754 double with round-to-nearest (bearing_error()):
//
//   e = wrap_angle(phi_d - phi)
//   if (e <= -pi + 1e-9) e = e + 2 pi
//
// where wrap_angle(a) (common/pose.hpp) is a itself if -pi < a <= pi, else
// w = fmod(a + pi, 2 pi), w += 2 pi if w <= 0, minus pi; pi is
// std::numbers::pi = 3.141592653589793 (0x1.921fb54442d18p+1), 2 pi is
// 6.283185307179586 (0x1.921fb54442d18p+2), and the threshold -pi + 1e-9 is
// the double sum, -3.141592652589793 (-0x1.921fb5421d1p+1, the constant
// kHalfTurnThreshold). So e lies in (-pi + 1e-9, pi + 1e-9]: a wrapped
// error in (-pi, -pi + 1e-9] becomes e + 2 pi, in (pi, pi + 1e-9]; one in
// (pi - 1e-9, pi] is kept. Once the turn has begun phi moves towards phi_d
// and e decreases from about pi, away from the threshold, so the rule never
// flips the turn back; the law's only jump is the wrap's, moved from -pi to
// -pi + 1e-9 rad.

#include <numbers>

#include "common/pose.hpp"

namespace piconet::formation {

/// A robot as another robot sees it: its pose and the input it holds.
struct RobotState {
  Pose pose;
  Twist twist;
};

struct SbcGains {
  double k_1 = 1.0;  ///< separation gain > 0 [1/s] (Eq. 47)
  double k_2 = 1.0;  ///< bearing gain > 0 [1/s]
  /// Throws std::invalid_argument, e.g. "k_1 = -1: must be > 0".
  void validate() const;
};

struct SbcTarget {
  double l_d = 2.0;                   ///< desired separation [m], >= 2d
  double phi_d = 1.0471975511965976;  ///< desired bearing [rad]
  double d = 1.0;                     ///< castor offset [m], > 0
  /// Throws std::invalid_argument: "d = 0: must be > 0",
  /// "l_d = 1.5: must be >= 2 d = 2 (collision limit of paper section 2)"
  /// (the collision condition l > 2d of section 2.1, relaxed to equality: the
  /// paper's Eq. (47) has l_d = 2d), "phi_d = nan: must be finite".
  void validate() const;
};

/// Half-turn tolerance [rad]: a bearing error within it of +-pi turns
/// counterclockwise (see the header comment).
inline constexpr double kHalfTurnTolerance = 1e-9;
/// -pi + kHalfTurnTolerance in double: -3.141592652589793.
inline constexpr double kHalfTurnThreshold = -std::numbers::pi + kHalfTurnTolerance;

/// The bearing error e_phi [rad] of Eq. (41): wrap_angle(phi_d - phi), plus
/// 2 pi where that is <= kHalfTurnThreshold; in (-pi + 1e-9, pi + 1e-9].
double bearing_error(double phi_d, double phi);

/// The law above: (v_f [m/s], omega_f [rad/s]) for the follower at `follower`
/// given its leader's pose and held input.
Twist sbc(const RobotState& leader, const Pose& follower, const SbcTarget& target,
          const SbcGains& gains);

/// Time derivatives of the SBC outputs (l' [m/s], phi' [rad/s]), Eq. (7).
struct SeparationBearingRate {
  double l_dot = 0.0;
  double phi_dot = 0.0;
};

/// Eq. (7) at the current poses, with inputs u_l (in `leader`) and u_f.
/// Requires l > 0 (phi' divides by l).
SeparationBearingRate sbc_relative_dynamics(const RobotState& leader, const Pose& follower,
                                            const Twist& u_f, double d);

}  // namespace piconet::formation
