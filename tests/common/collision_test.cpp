// The collision condition l > 2d of paper sections 2.1-2.2.
#include "common/formation/collision.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

namespace piconet::formation {
namespace {

// A follower heading theta_f whose castor point (d ahead) is at (cx, cy).
Pose with_castor(double cx, double cy, double theta_f, double d) {
  return {cx - d * std::cos(theta_f), cy - d * std::sin(theta_f), theta_f};
}

TEST(CheckCollision, ReportsSeparationLimitAndMargin) {
  const Pose leader{1.0, -2.0, 0.4};
  // Castor point 1.5 m from the leader's axle midpoint, d = 1: 0.5 m inside.
  const Pose follower =
      with_castor(1.0 + 1.5 * std::cos(2.0), -2.0 + 1.5 * std::sin(2.0), -1.0, 1.0);
  const auto v = check_collision("leader", leader, "f1", follower, 1.0);
  ASSERT_TRUE(v.has_value());
  EXPECT_EQ(v->robot_a, "leader");
  EXPECT_EQ(v->robot_b, "f1");
  EXPECT_NEAR(v->l, 1.5, 1e-12);
  EXPECT_NEAR(v->limit, 2.0, 1e-15);
  EXPECT_NEAR(v->by, 0.5, 1e-12);
}

// l is measured to the castor point, not to the follower's axle midpoint:
// an axle 2.5 m away whose castor point comes within 1.5 m violates it.
TEST(CheckCollision, MeasuresToTheCastorPoint) {
  const Pose leader{0.0, 0.0, 0.0};
  const Pose follower{2.5, 0.0, std::numbers::pi};  // castor at (1.5, 0)
  const auto v = check_collision("a", leader, "b", follower, 1.0);
  ASSERT_TRUE(v.has_value());
  EXPECT_NEAR(v->l, 1.5, 1e-12);
  EXPECT_FALSE(check_collision("a", leader, "b", Pose{2.5, 0.0, 0.0}, 1.0).has_value());
}

// Touching (l = 2d, the paper's own desired formation with l_d = 2, d = 1)
// is not a violation; just inside is.
TEST(CheckCollision, TouchingIsNotAViolation) {
  const Pose leader{0.0, 0.0, 0.0};
  EXPECT_FALSE(check_collision("a", leader, "b", Pose{1.0, 0.0, 0.0}, 1.0).has_value());
  const auto inside = check_collision("a", leader, "b", Pose{1.0 - 1e-9, 0.0, 0.0}, 1.0);
  ASSERT_TRUE(inside.has_value());
  EXPECT_NEAR(inside->by, 1e-9, 1e-15);
  EXPECT_FALSE(check_collision("a", leader, "b", Pose{3.0, 0.0, 0.0}, 1.0).has_value());
}

// The follower's own d sets the limit.
TEST(CheckCollision, UsesTheFollowersCastorOffset) {
  const Pose leader{0.0, 0.0, 0.0};
  const Pose follower = with_castor(0.0, 1.2, 0.3, 0.5);                       // l = 1.2
  EXPECT_FALSE(check_collision("a", leader, "b", follower, 0.5).has_value());  // 2d = 1
  const Pose bigger = with_castor(0.0, 1.2, 0.3, 0.7);                         // 2d = 1.4
  const auto v = check_collision("a", leader, "b", bigger, 0.7);
  ASSERT_TRUE(v.has_value());
  EXPECT_NEAR(v->by, 0.2, 1e-12);
}

TEST(CheckCollisions, ChecksEveryLinkInOrderAndOnlyLinks) {
  // leader L; f1 follows L (too close); f2 follows L and f1 (SSC), close to
  // f1 only; f3 sits on top of f2 but no link joins them.
  std::vector<NamedRobot> robots{
      {"L", {0.0, 0.0, 0.0}, 1.0},
      {"f1", with_castor(-1.0, 0.0, 0.0, 1.0), 1.0},   // l(L, f1) = 1
      {"f2", with_castor(-1.0, -1.5, 0.0, 1.0), 1.0},  // l(L) = l(f1) = 1.80
      {"f3", with_castor(-1.0, -1.5, 0.0, 1.0), 1.0},
  };
  // f1's axle is at (-2, 0): l(f1 -> f2 castor) = hypot(1, 1.5).
  const std::vector<FollowLink> links{{0, 1}, {0, 2}, {1, 2}, {0, 3}};
  const std::vector<CollisionViolation> v = check_collisions(robots, links);
  ASSERT_EQ(v.size(), 4u);
  EXPECT_EQ(v[0].robot_a, "L");
  EXPECT_EQ(v[0].robot_b, "f1");
  EXPECT_NEAR(v[0].l, 1.0, 1e-12);
  EXPECT_EQ(v[1].robot_b, "f2");
  EXPECT_NEAR(v[1].l, std::hypot(1.0, 1.5), 1e-12);
  EXPECT_EQ(v[2].robot_a, "f1");
  EXPECT_EQ(v[2].robot_b, "f2");
  EXPECT_NEAR(v[2].l, std::hypot(1.0, 1.5), 1e-12);
  EXPECT_EQ(v[3].robot_b, "f3");
  for (const auto& c : v) EXPECT_NEAR(c.by, c.limit - c.l, 1e-15);
  EXPECT_TRUE(check_collisions(robots, std::vector<FollowLink>{}).empty());
}

}  // namespace
}  // namespace piconet::formation
