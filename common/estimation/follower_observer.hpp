#pragma once
// A sensing follower's sensor and observers (one UnicycleEkf per followed
// robot, in its law's order), stepped once per step by simulate() and the
// follower process alike, and the rule of which states its law takes.
//
// Step k, in this order (the same calls in both, so the same doubles):
//   for each followed robot n: if k > 0, predict its filter over dt; if the
//   sensor measures at k, measure its true pose at t_k from the follower's
//   own pose at t_k and update (the first measurement initialises it).
// The law then takes (uses_estimate()):
//   communicated: what the link gives (today's rule);
//   observed:     the estimates, whatever the link gives;
//   fused:        what the link gives when every state is fresh (no link
//                 model: always), else the estimates.
// An estimate exists from the first measurement on (step 0).

#include <optional>
#include <span>
#include <string>
#include <vector>

#include "common/estimation/range_bearing_sensor.hpp"
#include "common/estimation/sensing_spec.hpp"
#include "common/estimation/unicycle_ekf.hpp"
#include "common/formation/sbc.hpp"
#include "common/link/link_spec.hpp"

namespace piconet::estimation {

class FollowerObserver {
 public:
  /// `follower` names the noise stream; `robots` = number of followed robots.
  FollowerObserver(const SensingSpec& spec, const std::string& follower, std::size_t robots,
                   double dt);

  /// Step k (steps in order from 0): predicts, measures `truth` (the
  /// followed robots' true poses at t_k, law order) from `own`, updates.
  void step(long k, const Pose& own, std::span<const Pose> truth);
  /// The same with the followed robots' true states (their poses are measured).
  void step(long k, const Pose& own, std::span<const formation::RobotState> truth);

  SensingMode mode() const { return spec_.mode; }
  /// Whether the law takes the estimates at this step, given the link's
  /// action (nullopt: no link model).
  bool uses_estimate(std::optional<StaleAction> link_action) const;
  /// The estimates at t_k of the last step(), law order.
  const std::vector<formation::RobotState>& estimates() const { return estimates_; }
  const UnicycleEkf& filter(std::size_t n) const { return filters_[n]; }

 private:
  SensingSpec spec_;
  RangeBearingSensor sensor_;
  double dt_;
  std::vector<UnicycleEkf> filters_;
  std::vector<formation::RobotState> estimates_;
  std::vector<Pose> poses_;  ///< scratch
};

}  // namespace piconet::estimation
