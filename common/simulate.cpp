#include "common/simulate.hpp"

#include <cstddef>

#include "common/robot_model.hpp"
#include "common/unicycle.hpp"

namespace piconet {

std::vector<RobotTrace> SimulationResult::traces() const {
  std::vector<RobotTrace> out;
  for (const auto& r : robots) out.push_back({r.name, r.rows});
  return out;
}

namespace {

struct AgeStats {
  long rows = 0;
  double sum = 0.0;
  double max = 0.0;
  long stale = 0;
  long waiting = 0;
};

SimulationResult simulate_links(const Scenario& scenario, link::LinkSchedule& links) {
  const long n = scenario.steps();
  const double dt = scenario.dt;
  LeaderModel leader(scenario.leader, dt);
  const std::size_t count = scenario.followers.size();
  std::vector<FollowerModel> followers;
  for (const auto& f : scenario.followers) followers.emplace_back(f, dt);
  Recorder recorder(scenario);
  const std::vector<std::size_t> order = formation_order(scenario);
  std::vector<AgeStats> ages(count);

  std::vector<formation::RobotState> state(1 + count);
  std::vector<formation::RobotState> used;
  std::vector<formation::RobotState> truth;
  for (long k = 0; k <= n; ++k) {
    const double t = scenario.time(k);
    links.advance_to(t);
    leader.compute(k);
    state[0] = leader.state();
    recorder.record_leader(leader);
    links.send_leader(k, t, state[0]);
    for (const std::size_t i : order) {
      links.advance_to(t);
      const FollowerSpec& spec = scenario.followers[i];
      const double stale_after =
          spec.stale_after.value_or(scenario.stale_after.value_or(scenario.clock.stale_after));
      const StalePolicy policy = spec.stale_policy.value_or(scenario.stale_policy);
      const auto& from = recorder.leaders_of(i);
      used.clear();
      truth.clear();
      bool waiting = false;
      double age = 0.0;
      for (std::size_t m = 0; m < from.size(); ++m) {
        truth.push_back(state[from[m]]);
        const auto& held = links.held(i, m);
        if (held.k < 0) {
          waiting = true;
          continue;
        }
        age = std::max(age, t - scenario.time(held.k));
        used.push_back(held.state);
      }
      FollowerModel& f = followers[i];
      std::string action;
      Twist twist;
      if (waiting) {
        action = "waiting";
      } else if (age <= stale_after) {
        action = "fresh";
      } else {
        action = stale_policy_name(policy);
      }
      if (action == "fresh" || action == "extrapolate") {
        if (action == "extrapolate") {
          for (std::size_t m = 0; m < used.size(); ++m) {
            const double held_for = t - scenario.time(links.held(i, m).k);
            used[m].pose = integrate(used[m].pose, used[m].twist, held_for);
          }
        }
        f.compute(k, used);
        f.observe(k, f.pose(), f.twist(), truth, f.commanded());
      } else {
        // The model still holds the input of its previous step (0, 0 at first).
        twist = action == "hold" ? f.twist() : Twist{};
        f.observe(k, f.pose(), twist, truth);
      }
      recorder.record_follower(
          i, f, truth, LinkColumns{waiting ? std::nullopt : std::optional<double>(age), action});
      AgeStats& a = ages[i];
      if (waiting) {
        ++a.waiting;
      } else {
        ++a.rows;
        a.sum += age;
        a.max = std::max(a.max, age);
        if (action != "fresh") ++a.stale;
      }
      state[1 + i] = f.state();
      links.send_follower(i, k, t, state[1 + i]);
    }
    if (k < n) {
      leader.advance();
      for (auto& f : followers) f.advance();
    }
  }

  SimulationResult result;
  result.summary = recorder.summary("lockstep");
  nlohmann::json per_link = nlohmann::json::object();
  for (std::size_t i = 0; i < count; ++i) {
    const link::LinkStats s = links.stats(i);
    const AgeStats& a = ages[i];
    const FollowerSpec& spec = scenario.followers[i];
    per_link[spec.name] = {
        {"model", link_model_name(links.spec(i))},
        {"stale_policy", stale_policy_name(spec.stale_policy.value_or(scenario.stale_policy))},
        {"data_age",
         {{"mean", a.rows > 0 ? a.sum / static_cast<double>(a.rows) : 0.0}, {"max", a.max}}},
        {"steps_waiting", a.waiting},
        {"steps_stale", a.stale},
        {"messages", s.messages},
        {"lost", s.lost},
        {"resent", s.resent},
        {"busy_time", s.busy_time}};
  }
  result.summary.extra["links"] = per_link;
  result.robots = recorder.take_runs();
  return result;
}

}  // namespace

SimulationResult simulate(const Scenario& scenario, const link::MessageSizer& sizer) {
  link::LinkSchedule links(scenario, sizer);
  if (!links.all_ideal()) return simulate_links(scenario, links);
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
