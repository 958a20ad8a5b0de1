#pragma once
// The bookkeeping of a lockstep run under link models, shared by simulate()
// and (later) the distributed leader: given step k's messages in a fixed
// order, which state of each followed robot every follower holds at t_k.
//
// Messages (each robot state travels as its own message):
//   - the leader's state at t_k (pose and the input it holds over step k),
//     sent at t_k on the downlink of every follower that follows the leader:
//     a `step` message with 1 robot;
//   - follower i's state at t_k, sent at t_k on its uplink to the leader: a
//     `state` message; the leader relays each one it receives, when it
//     receives it, on the downlink of every follower that follows i (two
//     hops: follower -> leader, leader -> follower; a `step` with 1 robot).
// Use per step k, in this order (the order fixes the generators' draws):
//   advance_to(t_k); send_leader(k, t_k, leader state);
//   for each follower i in formation_order(): advance_to(t_k);
//     held(i, n) for its followed robots; its input; send_follower(i, ...).
// A follower keeps the newest state (largest k) of each robot it follows
// among those that arrived by t_k. Message sizes come from a MessageSizer,
// the frame's body bytes; the 4-byte stream framing is added here.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "common/formation/sbc.hpp"
#include "common/link/link_models.hpp"
#include "common/scenario.hpp"

namespace piconet::link {

enum class MessageKind { kStep, kState };
/// Body bytes of a message (no framing) of `kind` carrying `robots` robot states.
using MessageSizer = std::function<std::size_t(MessageKind kind, std::size_t robots)>;

/// The nominal sizes of acl/PROTOCOL.md section 4's examples: a step is
/// 281 + 139 n bytes (420 with one robot, 559 with two), a state 434 bytes.
/// They do not depend on the values carried or on any clock.
std::size_t nominal_message_size(MessageKind kind, std::size_t robots);

class LinkSchedule {
 public:
  explicit LinkSchedule(const Scenario& scenario, MessageSizer sizer = nominal_message_size);

  /// Whether every link is ideal (simulate() then takes today's path).
  bool all_ideal() const { return models_.all_ideal(); }

  /// Delivers every message that arrives by t, in time order (ties: the
  /// order they were offered; the piconet's turns last among equals).
  void advance_to(double t);
  void send_leader(long k, double t, const formation::RobotState& state);
  void send_follower(std::size_t i, long k, double t, const formation::RobotState& state);
  /// Follower i's link exists from time t on (a robot the master pages
  /// after it took over, common/leadership/): a message offered on it
  /// earlier, either way, is never sent. Default: from the start.
  void connect_from(std::size_t i, double t) { connected_from_[i] = t; }

  struct Held {
    long k = -1;  ///< the step it is of; -1: nothing received yet
    formation::RobotState state;
  };
  /// The newest state follower i holds of its n-th followed robot.
  const Held& held(std::size_t i, std::size_t n) const { return held_[i][n]; }
  /// Link statistics of follower i's link (busy time and resends from the
  /// piconet are added when asked).
  LinkStats stats(std::size_t i) const { return models_.stats(i); }
  const LinkSpec& spec(std::size_t i) const { return models_.spec(i); }

 private:
  struct Message {
    std::size_t link;  ///< follower index of the link
    Way way;
    std::size_t from;  ///< robot index of the state's robot
    long k;
    formation::RobotState state;
  };
  void offer(Message m, double t, std::size_t bytes);
  void deliver(std::uint64_t id);

  MessageSizer sizer_;
  LinkModels models_;  ///< the models and the order of arrivals (link_models.hpp)
  std::vector<std::vector<std::size_t>> leaders_;     ///< follower -> robot indices it follows
  std::vector<std::vector<std::size_t>> dependents_;  ///< robot -> followers that follow it
  std::vector<std::vector<Held>> held_;
  std::vector<double> connected_from_;  ///< per follower link [s]
  std::vector<Message> messages_;       ///< by id
  std::vector<LinkModels::Arrival> arrived_;
};

}  // namespace piconet::link
