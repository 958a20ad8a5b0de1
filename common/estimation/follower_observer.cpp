#include "common/estimation/follower_observer.hpp"

#include <cassert>

namespace piconet::estimation {

FollowerObserver::FollowerObserver(const SensingSpec& spec, const std::string& follower,
                                   std::size_t robots, double dt)
    : spec_(spec),
      sensor_(spec, follower, dt),
      dt_(dt),
      filters_(robots, UnicycleEkf(spec)),
      estimates_(robots) {}

void FollowerObserver::step(long k, const Pose& own, std::span<const Pose> truth) {
  assert(truth.size() == filters_.size());
  const bool measures = sensor_.measures_at(k);
  for (std::size_t n = 0; n < filters_.size(); ++n) {
    UnicycleEkf& f = filters_[n];
    if (k > 0 && f.initialized()) f.predict(dt_);
    if (measures) {
      const RangeBearing z = sensor_.measure(k, n, own, truth[n]);
      if (f.initialized()) {
        f.update(own, z);
      } else {
        f.initialize(own, z);
      }
    }
    estimates_[n] = f.estimate();
  }
}

void FollowerObserver::step(long k, const Pose& own, std::span<const formation::RobotState> truth) {
  poses_.clear();
  for (const auto& s : truth) poses_.push_back(s.pose);
  step(k, own, std::span<const Pose>(poses_));
}

bool FollowerObserver::uses_estimate(std::optional<StaleAction> link_action) const {
  switch (spec_.mode) {
    case SensingMode::kCommunicated:
      return false;
    case SensingMode::kObserved:
      return true;
    case SensingMode::kFused:
      return link_action && *link_action != StaleAction::kFresh;
  }
  return false;
}

}  // namespace piconet::estimation
