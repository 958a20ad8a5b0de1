#pragma once
// A piconet without sockets for the leader's unit tests: FakeNetwork
// implements net::PeerNetwork and delivers frames through the io_context;
// FakeFollower speaks the protocol with the same FollowerModel as the
// follower process (and as simulate()), and can be told to misbehave.

#include <boost/asio/io_context.hpp>
#include <boost/asio/post.hpp>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "acl/bit_efficient.hpp"
#include "acl/codec.hpp"
#include "acl/ontology.hpp"
#include "acl/representation.hpp"
#include "common/link/lockstep_links.hpp"
#include "common/robot_model.hpp"
#include "common/unicycle.hpp"
#include "leader/leader_run.hpp"
#include "net/peer_network.hpp"

namespace piconet::leader::testing {

namespace ont = acl::ontology;

class FakeFollower;

class FakeNetwork final : public net::PeerNetwork {
 public:
  FakeNetwork(boost::asio::io_context& io, std::size_t limit) : io_(io), limit_(limit) {}
  void attach(LeaderRun& run) { run_ = &run; }

  // net::PeerNetwork
  net::JoinResult join(net::PeerId peer, const std::string& name) override {
    if (!open_.contains(peer)) return net::JoinResult::kUnknownPeer;
    if (names_.contains(peer)) return net::JoinResult::kAlreadyJoined;
    for (const auto& [id, n] : names_) {
      if (n == name) return net::JoinResult::kDuplicateName;
    }
    if (full()) return net::JoinResult::kFull;
    names_[peer] = name;
    return net::JoinResult::kJoined;
  }
  bool full() const override { return names_.size() >= limit_; }
  std::size_t limit() const override { return limit_; }
  std::size_t connected() const override { return open_.size(); }
  bool send(net::PeerId peer, std::string_view body) override;
  void send_and_close(net::PeerId peer, std::string_view body) override {
    if (!send(peer, body)) return;
    names_.erase(peer);
    closing_.insert(peer);
    boost::asio::post(io_, [this, peer] { end(peer, "closed after the last write"); });
  }
  void close(net::PeerId peer) override {
    open_.erase(peer);
    names_.erase(peer);
    closed_.insert(peer);
  }

  // The followers' side. `authenticated_as`: the robot named in the peer's
  // hello, as the hub reports it with a key (empty: no key).
  net::Peer connect(FakeFollower* follower, const std::string& authenticated_as = "") {
    const net::Peer peer{next_++, "", "fake://" + std::to_string(next_ - 1), authenticated_as};
    open_.insert(peer.id);
    if (!authenticated_as.empty()) authenticated_[peer.id] = authenticated_as;
    followers_[peer.id] = follower;
    boost::asio::post(io_, [this, peer] { run_->on_connect(peer); });
    return peer;
  }
  void deliver(net::PeerId peer, std::string body) {
    boost::asio::post(io_, [this, peer, body = std::move(body)]() mutable {
      if (open_.contains(peer) && !closing_.contains(peer))
        run_->on_frame(at(peer), std::move(body));
    });
  }
  /// The follower's side ends the connection.
  void hang_up(net::PeerId peer) {
    boost::asio::post(io_, [this, peer] { end(peer, "end of file"); });
  }
  bool is_open(net::PeerId peer) const { return open_.contains(peer); }
  bool was_closed(net::PeerId peer) const { return closed_.contains(peer); }

 private:
  net::Peer at(net::PeerId id) const {
    const auto it = names_.find(id);
    const auto as = authenticated_.find(id);
    return {id, it == names_.end() ? "" : it->second, "fake://" + std::to_string(id),
            as == authenticated_.end() ? "" : as->second};
  }
  void end(net::PeerId peer, const std::string& why) {
    if (!open_.contains(peer)) return;
    const net::Peer p = at(peer);
    open_.erase(peer);
    names_.erase(peer);
    closing_.erase(peer);
    run_->on_disconnect(p, net::SessionEnd{{}, why});
  }

  boost::asio::io_context& io_;
  std::size_t limit_;
  LeaderRun* run_ = nullptr;
  net::PeerId next_ = 1;
  std::set<net::PeerId> open_, closing_, closed_;
  std::map<net::PeerId, std::string> names_;
  std::map<net::PeerId, std::string> authenticated_;
  std::map<net::PeerId, FakeFollower*> followers_;
};

/// A follower that speaks the protocol in-process.
class FakeFollower {
 public:
  FakeFollower(FakeNetwork& network, std::string name)
      : network_(network), name_(std::move(name)) {}

  void join(const std::string& as = "") {
    peer_ = network_.connect(this, authenticated_as).id;
    const ont::Join join{as.empty() ? name_ : as, ont::kProtocolVersion, pose_at_join,
                         std::nullopt};
    if (offer) {  // acl/PROTOCOL.md section 12.1
      acl::Message m = ont::make_message(envelope(ont::join_reply_with(name_), ""), join);
      acl::add_offer(m, {*offer, acl::Representation::kString});
      network_.deliver(peer_, acl::encode_message(m));
      return;
    }
    send(join, ont::join_reply_with(name_), "");
  }
  /// Called by the network with each frame the leader sends it.
  void on_frame(const std::string& body) {
    const acl::Message m = acl::decode_any(body);
    bit_efficient.push_back(acl::is_bit_efficient(body));
    ont::Received r;
    try {
      r = ont::decode_message(m);
    } catch (const ont::OntologyError&) {
      // An answer to a frame that was no message has no conversation.
      r.content = ont::decode_content(*m.content);
    }
    received.push_back(r);
    if (const auto* a = std::get_if<ont::Assignment>(&r.content)) {
      if (offer) representation = acl::chosen(m);
      assignment = *a;
      model.emplace(a->follower, a->dt);
    } else if (const auto* step = std::get_if<ont::Step>(&r.content)) {
      on_step(r, *step);
    }
  }
  void hang_up() { network_.hang_up(peer_); }
  void send_raw(std::string body) { network_.deliver(peer_, std::move(body)); }
  net::PeerId peer() const { return peer_; }

