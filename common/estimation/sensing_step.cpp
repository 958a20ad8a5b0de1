#include "common/estimation/sensing_step.hpp"

namespace piconet::estimation {

bool compute_sensing(long k, FollowerModel& f, FollowerObserver& observer,
                     std::span<const formation::RobotState> truth,
                     std::optional<StaleAction> link_action) {
  observer.step(k, f.pose(), truth);
  if (!observer.uses_estimate(link_action)) return false;
  f.compute(k, observer.estimates());
  f.observe(k, f.pose(), f.twist(), truth, f.commanded());
  return true;
}

std::vector<std::optional<FollowerObserver>> make_observers(const Scenario& scenario) {
  std::vector<std::optional<FollowerObserver>> out(scenario.followers.size());
  for (std::size_t i = 0; i < scenario.followers.size(); ++i) {
    const FollowerSpec& f = scenario.followers[i];
    if (senses(f)) out[i].emplace(*f.sensing, f.name, leaders_of(f).size(), scenario.dt);
  }
  return out;
}

}  // namespace piconet::estimation
