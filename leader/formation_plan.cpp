#include "leader/formation_plan.hpp"

#include <algorithm>

namespace piconet::leader {

FormationPlan::FormationPlan(const Scenario& scenario) {
  const std::size_t n = scenario.followers.size();
  for (std::size_t i = 0; i < n; ++i) by_name_[scenario.followers[i].name] = i;
  leader_names.resize(n);
  leader_robots.resize(n);
  level.assign(n, 1);
  for (std::size_t i = 0; i < n; ++i) {
    leader_names[i] = leaders_of(scenario.followers[i]);
    for (const auto& name : leader_names[i]) {
      const auto j = follower(name);
      leader_robots[i].push_back(j ? 1 + *j : 0);
    }
  }
  order = formation_order(scenario);
  for (const std::size_t i : order) {
    for (const std::size_t robot : leader_robots[i]) {
      if (robot != 0) level[i] = std::max(level[i], level[robot - 1] + 1);
    }
    max_level = std::max(max_level, level[i]);
  }
  levels.resize(static_cast<std::size_t>(max_level) + 1);
  for (const std::size_t i : order) levels[static_cast<std::size_t>(level[i])].push_back(i);
}

std::optional<std::size_t> FormationPlan::follower(const std::string& name) const {
  const auto it = by_name_.find(name);
  if (it == by_name_.end()) return std::nullopt;
  return it->second;
}

}  // namespace piconet::leader
