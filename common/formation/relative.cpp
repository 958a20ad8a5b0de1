#include "common/formation/relative.hpp"

#include <algorithm>
#include <cmath>

namespace piconet::formation {

SeparationBearing separation_bearing(const Pose& leader, const Pose& follower, double d) {
  return separation_bearing_to(leader, castor_point(follower, d));
}

SeparationBearing separation_bearing_to(const Pose& leader, Point p) {
  const double dx = p.x - leader.x;
  const double dy = p.y - leader.y;
  return {std::hypot(dx, dy), wrap_angle(std::atan2(dy, dx) - leader.theta)};
}

double relative_heading(const Pose& leader, const Pose& follower, double phi) {
  return wrap_angle(leader.theta + phi - follower.theta);
}

SscRelative ssc_relative(const Pose& robot_1, const Pose& robot_2, const Pose& follower, double d) {
  const SeparationBearing s1 = separation_bearing(robot_1, follower, d);
  const SeparationBearing s2 = separation_bearing(robot_2, follower, d);
  return {s1.l,
          s1.phi,
          s2.l,
          s2.phi,
          relative_heading(robot_1, follower, s1.phi),
          relative_heading(robot_2, follower, s2.phi)};
}

namespace {

// Bearing of q from robot r's rear-axle midpoint, in r's frame.
double bearing_from(const Pose& r, Point q) {
  return wrap_angle(std::atan2(q.y - r.y, q.x - r.x) - r.theta);
}

}  // namespace

Point ssc_formation_point(const Pose& r1, const Pose& r2, double l_1d, double l_2d,
                          Point current_castor, std::optional<double> phi_1d) {
  const Point p1{r1.x, r1.y};
  const Point p2{r2.x, r2.y};
  const double D = distance(p1, p2);
  if (!(D > 0.0)) {
    double dir = r1.theta;
    if (phi_1d) {
      dir = r1.theta + *phi_1d;
    } else if (distance(current_castor, p1) > 0.0) {
      dir = std::atan2(current_castor.y - p1.y, current_castor.x - p1.x);
    }
    return {p1.x + l_1d * std::cos(dir), p1.y + l_1d * std::sin(dir)};
  }
  // Unit vector u along p1 -> p2 and its left normal n.
  const double ux = (p2.x - p1.x) / D;
  const double uy = (p2.y - p1.y) / D;
  const double nx = -uy;
  const double ny = ux;
  auto along = [&](double s, double h) {
    return Point{p1.x + s * ux + h * nx, p1.y + s * uy + h * ny};
  };

  if (D > l_1d + l_2d) return along(0.5 * (l_1d + D - l_2d), 0.0);  // apart
  if (l_1d > D + l_2d) return along(0.5 * (l_1d + D + l_2d), 0.0);  // 2 inside 1
  if (l_2d > D + l_1d) return along(0.5 * (D - l_1d - l_2d), 0.0);  // 1 inside 2

  // The circles meet: s along u from p1 (radical line), h off the line.
  const double s = (D * D + l_1d * l_1d - l_2d * l_2d) / (2.0 * D);
  const double h = std::sqrt(std::max(0.0, l_1d * l_1d - s * s));
  const Point left = along(s, h);
  const Point right = along(s, -h);
  if (phi_1d) {
    const double e_left = std::abs(wrap_angle(bearing_from(r1, left) - *phi_1d));
    const double e_right = std::abs(wrap_angle(bearing_from(r1, right) - *phi_1d));
    return e_right < e_left ? right : left;
  }
  return distance(right, current_castor) < distance(left, current_castor) ? right : left;
}

}  // namespace piconet::formation
