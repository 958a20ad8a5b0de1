#include "common/link/link_schedule.hpp"

#include <limits>
#include <map>
#include <string>

namespace piconet::link {

std::size_t nominal_message_size(MessageKind kind, std::size_t robots) {
  // acl/PROTOCOL.md section 4: inform (step) with 2 robots 559 bytes, one
  // robot entry with its separating space 139 bytes; inform (state) 434.
  if (kind == MessageKind::kState) return 434;
  return 281 + 139 * robots;
}

LinkSchedule::LinkSchedule(const Scenario& scenario, MessageSizer sizer)
    : sizer_(std::move(sizer)), models_(link_specs(scenario)) {
  const std::size_t n = scenario.followers.size();
  std::map<std::string, std::size_t> index;
  index[scenario.leader.name] = 0;
  for (std::size_t i = 0; i < n; ++i) index[scenario.followers[i].name] = 1 + i;
  leaders_.resize(n);
  dependents_.resize(1 + n);
  held_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (const auto& name : leaders_of(scenario.followers[i])) {
      const std::size_t j = index.at(name);
      leaders_[i].push_back(j);
      dependents_[j].push_back(i);
    }
    held_[i].resize(leaders_[i].size());
  }
  connected_from_.assign(scenario.followers.size(), -std::numeric_limits<double>::infinity());
}

void LinkSchedule::offer(Message m, double t, std::size_t bytes) {
  if (t < connected_from_[m.link]) return;  // the link does not exist yet
  const auto id = static_cast<std::uint64_t>(messages_.size());
  messages_.push_back(m);
  models_.offer(m.link, m.way, t, bytes + kFrameHeader, id);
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
  while (models_.next_by(t, arrived_)) {
    for (const auto& [id, at] : arrived_) {  // a relay's offer() leaves arrived_ alone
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

}  // namespace piconet::link
