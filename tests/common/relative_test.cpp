// Relative coordinates of paper Eq. (6) and (8) and the formation points.
#include "common/formation/relative.hpp"
#include "property_test_support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <random>

namespace piconet::formation {
namespace {

using test::cases;

TEST(CastorPoint, IsDAheadAlongTheHeading) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> d_dist(0.1, 2.0);
  for (int i = 0; i < cases(200); ++i) {
    const Pose p = test::random_pose(rng, 10.0);
    const double d = d_dist(rng);
    const Point c = castor_point(p, d);
    EXPECT_NEAR(std::hypot(c.x - p.x, c.y - p.y), d, 1e-12);
    EXPECT_NEAR(wrap_angle(std::atan2(c.y - p.y, c.x - p.x) - p.theta), 0.0, 1e-9);
  }
}

// Eq. (6) exactly as printed: phi = pi - atan2(y_f + d sin th_f - y_l,
// x_l - x_f - d cos th_f) - theta_l, l = the printed square root.
TEST(SeparationBearing, MatchesEquation6AsPrinted) {
  std::mt19937_64 rng(2);
  for (int i = 0; i < cases(500); ++i) {
    const Pose leader = test::random_pose(rng, 10.0);
    const Pose follower = test::random_pose(rng, 10.0);
    const double d = 1.0;
    const double l_paper =
        std::sqrt(std::pow(leader.x - follower.x - d * std::cos(follower.theta), 2) +
                  std::pow(leader.y - follower.y - d * std::sin(follower.theta), 2));
    const double phi_paper = std::numbers::pi -
                             std::atan2(follower.y + d * std::sin(follower.theta) - leader.y,
                                        leader.x - follower.x - d * std::cos(follower.theta)) -
                             leader.theta;
    const SeparationBearing sb = separation_bearing(leader, follower, d);
    EXPECT_NEAR(sb.l, l_paper, 1e-9);
    EXPECT_NEAR(wrap_angle(sb.phi - phi_paper), 0.0, 1e-9);
    EXPECT_GT(sb.phi, -std::numbers::pi);
    EXPECT_LE(sb.phi, std::numbers::pi);
  }
}

TEST(SeparationBearing, DesiredCastorPointInvertsIt) {
  std::mt19937_64 rng(3);
  for (int i = 0; i < cases(500); ++i) {
    const Pose leader = test::random_pose(rng, 10.0);
    const Pose follower = test::random_pose(rng, 10.0);
    const SeparationBearing sb = separation_bearing(leader, follower, 0.7);
    const Point back = desired_castor_point(leader, sb.l, sb.phi);
    const Point c = castor_point(follower, 0.7);
    EXPECT_NEAR(back.x, c.x, 1e-9);
    EXPECT_NEAR(back.y, c.y, 1e-9);
  }
}

TEST(DesiredCastorPoint, BearingIsCountedFromTheLeadersHeading) {
  // Leader at (1, 2) heading +y: bearing pi/3 is 60 degrees to its left.
  const Pose leader{1.0, 2.0, std::numbers::pi / 2};
  const Point p = desired_castor_point(leader, 2.0, std::numbers::pi / 3);
  EXPECT_NEAR(p.x, 1.0 + 2.0 * std::cos(std::numbers::pi / 2 + std::numbers::pi / 3), 1e-12);
  EXPECT_NEAR(p.y, 2.0 + 2.0 * std::sin(std::numbers::pi / 2 + std::numbers::pi / 3), 1e-12);
  EXPECT_LT(p.x, 1.0);  // to the left of a robot heading +y is -x
}

// gamma is the direction of (P - p_l) in the follower's frame.
TEST(RelativeHeading, IsTheLeaderToCastorDirectionInTheFollowersFrame) {
  std::mt19937_64 rng(4);
  for (int i = 0; i < cases(300); ++i) {
    const Pose leader = test::random_pose(rng, 10.0);
    const Pose follower = test::random_pose(rng, 10.0);
    const SeparationBearing sb = separation_bearing(leader, follower, 1.0);
    const Point c = castor_point(follower, 1.0);
    const double direct = std::atan2(c.y - leader.y, c.x - leader.x) - follower.theta;
    const double gamma = relative_heading(leader, follower, sb.phi);
    EXPECT_NEAR(wrap_angle(gamma - direct), 0.0, 1e-9);
    EXPECT_GT(gamma, -std::numbers::pi);
    EXPECT_LE(gamma, std::numbers::pi);
  }
}

TEST(SscRelative, IsSeparationBearingToEachRobot) {
  std::mt19937_64 rng(5);
  for (int i = 0; i < cases(200); ++i) {
    const Pose r1 = test::random_pose(rng, 10.0);
    const Pose r2 = test::random_pose(rng, 10.0);
    const Pose f = test::random_pose(rng, 10.0);
    const SscRelative z = ssc_relative(r1, r2, f, 0.5);
    const SeparationBearing s1 = separation_bearing(r1, f, 0.5);
    const SeparationBearing s2 = separation_bearing(r2, f, 0.5);
    EXPECT_NEAR(z.l_1, s1.l, 1e-12);
    EXPECT_NEAR(z.phi_1, s1.phi, 1e-12);
    EXPECT_NEAR(z.l_2, s2.l, 1e-12);
    EXPECT_NEAR(z.phi_2, s2.phi, 1e-12);
    EXPECT_NEAR(wrap_angle(z.gamma_1 - (r1.theta + s1.phi - f.theta)), 0.0, 1e-12);
    EXPECT_NEAR(wrap_angle(z.gamma_2 - (r2.theta + s2.phi - f.theta)), 0.0, 1e-12);
  }
}

// Signed distance of q from the line through a and b (left positive).
double side_of(Point a, Point b, Point q) {
  return ((b.x - a.x) * (q.y - a.y) - (b.y - a.y) * (q.x - a.x)) / distance(a, b);
}

// A point P0 is built first and the separations are measured from it, so
// P0 is one of the two intersections; the helper must find P0 (and not its
// mirror image in the line p1 p2) from a bearing or a nearby castor point.
TEST(SscFormationPoint, FindsTheIntersectionOnTheRequestedSide) {
  std::mt19937_64 rng(6);
  std::uniform_real_distribution<double> noise(-0.05, 0.05);
  int checked = 0;
  for (int i = 0; i < cases(500); ++i) {
    const Pose r1 = test::random_pose(rng, 5.0);
    const Pose r2 = test::random_pose(rng, 5.0);
    const Point p1{r1.x, r1.y}, p2{r2.x, r2.y};
    const Pose q = test::random_pose(rng, 5.0);
    const Point p0{q.x, q.y};
    if (distance(p1, p2) < 0.5 || std::abs(side_of(p1, p2, p0)) < 0.5) continue;
    ++checked;
    const double l_1d = distance(p0, p1);
    const double l_2d = distance(p0, p2);
    const double phi_0 = std::atan2(p0.y - p1.y, p0.x - p1.x) - r1.theta;

    const Point by_bearing = ssc_formation_point(r1, r2, l_1d, l_2d, Point{}, phi_0 + noise(rng));
    EXPECT_NEAR(by_bearing.x, p0.x, 1e-7);
    EXPECT_NEAR(by_bearing.y, p0.y, 1e-7);

    const Point near{p0.x + noise(rng), p0.y + noise(rng)};
    const Point by_castor = ssc_formation_point(r1, r2, l_1d, l_2d, near, std::nullopt);
    EXPECT_NEAR(by_castor.x, p0.x, 1e-7);
    EXPECT_NEAR(by_castor.y, p0.y, 1e-7);
  }
  EXPECT_GT(checked, cases(500) / 4);
}

double gap_cost(Point p, Point p1, Point p2, double l_1d, double l_2d) {
  return std::pow(distance(p, p1) - l_1d, 2) + std::pow(distance(p, p2) - l_2d, 2);
}

// Circles that do not meet: the point lies on the line through the centres
// and minimises the squared residuals along it (equal-size residuals).
TEST(SscFormationPoint, WithoutIntersectionTakesTheMiddleOfTheGapOnTheLine) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> radius(0.5, 4.0);
  int apart = 0, nested = 0;
  for (int i = 0; i < cases(500); ++i) {
    const Pose r1 = test::random_pose(rng, 5.0);
    const Pose r2 = test::random_pose(rng, 5.0);
    const Point p1{r1.x, r1.y}, p2{r2.x, r2.y};
    const double D = distance(p1, p2);
    const double l_1d = radius(rng), l_2d = radius(rng);
    if (D < 0.1) continue;
    const bool meet = D <= l_1d + l_2d && D >= std::abs(l_1d - l_2d);
    if (meet) continue;
    (D > l_1d + l_2d ? apart : nested)++;
    const Point p = ssc_formation_point(r1, r2, l_1d, l_2d, Point{}, std::nullopt);
    EXPECT_NEAR(side_of(p1, p2, p), 0.0, 1e-9);
    const double r_1 = distance(p, p1) - l_1d;
    const double r_2 = distance(p, p2) - l_2d;
    EXPECT_NEAR(std::abs(r_1), std::abs(r_2), 1e-9);
    const double ux = (p2.x - p1.x) / D, uy = (p2.y - p1.y) / D;
    for (double step : {-1e-3, 1e-3}) {
      const Point moved{p.x + step * ux, p.y + step * uy};
      EXPECT_GE(gap_cost(moved, p1, p2, l_1d, l_2d), gap_cost(p, p1, p2, l_1d, l_2d));
    }
  }
  EXPECT_GT(apart, 10);
  EXPECT_GT(nested, 10);
}

