#pragma once
// The formation as the leader process sees it: who follows whom (robot
// indices: 0 = the leader, 1 + i = scenario.followers[i]), the evaluation
// order of simulate() (formation_order) and the levels of the lockstep
// exchange (a follower's level is 1 + the deepest level it follows; the
// leader is level 0), so one exchange per level carries each step.

#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "common/scenario.hpp"

namespace piconet::leader {

struct FormationPlan {
  explicit FormationPlan(const Scenario& scenario);

  /// followers[i]: names of the robots it follows, in its law's order.
  std::vector<std::vector<std::string>> leader_names;
  /// followers[i]: the same robots as indices (0 = leader, 1 + j = follower j).
  std::vector<std::vector<std::size_t>> leader_robots;
  std::vector<int> level;                        ///< followers[i]'s level (>= 1)
  std::vector<std::size_t> order;                ///< formation_order(scenario)
  std::vector<std::vector<std::size_t>> levels;  ///< levels[n]: followers of level n, in order
  int max_level = 0;                             ///< 0 without followers

  /// Index into scenario.followers of a follower's name.
  std::optional<std::size_t> follower(const std::string& name) const;

 private:
  std::map<std::string, std::size_t> by_name_;
};

}  // namespace piconet::leader
