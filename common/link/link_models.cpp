#include "common/link/link_models.hpp"

#include "common/link/seeded_uniform.hpp"

namespace piconet::link {

std::vector<LinkSpec> link_specs(const Scenario& scenario) {
  std::vector<LinkSpec> specs;
  for (const FollowerSpec& f : scenario.followers) specs.push_back(f.link.value_or(scenario.link));
  return specs;
}

LinkModels::LinkModels(std::vector<LinkSpec> specs)
    : specs_(std::move(specs)),
      faults_(specs_.size()),
      slave_(specs_.size()),
      stats_(specs_.size()) {
  std::vector<BluetoothLinkSpec> bt;
  std::vector<std::uint64_t> bt_seeds;
  for (std::size_t i = 0; i < specs_.size(); ++i) {
    const LinkSpec& spec = specs_[i];
    if (const auto* faults = std::get_if<FaultsLinkSpec>(&spec)) {
      faults_[i].emplace(*faults, link_seed(faults->seed, i));
      all_ideal_ = false;
    } else if (const auto* b = std::get_if<BluetoothLinkSpec>(&spec)) {
      slave_[i] = bt.size();
      bt.push_back(*b);
      bt_seeds.push_back(link_seed(b->seed, i));
      all_ideal_ = false;
    }
  }
  if (!bt.empty()) piconet_ = std::make_unique<BluetoothPiconet>(bt, bt_seeds);
}

bool LinkModels::offer(std::size_t i, Way way, double t, std::size_t frame_bytes,
                       std::uint64_t id) {
  LinkStats& s = stats_[i];
  ++s.messages;
  if (faults_[i]) {
    const auto out = faults_[i]->send(way, t, frame_bytes);
    s.busy_time += out.busy;
    if (!out.arrival) {
      ++s.lost;
      return false;
    }
    pending_.push({*out.arrival, id, offered_++});
  } else if (slave_[i]) {
    piconet_->send(*slave_[i], way, t, frame_bytes, id);
  } else {
    pending_.push({t, id, offered_++});
  }
  return true;
}

double LinkModels::next_time() const {
  const double pending =
      pending_.empty() ? std::numeric_limits<double>::infinity() : pending_.top().arrival;
  const double turn =
      piconet_ ? piconet_->next_event_time() : std::numeric_limits<double>::infinity();
  return std::min(pending, turn);
}

bool LinkModels::next_by(double t, std::vector<Arrival>& arrivals) {
  arrivals.clear();
  const double pending =
      pending_.empty() ? std::numeric_limits<double>::infinity() : pending_.top().arrival;
  const double turn =
      piconet_ ? piconet_->next_event_time() : std::numeric_limits<double>::infinity();
  if (pending > t && turn > t) return false;
  if (pending <= turn) {
    arrivals.push_back({pending_.top().id, pending});
    pending_.pop();
    return true;
  }
  for (const auto& a : piconet_->run_turn()) arrivals.push_back({a.id, a.time});
  return true;
}

LinkStats LinkModels::stats(std::size_t i) const {
  LinkStats s = stats_[i];
  if (slave_[i]) {
    const auto& p = piconet_->stats(*slave_[i]);
    s.resent = p.lost;
    s.busy_time = static_cast<double>(p.busy_slots) * kSlot;
  }
  return s;
}

}  // namespace piconet::link
