#include "leader/roster.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <utility>

#include "acl/bit_efficient.hpp"
#include "acl/bounds.hpp"
#include "acl/codec.hpp"
#include "common/trace.hpp"
#include "net/timestamp.hpp"

namespace piconet::leader {

namespace ont = acl::ontology;

Roster::Roster(const boost::asio::any_io_executor& executor, const Scenario& scenario,
               const FormationPlan& plan, net::PeerNetwork& network, RosterOptions options,
               Events events)
    : executor_(executor),
      scenario_(scenario),
      plan_(plan),
      network_(network),
      options_(options),
      events_(std::move(events)),
      members_(scenario.followers.size()) {
  self_.name = scenario.leader.name;
}

void Roster::on_connect(const net::Peer& peer) {
  if (closed_) return;
  spdlog::debug("leader: connection from {} (peer {})", peer.address, peer.id);
  auto timer = std::make_unique<boost::asio::steady_timer>(executor_);
  timer->expires_after(net::steady_duration(options_.handshake_timeout));
  timer->async_wait([this, peer](const boost::system::error_code& ec) {
    if (ec || closed_) return;
    if (handshakes_.erase(peer.id) == 0) return;
    if (!by_peer_.contains(peer.id)) {
      stranger(fmt::format("leader: {} has not joined within {} s; closing it", peer.address,
                           options_.handshake_timeout));
      network_.close(peer.id);
    }
  });
  handshakes_[peer.id] = std::move(timer);
}

void Roster::on_frame(const net::Peer& peer, std::string body) {
  if (closed_) return;
  const std::optional<std::size_t> member = member_of(peer);
  // A joined follower's frame costs its reply budget before it is read.
  if (member && !charge(*member, peer, body.size())) return;
  // The hot path: a joined follower's state in the canonical form. The
  // general path below gives the same for it, and answers everything else.
  if (member) {
    if (auto fast = ont::decode_canonical(body)) {
      if (const auto* reply = std::get_if<ont::StepReply>(&fast->content)) {
        on_reply(*member, *reply, fast->envelope);
        return;
      }
    }
  }
  acl::Message message;
  try {
    message = acl::decode_any(body);  // either representation (PROTOCOL.md section 12.1)
  } catch (const acl::ParseError& e) {
    const std::string line =
        fmt::format("leader: {} sent a frame that is not a message: {}", describe(peer), e.what());
    member ? spdlog::warn("{}", line) : stranger(line);
    not_understood(peer, nullptr, ont::NotUnderstoodReason::kBadMessage, e.what());
    return;
  }
  ont::Received received;
  try {
    received = ont::decode_message(message);
  } catch (const ont::OntologyError& e) {
    on_bad_message(peer, message, e);
    return;
  }
  if (member) {
    on_joined_content(*member, peer, &message, received);
    return;
  }
  if (const auto* join = std::get_if<ont::Join>(&received.content)) {
    on_join(peer, message, received, *join);
    return;
  }
  stranger(fmt::format("leader: {} sent {} before joining", describe(peer),
                       acl::to_string(message.performative)));
  not_understood(peer, &message, ont::NotUnderstoodReason::kUnexpected,
                 "join with subscribe first");
}

void Roster::on_joined_content(std::size_t i, const net::Peer& peer, const acl::Message* message,
                               const ont::Received& received) {
  if (const auto* reply = std::get_if<ont::StepReply>(&received.content)) {
    on_reply(i, *reply, received.envelope);
  } else if (const auto* cancel = std::get_if<ont::Cancellation>(&received.content)) {
    on_left(i,
            "left: " + std::string(ont::to_string(cancel->reason)) +
                (cancel->text.empty() ? "" : ": " + cancel->text),
            false);
  } else if (const auto* nu = std::get_if<ont::NotUnderstood>(&received.content)) {
    spdlog::warn("leader: {} did not understand us: {}: {}", name(i), ont::to_string(nu->reason),
                 nu->text);
  } else {
    not_understood(peer, message, ont::NotUnderstoodReason::kUnexpected,
                   std::string(acl::to_string(message->performative)) +
                       " has no place in a running formation");
  }
}

void Roster::on_reply(std::size_t i, const ont::StepReply& reply, const ont::Envelope& envelope) {
  // PROTOCOL.md section 7: the state must come from this follower's own
  // conversation; the clock policy checks the step it answers.
  const Member& m = members_[i];
  std::string text;
  if (reply.robot.name != name(i)) {
    text = "state.robot.name: got " + reply.robot.name + ", expected " + name(i);
  } else if (envelope.conversation_id != m.envelope.conversation_id) {
    text = ":conversation-id: got " + envelope.conversation_id + ", expected " +
           m.envelope.conversation_id;
  }
  if (!text.empty()) {
    refuse_state(i, envelope.reply_with, text);
    return;
  }
  // Every value within its bounds, before anything else sees it: a value
  // out of them is never relayed (PROTOCOL.md section 7).
  if (const std::string bad = ont::check_state(reply); !bad.empty()) {
    refuse_value(i, envelope.reply_with, bad);
    return;
  }
  if (running_ && events_.reply) events_.reply(i, reply, envelope);
}

void Roster::refuse_value(std::size_t i, const std::string& in_reply_to, const std::string& text) {
  spdlog::error("leader: {} sent a value out of bounds: {}; dropping it", name(i), text);
  drop_for(i, ont::NotUnderstoodReason::kBadContent, in_reply_to, text, "bad value: " + text);
}

bool Roster::charge(std::size_t i, const net::Peer& peer, std::size_t body_bytes) {
  Member& m = members_[i];
  const std::size_t bytes =
      kFrameHeaderBytes + body_bytes + (peer.authenticated_as.empty() ? 0 : kMacTrailerBytes);
  if (m.budget.spend(bytes)) return true;
  const std::string text = fmt::format(
      "reply budget: a frame of {} bytes {} with {} bytes of the budget left ({} bytes a step, "
      "twice the largest state {} can send; PROTOCOL.md section 9)",
      bytes, m.budget_step.empty() ? "before the first step" : "after " + m.budget_step,
      m.budget.left(), m.budget.per_step(), name(i));
  spdlog::error("leader: {} is over its reply budget: {}; dropping it", name(i), text);
  drop_for(i, ont::NotUnderstoodReason::kUnexpected, "", text, "over budget: " + text);
  return false;
}

void Roster::drop_for(std::size_t i, ont::NotUnderstoodReason reason,
                      const std::string& in_reply_to, const std::string& text,
                      const std::string& why) {
  Member& m = members_[i];
  if (m.peer) {
    ont::Envelope e = m.envelope;
    e.in_reply_to = in_reply_to;
    network_.send_and_close(*m.peer,
                            body_for(m, ont::make_message(e, ont::NotUnderstood{reason, text})));
    by_peer_.erase(*m.peer);
    m.peer.reset();
  }
  if (!running_) {
    --joined_;  // before the run: the place is free again
    return;
  }
  m.lost = true;
  m.refused_value = true;
  m.dropped = why;
  if (events_.lost) events_.lost(i, m.dropped);
}

void Roster::on_bad_message(const net::Peer& peer, const acl::Message& message,
                            const ont::OntologyError& e) {
  using Kind = ont::OntologyError::Kind;
  if (message.performative == acl::Performative::kSubscribe && !member_of(peer)) {
    const ont::RefuseReason reason = e.kind() == Kind::kOntology ? ont::RefuseReason::kBadOntology
                                     : e.kind() == Kind::kProtocol
                                         ? ont::RefuseReason::kBadProtocol
                                         : ont::RefuseReason::kBadParameters;
    refuse(peer, message, reason, e.what());
    return;
  }
  const std::string line =
      fmt::format("leader: not understood from {}: {}", describe(peer), e.what());
  member_of(peer) ? spdlog::warn("{}", line) : stranger(line);
  const ont::NotUnderstoodReason reason =
      e.kind() == Kind::kOntology       ? ont::NotUnderstoodReason::kBadOntology
      : e.kind() == Kind::kProtocol     ? ont::NotUnderstoodReason::kBadProtocol
      : e.kind() == Kind::kPerformative ? ont::NotUnderstoodReason::kUnexpected
                                        : ont::NotUnderstoodReason::kBadContent;
  not_understood(peer, &message, reason, e.what());
}

void Roster::on_join(const net::Peer& peer, const acl::Message& message,
                     const ont::Received& received, const ont::Join& join) {
  // With a key, the session key binds the robot named in the hello: a holder
  // of f1's key joins as f1 only (PROTOCOL.md, "Authentication").
  if (!peer.authenticated_as.empty() && join.robot != peer.authenticated_as) {
    refuse(peer, received.envelope, ont::RefuseReason::kBadParameters,
           "authenticated as '" + peer.authenticated_as + "' (its hello), joins as '" + join.robot +
               "'");
    return;
  }
  // A rejoining robot's pose passes the bounds of every state (PROTOCOL.md
  // section 7) before anything else sees it.
  if (const std::string bad = ont::check_join(join); !bad.empty()) {
    refuse(peer, received.envelope, ont::RefuseReason::kBadParameters, bad);
    return;
  }
  if (network_.full()) {
    refuse(peer, received.envelope, ont::RefuseReason::kPiconetFull,
           "the piconet holds its maximum of " + std::to_string(network_.limit()) + " followers");
    return;
  }
  const std::optional<std::size_t> found = plan_.follower(join.robot);
  if (!found) {
    refuse(peer, received.envelope, ont::RefuseReason::kUnknownRobot,
           "scenario '" + scenario_.name + "' has no follower '" + join.robot + "'");
    return;
  }
  if (join.listen) {
    const auto& s = options_.succession;
    const bool in_line =
        s && std::find(s->line.begin(), s->line.end(), join.robot) != s->line.end();
    if (!in_line) {
      refuse(peer, received.envelope, ont::RefuseReason::kBadParameters,
             "join.listen: '" + join.robot + "' is not in the line of succession" +
                 (s ? "" : " (this run has no leadership)"));
      return;
    }
  }
  if (options_.join_at_initial_pose && !running_) {
    // After a handover every robot joins from where the handover found it
    // (PROTOCOL.md section 15): the very doubles of the handover's :robots.
    const Pose& expected = scenario_.followers[*found].initial_pose;
    if (!join.pose || !(join.pose->x == expected.x && join.pose->y == expected.y &&
                        join.pose->theta == expected.theta)) {
      refuse(
          peer, received.envelope, ont::RefuseReason::kBadParameters,
          "join.pose: " +
              (join.pose ? "(" + format_number(join.pose->x) + ", " + format_number(join.pose->y) +
                               ", " + format_number(join.pose->theta) + ")"
                         : std::string("none")) +
              ", expected the handover's (" + format_number(expected.x) + ", " +
              format_number(expected.y) + ", " + format_number(expected.theta) + ")");
      return;
    }
  }
  Member& m = members_[*found];
  if (m.peer || (running_ && !m.away)) {
    refuse(peer, received.envelope, ont::RefuseReason::kDuplicateRobot,
           m.peer ? "'" + join.robot + "' has joined already"
                  : "the run has started; '" + join.robot + "' can not rejoin" +
                        (m.lost && options_.rejoin_within > 0 ? " (it is lost to the run)" : ""));
    return;
  }
  const bool rejoin = running_;
  const net::JoinResult result = network_.join(peer.id, join.robot);
  if (result != net::JoinResult::kJoined) {
    refuse(peer, received.envelope,
           result == net::JoinResult::kFull ? ont::RefuseReason::kPiconetFull
                                            : ont::RefuseReason::kDuplicateRobot,
           std::string(net::to_string(result)));
    return;
  }
  handshakes_.erase(peer.id);
  m.peer = peer.id;
  m.address = peer.address;
  m.lost = false;
  m.listen = join.listen;
  m.envelope = reply_envelope(received.envelope);
  by_peer_[peer.id] = *found;
  m.budget_step.clear();
  ont::Assignment assignment = assignment_of(*found);
  if (rejoin) {
    // Taken back from where it is now (PROTOCOL.md section 5, "Rejoining").
    m.away = false;
    if (m.away_timer) m.away_timer->cancel();
    if (events_.rejoin) {
      if (const auto now = events_.rejoin(*found, join.pose))
        assignment.follower.initial_pose = *now;
    }
  }
  // The representation of the rest of the conversation: the follower's
  // offer decides; no offer, the agree is the one of PROTOCOL.md section 4.
  m.offered = acl::choose(message);
  m.representation = m.offered.value_or(acl::Representation::kString);
  m.budget = ReplyBudget(
      2 * largest_state_frame(received.envelope.sender, self_, received.envelope.conversation_id,
                              scenario_.steps(), m.representation, !peer.authenticated_as.empty()),
      held_steps(scenario_.clock.mode == ClockSpec::Mode::kRealtime, scenario_.clock.rate_hz));
  if (rejoin) {
    send_agree(*found, assignment);
    spdlog::warn("leader: {} rejoined from {} at pose ({}, {}, {}) from {} ({})", join.robot,
                 peer.address, format_number(assignment.follower.initial_pose.x),
                 format_number(assignment.follower.initial_pose.y),
                 format_number(assignment.follower.initial_pose.theta),
                 join.pose ? "its subscribe" : "the leader's last state of it",
                 acl::to_option(m.representation));
    if (events_.rejoined) events_.rejoined(*found);
    return;
  }
  if (options_.defer_agrees) {
    // Every agree carries every candidate's endpoint: they go out together.
    m.agree_pending = true;
  } else {
    send_agree(*found, assignment);
  }
  ++joined_;
  spdlog::info("leader: {} joined from {} ({}/{}, {})", join.robot, peer.address, joined_,
               members_.size(), acl::to_option(m.representation));
  if (joined_ == members_.size()) {
    for (std::size_t i = 0; i < members_.size(); ++i) {
      if (!members_[i].agree_pending) continue;
      members_[i].agree_pending = false;
      send_agree(i, assignment_of(i));
    }
    if (events_.all_joined) events_.all_joined();
  }
}

ont::Assignment Roster::assignment_of(std::size_t i) const {
  ont::Assignment assignment;
  assignment.follower = scenario_.followers[i];
  assignment.dt = scenario_.dt;
  assignment.steps = scenario_.steps();
  assignment.duration = scenario_.duration;
  assignment.clock = scenario_.clock;
  assignment.succession = succession();
  return assignment;
}

std::optional<ont::Succession> Roster::succession() const {
  std::optional<ont::Succession> s = options_.succession;
  if (!s) return s;
  for (std::size_t i = 0; i < members_.size(); ++i) {
    const Member& m = members_[i];
    if (!m.listen) continue;
    const std::string& robot = name(i);
    auto it = std::find_if(s->endpoints.begin(), s->endpoints.end(),
                           [&](const ont::CandidateEndpoint& e) { return e.robot == robot; });
    if (it == s->endpoints.end()) {
      s->endpoints.push_back({robot, *m.listen});
    } else {
      it->uri = *m.listen;
    }
  }
  return s;
}

void Roster::send_agree(std::size_t i, const ont::Assignment& assignment) {
  Member& m = members_[i];
  if (!m.peer) return;
  body_.clear();
  if (m.offered) {
    acl::Message agree = ont::make_message(m.envelope, ont::Content{assignment});
    acl::add_choice(agree, *m.offered);
    acl::encode_message(agree, body_);  // the agree itself: string form
  } else {
    ont::encode(m.envelope, ont::Content{assignment}, body_);  // :in-reply-to the subscribe
  }
  network_.send(*m.peer, body_);
}

void Roster::on_disconnect(const net::Peer& peer, const net::SessionEnd& why) {
  handshakes_.erase(peer.id);
  if (closed_) return;
  const std::optional<std::size_t> member = member_of(peer);
  if (!member) {
    if (why.ec == boost::system::errc::permission_denied) {
      stranger(fmt::format("leader: refused before joining: {}", why.what));
    } else if (const auto left_out = went_away_log_.allow()) {
      spdlog::info("leader: {} went away before joining: {}{}", peer.address, why.what,
                   net::LogLimit::suffix(*left_out));
    }
    return;
  }
  by_peer_.erase(peer.id);
  members_[*member].peer.reset();
  on_left(*member, "connection ended: " + why.what, true);
}

void Roster::on_left(std::size_t i, const std::string& why, bool may_rejoin) {
  Member& m = members_[i];
  if (m.lost || m.away) return;
  if (m.peer) {
    by_peer_.erase(*m.peer);
    network_.close(*m.peer);
    m.peer.reset();
  }
  if (!running_) {
    --joined_;  // before the run: the place is free again
    spdlog::warn("leader: {} left before the run started ({}); waiting for it again", name(i), why);
    return;
  }
  if (may_rejoin && options_.rejoin_within > 0) {
    go_away(i, why);
    return;
  }
  m.lost = true;
  if (events_.lost) events_.lost(i, why);
}

void Roster::go_away(std::size_t i, const std::string& why) {
  Member& m = members_[i];
  m.away = true;
  m.away_why = why;
  if (!m.away_timer) m.away_timer = std::make_unique<boost::asio::steady_timer>(executor_);
  m.away_timer->expires_after(net::steady_duration(options_.rejoin_within));
  m.away_timer->async_wait([this, i](const boost::system::error_code& ec) {
    if (ec || closed_) return;  // cancelled: the roster may be gone
    Member& away = members_[i];
    if (!away.away) return;
    away.away = false;
    away.lost = true;
    const std::string lost_why =
        away.away_why + "; not back within " + format_number(options_.rejoin_within) + " s";
    if (events_.lost) events_.lost(i, lost_why);
  });
  if (events_.away) events_.away(i, why);
}

void Roster::lose_connection(std::size_t i, const std::string& why) {
  Member& m = members_[i];
  if (m.lost || m.away) return;
  if (options_.rejoin_within <= 0 || !running_) {
    drop(i, why);
    return;
  }
  if (m.peer) {
    by_peer_.erase(*m.peer);
    network_.close(*m.peer);
    m.peer.reset();
  }
  go_away(i, why);
}

void Roster::refuse_state(std::size_t i, const std::string& in_reply_to, const std::string& text) {
  spdlog::warn("leader: {}: {}; ignored", name(i), text);
  not_understood(i, ont::NotUnderstoodReason::kUnexpected, text, in_reply_to);
}

void Roster::drop(std::size_t i, const std::string& why) {
  Member& m = members_[i];
  if (m.lost) return;
  spdlog::warn("leader: {} dropped: {}", name(i), why);
  m.dropped = why;
  if (m.peer) {
    by_peer_.erase(*m.peer);
    network_.close(*m.peer);
    m.peer.reset();
  }
  m.lost = true;
}

void Roster::release(std::size_t i, const std::string& why) {
  Member& m = members_[i];
  if (m.lost) return;
  spdlog::warn("leader: {} released: {}", name(i), why);
  if (m.peer) {
    ont::Envelope e = m.envelope;
    e.in_reply_to.clear();
    network_.send_and_close(
        *m.peer,
        body_for(m, ont::make_message(e, ont::Cancellation{ont::CancelReason::kPeerLost, why})));
    by_peer_.erase(*m.peer);
    m.peer.reset();
  }
  m.lost = true;
  m.released = why;
}

std::size_t Roster::cancel_all(ont::CancelReason reason, const std::string& text) {
  if (closed_) return 0;
  closed_ = true;
  handshakes_.clear();
  for (auto& m : members_) {
    if (m.away_timer) m.away_timer->cancel();
  }
  std::size_t sent = 0;
  for (auto& m : members_) {
    if (!m.peer) continue;
    ont::Envelope e = m.envelope;
    e.in_reply_to.clear();
    network_.send_and_close(*m.peer,
                            body_for(m, ont::make_message(e, ont::Cancellation{reason, text})));
    by_peer_.erase(*m.peer);
    m.peer.reset();
    ++sent;
  }
  return sent;
}

bool Roster::active(std::size_t i) const {
  return !closed_ && members_[i].peer.has_value() && !members_[i].lost;
}

std::string Roster::missing() const {
  std::string out;
  for (std::size_t i = 0; i < members_.size(); ++i) {
    if (!members_[i].peer && !members_[i].lost) out += (out.empty() ? "" : ", ") + name(i);
  }
  return out;
}

void Roster::send(std::size_t i, acl::Performative performative, std::string_view content_text,
                  const std::string& reply_with) {
  Member& m = members_[i];
  if (!active(i)) return;
  m.budget.on_step_sent();  // a step: room for its reply (PROTOCOL.md section 9)
  m.budget_step = reply_with;
  ont::Envelope e = m.envelope;
  e.reply_with = reply_with;
  e.in_reply_to.clear();
  if (m.representation == acl::Representation::kString) {
    body_.clear();
    ont::encode(e, performative, content_text, body_);  // the hot path
    network_.send(*m.peer, body_);
    return;
  }
  network_.send(*m.peer, body_for(m, ont::make_message(e, performative, content_text)));
}

void Roster::not_understood(std::size_t i, ont::NotUnderstoodReason reason, const std::string& text,
                            const std::string& in_reply_to) {
  const Member& m = members_[i];
  if (!active(i)) return;
  ont::Envelope e = m.envelope;
  e.in_reply_to = in_reply_to;
  network_.send(*m.peer, body_for(m, ont::make_message(e, ont::NotUnderstood{reason, text})));
}

const std::string& Roster::body_for(const Member& m, const acl::Message& message) {
  body_.clear();
  acl::encode_as(message, m.representation, body_);
  return body_;
}

ont::Envelope Roster::reply_envelope(const ont::Envelope& request) const {
  ont::Envelope e;
  e.sender = self_;
  e.receivers = {request.sender};
  e.conversation_id = request.conversation_id;
  e.in_reply_to = request.reply_with;
  return e;
}

void Roster::refuse(const net::Peer& peer, const ont::Envelope& request, ont::RefuseReason reason,
                    const std::string& text) {
  stranger(fmt::format("leader: refused {} (subscribe) from {}: {}: {}", request.sender.name,
                       peer.address, ont::to_string(reason), text));
  network_.send_and_close(peer.id, acl::encode_message(ont::make_message(
                                       reply_envelope(request), ont::Refusal{reason, text})));
}

void Roster::refuse(const net::Peer& peer, const acl::Message& message, ont::RefuseReason reason,
                    const std::string& text) {
  ont::Envelope request;
  request.sender = message.sender.value_or(acl::AgentIdentifier{"unknown", {}, {}, {}});
  request.conversation_id = message.conversation_id ? message.conversation_id->text : "";
  request.reply_with = message.reply_with ? message.reply_with->text : "";
  refuse(peer, request, reason, text);
}

void Roster::not_understood(const net::Peer& peer, const acl::Message* message,
                            ont::NotUnderstoodReason reason, const std::string& text) {
  ont::Envelope e;
  e.sender = self_;
  e.receivers = {acl::AgentIdentifier{"unknown", {}, {}, {}}};
  if (message) {
    if (message->sender) e.receivers = {*message->sender};
    if (message->conversation_id) e.conversation_id = message->conversation_id->text;
    if (message->reply_with) e.in_reply_to = message->reply_with->text;
  }
  const std::string body =
      acl::encode_message(ont::make_message(e, ont::NotUnderstood{reason, text}));
  // A connection that has not joined is closed after its first bad frame:
  // a stranger gets one answer, not a conversation.
  if (member_of(peer)) {
    network_.send(peer.id, body);
  } else {
    handshakes_.erase(peer.id);
    network_.send_and_close(peer.id, body);
  }
}

void Roster::stranger(const std::string& line) {
  if (const auto left_out = stranger_log_.allow()) {
    spdlog::warn("{}{}", line, net::LogLimit::suffix(*left_out));
  }
}

std::optional<std::size_t> Roster::member_of(const net::Peer& peer) const {
  const auto it = by_peer_.find(peer.id);
  if (it == by_peer_.end()) return std::nullopt;
  return it->second;
}

std::string Roster::describe(const net::Peer& peer) const {
  const auto member = member_of(peer);
  return member ? name(*member) + " (" + peer.address + ")" : peer.address;
}

}  // namespace piconet::leader
