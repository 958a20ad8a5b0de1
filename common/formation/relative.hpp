#pragma once
// Relative coordinates of a follower, paper Eq. (6) and (8), and the
// formation points a follower's castor point must reach.
//
// Geometry (paper Fig. 1). Each robot's pose p = (x, y, theta) is the midpoint
// of its rear axle and its heading. The follower is controlled through its
// castor point P, d [m] ahead of the rear-axle midpoint:
//
//   P = (x_f + d cos theta_f, y_f + d sin theta_f)
//
// Eq. (6) written as a vector identity: the castor point seen from the
// leader's rear-axle midpoint at distance l and at bearing phi measured in
// the leader's frame (counter-clockwise from its heading):
//
//   P - p_l = l (cos(theta_l + phi), sin(theta_l + phi))
//
// (Eq. (6)'s phi = pi - atan2(P_y - y_l, x_l - P_x) - theta_l reduces to
// atan2(P_y - y_l, P_x - x_l) - theta_l, since atan2(y, -x) = pi - atan2(y, x)
// modulo 2 pi.) The follower's relative heading is
//
//   gamma = theta_l + phi - theta_f
//
// the angle of (P - p_l) in the follower's frame (Eq. (7) defines it).
//
// Paper typo: Eq. (5) writes x_f = x + d cos theta_f, y_f = y + d sin
// theta_f, i.e. the castor point d BEHIND the axle. Eq. (6) and everything
// derived from it (Eq. 7, 9, 42, 43) need the relation the other way round,
// x = x_f + d cos theta_f, y = y_f + d sin theta_f, which we use.

#include <cmath>
#include <optional>

#include "common/pose.hpp"

namespace piconet::formation {

/// The follower's reference point P (the paper's "front castor"), d [m] ahead
/// of the rear-axle midpoint along the heading. (Paper Eq. (5) writes the
/// relation the wrong way round; Eq. (6) uses this one.)
inline Point castor_point(const Pose& follower, double d) {
  return {follower.x + d * std::cos(follower.theta), follower.y + d * std::sin(follower.theta)};
}

/// Separation l [m] and bearing phi [rad] of the follower's castor point seen
/// from the leader's rear-axle midpoint, phi measured in the leader's frame
/// and wrapped to (-pi, pi] (Eq. 6).
struct SeparationBearing {
  double l = 0.0;
  double phi = 0.0;
};

/// Eq. (6). At l = 0 the bearing is undefined; atan2(0, 0) = 0 gives
/// phi = wrap(-theta_l), which no law divides by.
SeparationBearing separation_bearing(const Pose& leader, const Pose& follower, double d);
/// The same from the follower's castor point (castor_point(follower, d)),
/// for a caller that has it already: the same doubles.
SeparationBearing separation_bearing_to(const Pose& leader, Point castor);

/// gamma = wrap(theta_l + phi - theta_f) [rad], the relative heading of
/// Eq. (7) (SBC) and of Eq. (9) (SSC, gamma_i with robot i as the leader).
double relative_heading(const Pose& leader, const Pose& follower, double phi);

/// Where the castor point of a follower must be to hold (l_d, phi_d) behind
/// `leader`: p_l + l_d (cos(theta_l + phi_d), sin(theta_l + phi_d)).
inline Point desired_castor_point(const Pose& leader, double l_d, double phi_d) {
  const double a = leader.theta + phi_d;
  return {leader.x + l_d * std::cos(a), leader.y + l_d * std::sin(a)};
}

/// Relative state of an SSC follower with respect to robots 1 and 2,
/// Eq. (8)-(9): separations l_i [m], bearings phi_i [rad] (in robot i's frame,
/// wrapped) and relative headings gamma_i = wrap(theta_i + phi_i - theta_f).
struct SscRelative {
  double l_1 = 0.0;
  double phi_1 = 0.0;
  double l_2 = 0.0;
  double phi_2 = 0.0;
  double gamma_1 = 0.0;
  double gamma_2 = 0.0;
};

SscRelative ssc_relative(const Pose& robot_1, const Pose& robot_2, const Pose& follower, double d);

/// The formation point of an SSC follower: where its castor point P must be
/// for |P - p_1| = l_1d and |P - p_2| = l_2d, p_i the rear-axle midpoints of
/// robots 1 and 2.
///
/// - The circles meet in two points (one if tangent): the one whose bearing
///   from robot 1 (in robot 1's frame, as phi_1 of Eq. 6) is closer to
///   `phi_1d` if given, else the one closer to `current_castor`. Ties take
///   the point to the left of the line p_1 -> p_2.
/// - The circles do not meet: the point on the line through p_1 and p_2
///   that minimises (|P - p_1| - l_1d)^2 + (|P - p_2| - l_2d)^2, i.e. the
///   midpoint of the gap between the two circles along that line (disjoint
///   circles: between them; one inside the other: beyond the inner one). It
///   is continuous with the intersection at tangency.
/// - p_1 = p_2 (no line): p_1 + l_1d in the direction phi_1d (robot 1's
///   frame) if given, else towards `current_castor`, else along theta_1.
Point ssc_formation_point(const Pose& r1, const Pose& r2, double l_1d, double l_2d,
                          Point current_castor, std::optional<double> phi_1d);

/// Euclidean distance between two points [m].
inline double distance(Point a, Point b) { return std::hypot(a.x - b.x, a.y - b.y); }

}  // namespace piconet::formation
