#include "common/simulate.hpp"

#include <cstddef>

#include "common/estimation/sensing_step.hpp"
#include "common/leadership/leadership_run.hpp"
#include "common/robot_model.hpp"
#include "common/unicycle.hpp"

namespace piconet {

std::vector<RobotTrace> SimulationResult::traces() const {
  std::vector<RobotTrace> out;
  for (const auto& r : robots) out.push_back({r.name, r.rows});
  return out;
}

namespace {

SimulationResult simulate_links(const Scenario& scenario, link::LockstepLinks& links) {
  const long n = scenario.steps();
  const double dt = scenario.dt;
  LeaderModel leader(scenario.leader, dt);
  const std::size_t count = scenario.followers.size();
  std::vector<FollowerModel> followers;
  for (const auto& f : scenario.followers) followers.emplace_back(f, dt);
  Recorder recorder(scenario);
  auto observers = estimation::make_observers(scenario);

  std::vector<formation::RobotState> state(1 + count);
  std::vector<formation::RobotState> used;
  std::vector<formation::RobotState> truth;
  for (long k = 0; k <= n; ++k) {
    const double t = scenario.time(k);
    leader.compute(k);
    state[0] = leader.state();
    recorder.record_leader(leader);
    links.step(k, state[0], [&](std::size_t i, const link::LinkUse& use) {
      const auto& from = recorder.leaders_of(i);
      truth.clear();
      for (const std::size_t j : from) truth.push_back(state[j]);
      FollowerModel& f = followers[i];
      if (observers[i] && estimation::compute_sensing(k, f, *observers[i], truth, use.action)) {
        // Its law took its observer's estimates.
      } else {
        step_on_link(k, t, dt, f, links, i, use, truth, used);
      }
      recorder.record_follower(i, f, truth, LinkColumns{use.age, stale_action_name(use.action)});
      state[1 + i] = f.state();
      return state[1 + i];
    });
    if (k < n) {
      leader.advance();
      for (auto& f : followers) f.advance();
    }
  }

  SimulationResult result;
  result.summary = recorder.summary("lockstep");
  result.summary.extra["links"] = links.summary();
  result.robots = recorder.take_runs();
  return result;
}

}  // namespace

void step_on_link(long k, double t, double dt, FollowerModel& f, const link::LockstepLinks& links,
                  std::size_t i, const link::LinkUse& use,
                  const std::vector<formation::RobotState>& truth,
                  std::vector<formation::RobotState>& used) {
  if (use.action == StaleAction::kFresh || use.action == StaleAction::kExtrapolate) {
    used.clear();
    for (std::size_t m = 0; m < truth.size(); ++m) {
      const formation::RobotState& held = links.held_state(i, m);
      used.push_back(use.action == StaleAction::kFresh
                         ? held
                         : link::extrapolated(held, t - static_cast<double>(use.held[m]) * dt));
    }
    f.compute(k, used);
    f.observe(k, f.pose(), f.twist(), truth, f.commanded());
  } else {
    // The model still holds the input of its previous step (0, 0 at first).
    f.observe(k, f.pose(), use.action == StaleAction::kHold ? f.twist() : Twist{}, truth);
  }
}

SimulationResult simulate(const Scenario& scenario, const link::MessageSizer& sizer) {
  if (scenario.leadership) return leadership::simulate_leadership(scenario, sizer);
  link::LockstepLinks links(scenario, sizer);
  if (!links.all_ideal()) return simulate_links(scenario, links);
  const long n = scenario.steps();
  const double dt = scenario.dt;

  LeaderModel leader(scenario.leader, dt);
  std::vector<FollowerModel> followers;
  for (const auto& f : scenario.followers) followers.emplace_back(f, dt);
  Recorder recorder(scenario);
  auto observers = estimation::make_observers(scenario);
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
      if (!(observers[i] &&
            estimation::compute_sensing(k, f, *observers[i], given, std::nullopt))) {
        f.compute(k, given);
      }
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
