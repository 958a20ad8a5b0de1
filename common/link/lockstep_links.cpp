#include "common/link/lockstep_links.hpp"

#include <algorithm>
#include <utility>

#include "common/unicycle.hpp"

namespace piconet::link {

bool has_link_model(const Scenario& scenario) {
  // As LinkSchedule::all_ideal(): a follower's own link, else the scenario's.
  return std::any_of(scenario.followers.begin(), scenario.followers.end(),
                     [&](const FollowerSpec& f) {
                       return !std::holds_alternative<IdealLink>(f.link.value_or(scenario.link));
                     });
}

formation::RobotState extrapolated(const formation::RobotState& s, double held_for) {
  return {integrate(s.pose, s.twist, held_for), s.twist};
}

LockstepLinks::LockstepLinks(const Scenario& scenario, MessageSizer sizer)
    : dt_(scenario.dt),
      order_(formation_order(scenario)),
      schedule_(scenario, std::move(sizer)),
      uses_(scenario.followers.size()),
      ages_(scenario.followers.size()) {
  for (const FollowerSpec& f : scenario.followers) {
    names_.push_back(f.name);
    stale_after_.push_back(
        f.stale_after.value_or(scenario.stale_after.value_or(scenario.clock.stale_after)));
    policy_.push_back(f.stale_policy.value_or(scenario.stale_policy));
  }
  for (std::size_t i = 0; i < uses_.size(); ++i) {
    uses_[i].held.assign(leaders_of(scenario.followers[i]).size(), -1);
  }
}

void LockstepLinks::decide(std::size_t i, double t) {
  LinkUse& use = uses_[i];
  bool waiting = false;
  double age = 0.0;
  for (std::size_t n = 0; n < use.held.size(); ++n) {
    const long k = schedule_.held(i, n).k;
    use.held[n] = k;
    if (k < 0) {
      waiting = true;
      continue;
    }
    age = std::max(age, t - static_cast<double>(k) * dt_);
  }
  AgeStats& a = ages_[i];
  if (waiting) {
    use.action = StaleAction::kWaiting;
    use.age.reset();
    ++a.waiting;
    return;
  }
  use.age = age;
  use.action = age <= stale_after_[i] ? StaleAction::kFresh : stale_action_of(policy_[i]);
  ++a.rows;
  a.sum += age;
  a.max = std::max(a.max, age);
  if (use.action != StaleAction::kFresh) ++a.stale;
}

void LockstepLinks::step(long k, const formation::RobotState& leader, const Act& act) {
  const double t = static_cast<double>(k) * dt_;
  schedule_.advance_to(t);
  schedule_.send_leader(k, t, leader);
  for (const std::size_t i : order_) {
    schedule_.advance_to(t);
    decide(i, t);
    schedule_.send_follower(i, k, t, act(i, uses_[i]));
  }
}

void LockstepLinks::starve(long k, const Act& act) {
  const double t = static_cast<double>(k) * dt_;
  for (const std::size_t i : order_) {
    decide(i, t);
    act(i, uses_[i]);
  }
}

nlohmann::json LockstepLinks::summary() const {
  nlohmann::json per_link = nlohmann::json::object();
  for (std::size_t i = 0; i < names_.size(); ++i) {
    const LinkStats s = schedule_.stats(i);
    const AgeStats& a = ages_[i];
    per_link[names_[i]] = {
        {"model", link_model_name(schedule_.spec(i))},
        {"stale_policy", stale_policy_name(policy_[i])},
        {"data_age",
         {{"mean", a.rows > 0 ? a.sum / static_cast<double>(a.rows) : 0.0}, {"max", a.max}}},
        {"steps_waiting", a.waiting},
        {"steps_stale", a.stale},
        {"messages", s.messages},
        {"lost", s.lost},
        {"resent", s.resent},
        {"busy_time", s.busy_time}};
  }
  return per_link;
}

}  // namespace piconet::link
