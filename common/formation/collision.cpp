#include "common/formation/collision.hpp"

#include <cassert>

#include "common/formation/relative.hpp"

namespace piconet::formation {

std::optional<CollisionViolation> check_collision(const std::string& leader_name,
                                                  const Pose& leader,
                                                  const std::string& follower_name,
                                                  const Pose& follower, double d) {
  return check_collision_at(leader_name, leader, follower_name, castor_point(follower, d), d);
}

std::optional<CollisionViolation> check_collision_at(const std::string& leader_name,
                                                     const Pose& leader,
                                                     const std::string& follower_name, Point castor,
                                                     double d) {
  const double l = distance(Point{leader.x, leader.y}, castor);
  const double limit = 2.0 * d;
  if (!(l < limit)) return std::nullopt;
  return CollisionViolation{leader_name, follower_name, l, limit, limit - l};
}

std::vector<CollisionViolation> check_collisions(std::span<const NamedRobot> robots,
                                                 std::span<const FollowLink> links) {
  std::vector<CollisionViolation> violations;
  for (const FollowLink& link : links) {
    assert(link.leader < robots.size() && link.follower < robots.size());
    const NamedRobot& a = robots[link.leader];
    const NamedRobot& b = robots[link.follower];
    if (auto v = check_collision(a.name, a.pose, b.name, b.pose, b.d)) {
      violations.push_back(std::move(*v));
    }
  }
  return violations;
}

}  // namespace piconet::formation
