#include "common/simulate.hpp"

#include <cstddef>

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
  Recorder recorder(scenario);
  const std::vector<std::size_t> order = formation_order(scenario);

  // state[0] = the leader's, state[1 + i] = followers[i]'s, at t_k.
  std::vector<formation::RobotState> state(1 + followers.size());
  std::vector<formation::RobotState> given;
  for (long k = 0; k <= n; ++k) {
    leader.compute(k);
    state[0] = leader.state();
    recorder.record_leader(leader);
    for (const std::size_t i : order) {
      given.clear();
      for (const std::size_t j : recorder.leaders_of(i)) given.push_back(state[j]);
      FollowerModel& f = followers[i];
      f.compute(k, given);
      state[1 + i] = f.state();
      recorder.record_follower(i, f, given);
    }
    if (k < n) {
      leader.advance();
      for (auto& f : followers) f.advance();
    }
  }

  SimulationResult result;
  result.summary = recorder.summary("lockstep");  // one process: every robot steps together
  result.robots = recorder.take_runs();
  return result;
}

}  // namespace piconet
