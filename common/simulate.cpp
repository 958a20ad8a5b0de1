#include "common/simulate.hpp"

#include <cstddef>
#include <map>

#include "common/formation/collision.hpp"
#include "common/robot_model.hpp"

namespace piconet {

std::vector<RobotTrace> SimulationResult::traces() const {
  std::vector<RobotTrace> out;
  for (const auto& r : robots) out.push_back({r.name, r.rows});
  return out;
}

SimulationResult simulate(const Scenario& scenario) {
  const long n = scenario.steps();
  const double dt = scenario.dt;

  LeaderModel leader(scenario.leader, dt);
  std::vector<FollowerModel> followers;
  for (const auto& f : scenario.followers) followers.emplace_back(f, dt);

  // Robot indices: 0 = leader, 1 + i = followers[i].
  const std::size_t count = 1 + followers.size();
  std::map<std::string, std::size_t> index;
  index[scenario.leader.name] = 0;
  for (std::size_t i = 0; i < followers.size(); ++i) index[followers[i].name()] = 1 + i;
  std::vector<std::vector<std::size_t>> inputs(followers.size());
  for (std::size_t i = 0; i < followers.size(); ++i) {
    for (const auto& name : followers[i].leaders()) inputs[i].push_back(index.at(name));
  }
  const std::vector<std::size_t> order = formation_order(scenario);

  SimulationResult result;
  result.robots.resize(count);
  result.robots[0] = {scenario.leader.name, controller_name(scenario.leader), {}};
  for (std::size_t i = 0; i < followers.size(); ++i) {
    result.robots[1 + i] = {followers[i].name(), controller_name(scenario.followers[i]), {}};
  }
  for (auto& r : result.robots) r.rows.reserve(static_cast<std::size_t>(n) + 1);

  std::vector<formation::RobotState> state(count);
  std::vector<Pose> ideal(count);
  std::vector<formation::RobotState> given;
  std::vector<Pose> given_ideal;
  CollisionLog collisions;
  for (long k = 0; k <= n; ++k) {
    leader.compute(k);
    state[0] = leader.state();
    ideal[0] = leader.desired_pose();
    result.robots[0].rows.push_back(leader.row());
    for (const std::size_t i : order) {
      given.clear();
      given_ideal.clear();
      for (const std::size_t j : inputs[i]) {
        given.push_back(state[j]);
        given_ideal.push_back(ideal[j]);
      }
      FollowerModel& f = followers[i];
      f.compute(k, given);
      state[1 + i] = f.state();
      ideal[1 + i] = f.ideal_pose(given_ideal);
      result.robots[1 + i].rows.push_back(f.row(given_ideal));
    }
    const double t = scenario.time(k);
    for (std::size_t i = 0; i < followers.size(); ++i) {
      for (const std::size_t j : inputs[i]) {
        const auto v =
            formation::check_collision(result.robots[j].name, state[j].pose, followers[i].name(),
                                       state[1 + i].pose, followers[i].d());
        if (v && v->by > kCollisionTolerance)
          collisions.add(k, t, v->robot_a, v->robot_b, v->l, v->limit);
      }
    }
    if (k < n) {
      leader.advance();
      for (auto& f : followers) f.advance();
    }
  }

  RunSummary& s = result.summary;
  s.collisions = collisions.records();
  s.scenario = scenario.name;
  s.dt = dt;
  s.duration = scenario.duration;
  s.steps = n;
  s.clock = "lockstep";  // one process: every robot steps together
  for (std::size_t i = 0; i < result.robots.size(); ++i) {
    const auto& r = result.robots[i];
    const InputLimits& limits = i == 0 ? scenario.leader.limits : scenario.followers[i - 1].limits;
    s.robots.push_back(summarize_robot(r.name, r.controller, r.rows, limits));
  }
  return result;
}

}  // namespace piconet