  /// The pose its subscribe carries (a rejoin of a robot that knows it).
  std::optional<Pose> pose_at_join;
  /// Stops answering from this step on.
  std::optional<std::int64_t> silent_from;
  /// Hangs up instead of answering this step.
  std::optional<std::int64_t> hang_up_at;
  /// The representation it offers at join (none: it offers nothing).
  std::optional<acl::Representation> offer;
  /// What it sends in after its agree.
  acl::Representation representation = acl::Representation::kString;
  /// Of each frame received, whether it was bit-efficient.
  std::vector<bool> bit_efficient;
  /// Changes the reply (and its envelope) before it is sent.
  std::function<void(ont::StepReply&, ont::Envelope&)> tamper;
  /// Changes the reply's frame body (step k's) before it is sent.
  std::function<void(std::int64_t k, std::string& body)> rewrite;
  /// The robot its hello names, as the network authenticates it (empty:
  /// no key).
  std::string authenticated_as;

  std::vector<ont::Received> received;
  std::optional<ont::Assignment> assignment;
  std::optional<FollowerModel> model;
  std::vector<TraceRow> rows;  ///< this follower's own rows (position error left empty)

  template <typename C>
  std::vector<C> contents() const {
    std::vector<C> out;
    for (const auto& r : received) {
      if (const auto* c = std::get_if<C>(&r.content)) out.push_back(*c);
    }
    return out;
  }

 private:
  void on_step(const ont::Received& r, const ont::Step& step) {
    if (silent_from && step.k >= *silent_from) return;
    if (hang_up_at && step.k == *hang_up_at) {
      hang_up();
      return;
    }
    if (step.k != model->step()) model->restart(static_cast<long>(step.k), model->pose());
    if (step.link && step.link->action != StaleAction::kFresh &&
        step.link->action != StaleAction::kExtrapolate) {
      on_step_without_law(r, step);
      return;
    }
    std::vector<formation::RobotState> leaders;
    for (const auto& name : model->leaders()) {
      for (std::size_t n = 0; n < step.robots.size(); ++n) {
        const auto& robot = step.robots[n];
        if (robot.name != name) continue;
        formation::RobotState state{robot.pose, robot.twist};
        if (step.link && step.link->action == StaleAction::kExtrapolate) {
          state = link::extrapolated(
              state, step.t - static_cast<double>(step.link->held[n]) * assignment->dt);
        }
        leaders.push_back(state);
      }
    }
    const Pose pose = model->pose();
    const Twist input = model->compute(static_cast<long>(step.k), leaders);
    held_ = input;
    std::vector<Pose> poses;
    for (const auto& l : leaders) poses.push_back(l.pose);
    rows.push_back(model->row(poses));
    rows.back().position_error.reset();
    if (step.k < assignment->steps) model->advance();
    ont::StepReply reply;
    reply.k = step.k;
    reply.t = step.t;
    reply.robot = {name_, pose, input};
    if (model->commanded() != input) reply.commanded = model->commanded();
    reply.sent = 0.0;
    ont::Envelope e = envelope("", r.envelope.reply_with);
    if (tamper) tamper(reply, e);
    std::string body = representation == acl::Representation::kString
                           ? ont::encode(e, ont::Content{reply})
                           : acl::encode_as(ont::make_message(e, reply), representation);
    if (rewrite) rewrite(step.k, body);
    network_.deliver(peer_, std::move(body));
  }
  /// PROTOCOL.md section 11: hold, brake, waiting.
  void on_step_without_law(const ont::Received& r, const ont::Step& step) {
    const Pose pose = model->pose();
    const Twist input = step.link->action == StaleAction::kHold ? held_ : Twist{};
    held_ = input;
    TraceRow row;
    row.k = step.k;
    row.t = step.t;
    row.pose = pose;
    row.twist = input;
    if (assignment->follower.limits.any()) row.commanded = input;
    rows.push_back(row);
    if (step.k < assignment->steps) {
      model->restart(static_cast<long>(step.k + 1), integrate(pose, input, assignment->dt));
    }
    ont::StepReply reply;
    reply.k = step.k;
    reply.t = step.t;
    reply.robot = {name_, pose, input};
    network_.deliver(peer_, ont::encode(envelope("", r.envelope.reply_with), ont::Content{reply}));
  }
  ont::Envelope envelope(const std::string& reply_with, const std::string& in_reply_to) const {
    ont::Envelope e;
    e.sender.name = name_;
    e.receivers = {acl::AgentIdentifier{"leader", {}, {}, {}}};
    e.conversation_id = "formation-" + name_;
    e.reply_with = reply_with;
    e.in_reply_to = in_reply_to;
    return e;
  }
  void send(const ont::Content& content, const std::string& reply_with,
            const std::string& in_reply_to) {
    network_.deliver(peer_, ont::encode(envelope(reply_with, in_reply_to), content));
  }

  FakeNetwork& network_;
  std::string name_;
  net::PeerId peer_ = 0;
  Twist held_;  ///< the input of the last step
};

inline bool FakeNetwork::send(net::PeerId peer, std::string_view body) {
  if (!open_.contains(peer) || closing_.contains(peer)) return false;
  const auto it = followers_.find(peer);
  if (it != followers_.end()) {
    boost::asio::post(io_, [f = it->second, body = std::string(body)] { f->on_frame(body); });
  }
  return true;
}

}  // namespace piconet::leader::testing
