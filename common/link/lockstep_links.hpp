#pragma once
// One lockstep step under link models, the one sequence that simulate() and
// the leader process both run (DESIGN.md section 9), so that the distributed
// run and the oracle use the same states to the last bit.
//
// Step k (t_k = k dt), in this order (it fixes the models' draws):
//   advance_to(t_k); send_leader(k, t_k, leader's state);
//   for each follower i in formation_order():
//     advance_to(t_k); its LinkUse from the states it holds (decide());
//     its state <- act(i, use); send_follower(i, k, t_k, that state).
// decide(): "waiting" when some followed robot has sent nothing that arrived
// yet; else age = max over followed robots n of t_k - k_n dt (k_n the step
// of the newest state of n that arrived by t_k); "fresh" when age <=
// stale_after (the follower's, else the scenario's, else clock.stale_after),
// else the follower's stale_policy (else the scenario's).
//
// Nothing here depends on the values of the states: which step's state a
// follower holds (LinkUse::held) is a function of the scenario alone (the
// models' seeds and specs, the topology, the nominal message sizes). The
// leader process uses that: it runs step k's sequence with placeholder
// states at the start of the step, and sends each follower the true states
// of the steps its LinkUse names, which it has kept.

#include <cstddef>
#include <functional>
#include <optional>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/formation/sbc.hpp"
#include "common/link/link_schedule.hpp"
#include "common/scenario.hpp"

namespace piconet::link {

/// What follower i acts on at t_k.
struct LinkUse {
  StaleAction action = StaleAction::kWaiting;
  /// Per followed robot (its law's order), the step of the state it holds;
  /// -1: none received yet.
  std::vector<long> held;
  /// Age of the oldest of them [s]; none while waiting.
  std::optional<double> age;
  friend bool operator==(const LinkUse&, const LinkUse&) = default;
};

/// Whether some follower's link (its own, else the scenario's) is not ideal:
/// then a lockstep run goes through LockstepLinks.
bool has_link_model(const Scenario& scenario);

/// The state `s` (pose at t_k - held_for, input it holds) moved to t_k
/// along its held twist: the exact arc of common/unicycle.hpp over held_for.
formation::RobotState extrapolated(const formation::RobotState& s, double held_for);

class LockstepLinks {
 public:
  explicit LockstepLinks(const Scenario& scenario, MessageSizer sizer = nominal_message_size);

  /// Whether every link is ideal (then no one runs this).
  bool all_ideal() const { return schedule_.all_ideal(); }

  /// Follower i's state at t_k (pose, input over step k) given what it acts on.
  using Act = std::function<formation::RobotState(std::size_t i, const LinkUse& use)>;
  /// Runs step k's messages (the order above); act is called once per
  /// follower, in formation_order(). Steps in order from 0.
  void step(long k, const formation::RobotState& leader, const Act& act);
  /// Step k with the master gone (lost, common/leadership/): nothing is
  /// sent or delivered any more; each follower, in formation_order(), acts on
  /// what it holds (decide() as in step()).
  void starve(long k, const Act& act);
  /// Follower i's link exists from time t on (LinkSchedule::connect_from).
  void connect_from(std::size_t i, double t) { schedule_.connect_from(i, t); }

  /// Inside act(i, ...): the state follower i holds of its n-th followed
  /// robot (the one of step use.held[n]).
  const formation::RobotState& held_state(std::size_t i, std::size_t n) const {
    return schedule_.held(i, n).state;
  }
  /// The LinkUse of follower i at the last step().
  const LinkUse& use(std::size_t i) const { return uses_[i]; }

  /// summary.json's "links": per follower its model, stale policy, data age
  /// (mean and max over the steps it was not waiting), steps waiting and
  /// stale, and the link's messages, lost, resent and busy time.
  nlohmann::json summary() const;

 private:
  struct AgeStats {
    long rows = 0;
    double sum = 0.0;
    double max = 0.0;
    long stale = 0;
    long waiting = 0;
  };
  void decide(std::size_t i, double t);

  double dt_;
  std::vector<std::string> names_;
  std::vector<double> stale_after_;
  std::vector<StalePolicy> policy_;
  std::vector<std::size_t> order_;
  LinkSchedule schedule_;
  std::vector<LinkUse> uses_;
  std::vector<AgeStats> ages_;
};

}  // namespace piconet::link
