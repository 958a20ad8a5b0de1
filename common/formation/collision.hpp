#pragma once
// The collision condition of paper sections 2.1 and 2.2: l > 2d between a
// follower and each robot it follows, l the distance from the followed
// robot's rear-axle midpoint to the follower's castor point (l_lf of Eq. 6,
// l_1f and l_2f of Eq. 8) and d [m] the follower's castor offset.
//
// Which pairs are checked: the links of the formation graph (a follower and
// each robot it follows), because that is where the paper defines l; two
// robots with no link between them (e.g. two followers of one leader) are
// not checked unless the caller passes a link for them. The check is
// one-sided by construction (l is measured to the follower's castor point).
//
// A violation is l < 2d. The paper asks l > 2d but its own experiments put
// the desired formation exactly on l = 2d (Eq. 47 and 49: l_d = 2, d = 1), so
// touching (l = 2d) is not reported; note that a follower holding l_d = 2d
// with a small steady error can cross the limit by that error.

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "common/pose.hpp"

namespace piconet::formation {

/// One broken condition: robot_a is the robot followed, robot_b the
/// follower; l [m] their separation, limit = 2d [m], by = limit - l > 0 [m].
struct CollisionViolation {
  std::string robot_a;
  std::string robot_b;
  double l = 0.0;
  double limit = 0.0;
  double by = 0.0;
};

/// A violation if l < 2d [m], d the follower's castor offset.
std::optional<CollisionViolation> check_collision(const std::string& leader_name,
                                                  const Pose& leader,
                                                  const std::string& follower_name,
                                                  const Pose& follower, double d);
/// The same from the follower's castor point (castor_point(follower, d)).
std::optional<CollisionViolation> check_collision_at(const std::string& leader_name,
                                                     const Pose& leader,
                                                     const std::string& follower_name, Point castor,
                                                     double d);

/// A robot at one step: its name, pose and castor offset d [m] (used when it
/// is the follower of a link).
struct NamedRobot {
  std::string name;
  Pose pose;
  double d = 1.0;
};

/// A link of the formation graph, as indices into the robots.
struct FollowLink {
  std::size_t leader = 0;
  std::size_t follower = 0;
};

/// Every violation among `links` (in the order of the links). Indices must
/// be valid (asserted).
std::vector<CollisionViolation> check_collisions(std::span<const NamedRobot> robots,
                                                 std::span<const FollowLink> links);

}  // namespace piconet::formation
