#pragma once
// A sensing follower's step k in simulate() (and so in the leader's oracle of
// it): the observer steps on the true states; when the law takes the
// estimates, the model computes from them and its row describes the step
// against the true states, as the leader process records it from the
// follower's reply (FollowerModel::observe with the followed robots' states at t_k).

#include <optional>
#include <span>

#include "common/estimation/follower_observer.hpp"
#include "common/robot_model.hpp"

namespace piconet::estimation {

/// Steps `observer` at k on `truth` (the followed robots' true states at t_k,
/// law order) from f's pose at t_k. If the law takes the estimates at this
/// step (FollowerObserver::uses_estimate(link_action)), computes f's step k
/// from them, makes its row that of `truth` and returns true; else returns
/// false, and the caller computes f's step as without sensing.
bool compute_sensing(long k, FollowerModel& f, FollowerObserver& observer,
                     std::span<const formation::RobotState> truth,
                     std::optional<StaleAction> link_action);

/// One observer per follower that senses (senses(spec)), none for the others.
std::vector<std::optional<FollowerObserver>> make_observers(const Scenario& scenario);

}  // namespace piconet::estimation
