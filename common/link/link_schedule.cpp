#include "common/link/link_schedule.hpp"

#include <map>
#include <string>

#include "common/link/seeded_uniform.hpp"

namespace piconet::link {

std::size_t nominal_message_size(MessageKind kind, std::size_t robots) {
  // acl/PROTOCOL.md section 4: inform (step) with 2 robots 559 bytes, one
  // robot entry with its separating space 139 bytes; inform (state) 434.
  if (kind == MessageKind::kState) return 434;
  return 281 + 139 * robots;
}

LinkSchedule::LinkSchedule(const Scenario& scenario, MessageSizer sizer)
    : sizer_(std::move(sizer)) {
  const std::size_t n = scenario.followers.size();
  std::map<std::string, std::size_t> index;
  index[scenario.leader.name] = 0;
  for (std::size_t i = 0; i < n; ++i) index[scenario.followers[i].name] = 1 + i;
  faults_.resize(n);
  slave_.resize(n);
  leaders_.resize(n);
  dependents_.resize(1 + n);
  held_.resize(n);
  stats_.resize(n);
  std::vector<BluetoothLinkSpec> bt;
  std::vector<std::uint64_t> bt_seeds;
  for (std::size_t i = 0; i < n; ++i) {
    const FollowerSpec& f = scenario.followers[i];
    specs_.push_back(f.link.value_or(scenario.link));
    const LinkSpec& spec = specs_.back();
    if (const auto* faults = std::get_if<FaultsLinkSpec>(&spec)) {
      faults_[i].emplace(*faults, link_seed(faults->seed, i));
      all_ideal_ = false;
    } else if (const auto* b = std::get_if<BluetoothLinkSpec>(&spec)) {
      slave_[i] = bt.size();
      bt.push_back(*b);
      bt_seeds.push_back(link_seed(b->seed, i));
      all_ideal_ = false;
    }
    for (const auto& name : leaders_of(f)) {
      const std::size_t j = index.at(name);
      leaders_[i].push_back(j);
      dependents_[j].push_back(i);
    }
    held_[i].resize(leaders_[i].size());
  }
  if (!bt.empty()) piconet_ = std::make_unique<BluetoothPiconet>(bt, bt_seeds);
}

void LinkSchedule::offer(Message m, double t, std::size_t bytes) {
  const std::size_t link = m.link;
  const Way way = m.way;
  const auto id = static_cast<std::uint64_t>(messages_.size());
  messages_.push_back(m);
  LinkStats& s = stats_[link];
  ++s.messages;
  const std::size_t frame = bytes + kFrameHeader;
  if (faults_[link]) {
    const auto out = faults_[link]->send(way, t, frame);
    s.busy_time += out.busy;
    if (!out.arrival) {
      ++s.lost;
      return;
    }
    pending_.push({*out.arrival, id});
  } else if (slave_[link]) {
    piconet_->send(*slave_[link], way, t, frame, id);
  } else {
    pending_.push({t, id});
  }
}

void LinkSchedule::deliver(std::uint64_t id) {
  const Message& m = messages_[id];
  if (m.way == Way::kDown) {
    const auto& from = leaders_[m.link];
    for (std::size_t n = 0; n < from.size(); ++n) {
      if (from[n] == m.from && m.k > held_[m.link][n].k) held_[m.link][n] = {m.k, m.state};
    }
  }
}

void LinkSchedule::advance_to(double t) {
  for (;;) {
    const double next_pending = pending_.empty() ? t + 1.0 : pending_.top().arrival;
    const double next_turn = piconet_ ? piconet_->next_event_time() : t + 1.0;
    if (next_pending > t && next_turn > t) return;
    std::vector<std::pair<std::uint64_t, double>>& arrived = arrived_;
    arrived.clear();
    if (next_pending <= next_turn) {
      arrived.emplace_back(pending_.top().id, next_pending);
      pending_.pop();
    } else {
      for (const auto& a : piconet_->run_turn()) arrived.emplace_back(a.id, a.time);
    }
    for (const auto& [id, at] : arrived) {
      deliver(id);
      const Message m = messages_[id];
      if (m.way == Way::kUp) {  // the leader relays it
        for (const std::size_t g : dependents_[m.from]) {
          offer({g, Way::kDown, m.from, m.k, m.state}, at, sizer_(MessageKind::kStep, 1));
        }
      }
    }
  }
}

void LinkSchedule::send_leader(long k, double t, const formation::RobotState& state) {
  for (const std::size_t g : dependents_[0]) {
    offer({g, Way::kDown, 0, k, state}, t, sizer_(MessageKind::kStep, 1));
  }
}

void LinkSchedule::send_follower(std::size_t i, long k, double t,
                                 const formation::RobotState& state) {
  offer({i, Way::kUp, 1 + i, k, state}, t, sizer_(MessageKind::kState, 1));
}

LinkStats LinkSchedule::stats(std::size_t i) const {
  LinkStats s = stats_[i];
  if (slave_[i]) {
    const auto& p = piconet_->stats(*slave_[i]);
    s.resent = p.lost;
    s.busy_time = static_cast<double>(p.busy_slots) * kSlot;
  }
  return s;
}

}  // namespace piconet::link