TEST(SscFormationPoint, IsContinuousThroughTangency) {
  const Pose r1{0.0, 0.0, 0.3};
  const Pose r2{4.0, 0.0, -0.2};
  for (double eps : {1e-9, -1e-9}) {
    const Point outer = ssc_formation_point(r1, r2, 1.5, 2.5 + eps, Point{0, 1}, std::nullopt);
    EXPECT_NEAR(outer.x, 1.5, 1e-4);
    EXPECT_NEAR(outer.y, 0.0, 1e-4);
    const Point inner = ssc_formation_point(r1, r2, 5.0 + eps, 1.0, Point{0, 1}, std::nullopt);
    EXPECT_NEAR(inner.x, 5.0, 1e-4);
    EXPECT_NEAR(inner.y, 0.0, 1e-4);
  }
}

TEST(SscFormationPoint, CoincidentRobotsUseTheBearingOrTheCastorDirection) {
  const Pose r{1.0, 1.0, std::numbers::pi / 2};
  const Point by_bearing = ssc_formation_point(r, r, 2.0, 2.0, Point{}, std::numbers::pi / 2);
  EXPECT_NEAR(by_bearing.x, -1.0, 1e-12);  // heading +y, bearing +90 deg: -x
  EXPECT_NEAR(by_bearing.y, 1.0, 1e-12);
  const Point by_castor = ssc_formation_point(r, r, 2.0, 2.0, Point{1.0, -5.0}, std::nullopt);
  EXPECT_NEAR(by_castor.x, 1.0, 1e-12);
  EXPECT_NEAR(by_castor.y, -1.0, 1e-12);
}

// Eq. (49) read with phi_1f^d = 240 deg = 4 pi / 3: robot 2 placed where the
// follower at bearing 240 deg and distance 2 from robot 1 sees it at 120 deg
// (robots heading alike) is at (0, -2 sqrt 3); the formation point for
// l_1d = l_2d = 2 then has bearings 4 pi / 3 from robot 1 and 2 pi / 3 from
// robot 2, as Eq. (49) lists them.
TEST(SscFormationPoint, Equation49LayoutWith240Degrees) {
  const Pose r1{0.0, 0.0, 0.0};
  const Pose r2{0.0, -2.0 * std::sqrt(3.0), 0.0};
  const Point p = ssc_formation_point(r1, r2, 2.0, 2.0, Point{}, 4.0 * std::numbers::pi / 3.0);
  EXPECT_NEAR(p.x, -1.0, 1e-12);
  EXPECT_NEAR(p.y, -std::sqrt(3.0), 1e-12);
  EXPECT_NEAR(wrap_angle(std::atan2(p.y - r2.y, p.x - r2.x) - 2.0 * std::numbers::pi / 3.0), 0.0,
              1e-12);
}

}  // namespace
}  // namespace piconet::formation
