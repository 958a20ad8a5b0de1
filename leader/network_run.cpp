#include "leader/network_run.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <boost/asio/io_context.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/steady_timer.hpp>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "acl/codec.hpp"
#include "acl/ontology.hpp"
#include "common/formation/collision.hpp"
#include "common/robot_model.hpp"
#include "common/trace.hpp"
#include "common/unicycle.hpp"
#include "leader/terminal_progress.hpp"
#include "leader/view_feed.hpp"
#include "net/endpoint.hpp"
#include "net/hub.hpp"
#include "net/timestamp.hpp"
#include "view/live_view.hpp"

namespace piconet::leader {
namespace {

namespace asio = boost::asio;
namespace ont = acl::ontology;
using Clock = std::chrono::steady_clock;

using net::steady_duration;
using net::wall_clock_seconds;

/// p-th percentile (0..100) of samples by the nearest-rank method; 0 when empty.
double percentile(std::vector<double> samples, double p) {
  if (samples.empty()) return 0.0;
  std::sort(samples.begin(), samples.end());
  const auto n = samples.size();
  auto rank = static_cast<std::size_t>(std::ceil(p / 100.0 * static_cast<double>(n)));
  rank = std::clamp<std::size_t>(rank, 1, n);
  return samples[rank - 1];
}

/// One follower of the scenario, from the leader's point of view.
struct Slot {
  std::size_t index = 0;  ///< in scenario.followers
  const FollowerSpec* spec = nullptr;
  std::vector<std::string> leaders;  ///< names, in the order its law takes them
  int level = 1;                     ///< 1 + the deepest level it follows (leader = 0)
  std::optional<net::PeerId> peer;
  ont::Envelope envelope;  ///< addressing of the conversation with it (from its subscribe)
  bool lost = false;
  std::vector<TraceRow> rows;
  std::vector<Pose> ideal;  ///< ideal pose per recorded row (position error downstream)
  // Newest state reported: pose at t_k and input over step k.
  std::optional<formation::RobotState> state;
  std::optional<Twist> commanded;  ///< the law's input before the limits, when they changed it
  std::int64_t state_k = -1;
  // Realtime: what was sent per step (relayed states, send times), recent steps only.
  struct Sent {
    std::vector<formation::RobotState> leaders;
    Clock::time_point steady;
    double wall = 0.0;
  };
  std::map<std::int64_t, Sent> sent;
  std::int64_t replied_k = -1;  ///< newest step answered
  Clock::time_point heard;      ///< realtime: the newest reply (or the run's start)
};

class NetworkRun {
 public:
  NetworkRun(asio::io_context& io, const Scenario& scenario, const NetworkOptions& options)
      : io_(io),
        scenario_(scenario),
        options_(options),
        realtime_(scenario.clock.mode == ClockSpec::Mode::kRealtime),
        steps_(scenario.steps()),
        signals_(io, SIGINT, SIGTERM),
        join_timer_(io),
        step_timer_(io),
        progress_timer_(io),
        linger_timer_(io),
        view_timer_(io),
        leader_model_(scenario.leader, scenario.dt) {
    self_.name = scenario.leader.name;
    slots_.resize(scenario.followers.size());
    for (std::size_t i = 0; i < scenario.followers.size(); ++i) {
      slots_[i].index = i;
      slots_[i].spec = &scenario.followers[i];
      slots_[i].leaders = leaders_of(scenario.followers[i]);
      by_name_[scenario.followers[i].name] = i;
      observers_.emplace_back(scenario.followers[i], scenario.dt);
    }
    leader_ideal_.reserve(static_cast<std::size_t>(steps_) + 1);
    for (std::size_t i : formation_order(scenario)) {
      int level = 1;
      for (const auto& l : slots_[i].leaders) {
        const auto it = by_name_.find(l);
        if (it != by_name_.end()) level = std::max(level, slots_[it->second].level + 1);
      }
      slots_[i].level = level;
      max_level_ = std::max(max_level_, level);
      order_.push_back(i);
    }
    levels_.resize(static_cast<std::size_t>(max_level_) + 1);
    for (std::size_t i : order_) levels_[static_cast<std::size_t>(slots_[i].level)].push_back(i);
    leader_rows_.reserve(static_cast<std::size_t>(steps_) + 1);
    for (auto& s : slots_) s.rows.reserve(static_cast<std::size_t>(steps_) + 1);

    const net::Endpoint listen =
        net::Endpoint::parse(options.listen.value_or(scenario.transport.listen));
    net::HubOptions hub_options;
    hub_options.max_followers = static_cast<std::size_t>(scenario.transport.max_followers);
    hub_ = std::make_unique<net::Hub>(io.get_executor(), listen, hub_options);
  }

  void start() {
    bound_ = hub_->local_endpoint().to_string();
    std::printf("listening %s\n", bound_.c_str());
    std::fflush(stdout);
    if (!options_.out.empty()) {
      std::filesystem::create_directories(options_.out);
      std::ofstream(options_.out / "endpoint.txt") << bound_ << "\n";
    }
    spdlog::info("leader: {} '{}': {} followers, {} steps of {} s, {} clock; listening on {}",
                 scenario_.name, scenario_.name, slots_.size(), steps_, scenario_.dt,
                 realtime_ ? "realtime" : "lockstep", bound_);
    signals_.async_wait([this](const boost::system::error_code& ec, int signo) {
      if (!ec) on_signal(signo);
    });
    hub_->start(
        {.on_connect = [this](const net::Peer& p) { on_connect(p); },
         .on_frame = [this](const net::Peer& p, std::string body) { on_frame(p, std::move(body)); },
         .on_disconnect = [this](const net::Peer& p,
                                 const net::SessionEnd& why) { on_disconnect(p, why); }});
    join_timer_.expires_after(steady_duration(scenario_.transport.join_timeout));
    join_timer_.async_wait([this](const boost::system::error_code& ec) {
      if (!ec) on_join_timeout();
    });
    if (options_.progress || options_.terminal_progress) do_progress();
    if (options_.view) do_view();
    if (slots_.empty()) asio::post(io_, [this] { start_run(); });
  }

  int exit_code() const { return exit_code_; }

 private:
  // -------------------------------------------------------- peers, joining
  void on_connect(const net::Peer& peer) {
    spdlog::debug("leader: connection from {} (peer {})", peer.address, peer.id);
    auto timer = std::make_unique<asio::steady_timer>(io_);
    timer->expires_after(steady_duration(options_.handshake_timeout));
    timer->async_wait([this, id = peer.id](const boost::system::error_code& ec) {
      if (ec || finished_) return;
      const auto p = hub_->peer(id);
      if (p && p->name.empty()) {
        spdlog::warn("leader: {} has not joined within {} s; closing it", p->address,
                     options_.handshake_timeout);
        hub_->close(id);
      }
      handshakes_.erase(id);
    });
    handshakes_[peer.id] = std::move(timer);
  }

  void on_frame(const net::Peer& peer, std::string body) {
    if (finished_) return;
    // The hot path: a joined follower's state in the canonical form. The
    // general path below gives the same for it, and answers everything else.
    if (!peer.name.empty()) {
      if (auto fast = ont::decode_canonical(body)) {
        if (auto* reply = std::get_if<ont::StepReply>(&fast->content)) {
          on_reply(slots_[by_name_.at(peer.name)], *reply);
          return;
        }
      }
    }
    acl::Message message;
    try {
      message = acl::parse_message(body);
    } catch (const acl::ParseError& e) {
      spdlog::warn("leader: {} sent a frame that is not a message: {}", describe(peer), e.what());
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
    if (peer.name.empty()) {
      if (const auto* join = std::get_if<ont::Join>(&received.content)) {
        on_join(peer, received, *join);
      } else {
        spdlog::warn("leader: {} sent {} before joining", describe(peer),
                     acl::to_string(message.performative));
        not_understood(peer, &message, ont::NotUnderstoodReason::kUnexpected,
                       "join with subscribe first");
      }
      return;
    }
    Slot& slot = slots_[by_name_.at(peer.name)];
    if (auto* reply = std::get_if<ont::StepReply>(&received.content)) {
      on_reply(slot, *reply);
    } else if (auto* cancel = std::get_if<ont::Cancellation>(&received.content)) {
      on_follower_lost(slot, "left: " + std::string(ont::to_string(cancel->reason)) +
                                 (cancel->text.empty() ? "" : ": " + cancel->text));
    } else if (auto* nu = std::get_if<ont::NotUnderstood>(&received.content)) {
      spdlog::warn("leader: {} did not understand us: {}: {}", peer.name,
                   ont::to_string(nu->reason), nu->text);
    } else {
      not_understood(peer, &message, ont::NotUnderstoodReason::kUnexpected,
                     std::string(acl::to_string(message.performative)) +
                         " has no place in a running formation");
    }
  }

  void on_bad_message(const net::Peer& peer, const acl::Message& message,
                      const ont::OntologyError& e) {
    using Kind = ont::OntologyError::Kind;
    if (message.performative == acl::Performative::kSubscribe && peer.name.empty()) {
      const ont::RefuseReason reason = e.kind() == Kind::kOntology ? ont::RefuseReason::kBadOntology
                                       : e.kind() == Kind::kProtocol
                                           ? ont::RefuseReason::kBadProtocol
                                           : ont::RefuseReason::kBadParameters;
      refuse(peer, message, reason, e.what());
      return;
    }
    spdlog::warn("leader: not understood from {}: {}", describe(peer), e.what());
    const ont::NotUnderstoodReason reason =
        e.kind() == Kind::kOntology       ? ont::NotUnderstoodReason::kBadOntology
        : e.kind() == Kind::kProtocol     ? ont::NotUnderstoodReason::kBadProtocol
        : e.kind() == Kind::kPerformative ? ont::NotUnderstoodReason::kUnexpected
                                          : ont::NotUnderstoodReason::kBadContent;
    not_understood(peer, &message, reason, e.what());
  }

  void on_join(const net::Peer& peer, const ont::Received& received, const ont::Join& join) {
    if (hub_->full()) {
      refuse(peer, received, ont::RefuseReason::kPiconetFull,
             "the piconet holds its maximum of " + std::to_string(hub_->limit()) + " followers");
      return;
    }
    const auto it = by_name_.find(join.robot);
    if (it == by_name_.end()) {
      refuse(peer, received, ont::RefuseReason::kUnknownRobot,
             "scenario '" + scenario_.name + "' has no follower '" + join.robot + "'");
      return;
    }
    Slot& slot = slots_[it->second];
    if (slot.peer || running_) {
      refuse(peer, received, ont::RefuseReason::kDuplicateRobot,
             slot.peer ? "'" + join.robot + "' has joined already"
                       : "the run has started; '" + join.robot + "' can not rejoin");
      return;
    }
    const net::JoinResult result = hub_->join(peer.id, join.robot);
    if (result != net::JoinResult::kJoined) {
      refuse(peer, received,
             result == net::JoinResult::kFull ? ont::RefuseReason::kPiconetFull
                                              : ont::RefuseReason::kDuplicateRobot,
             std::string(net::to_string(result)));
      return;
    }
    handshakes_.erase(peer.id);
    slot.peer = peer.id;
    slot.envelope = reply_envelope(received.envelope);
    ont::Assignment assignment;
    assignment.follower = *slot.spec;
    assignment.dt = scenario_.dt;
    assignment.steps = steps_;
    assignment.duration = scenario_.duration;
    assignment.clock = scenario_.clock;
    send(slot, assignment, "");
    ++joined_;
    spdlog::info("leader: {} joined from {} ({}/{})", join.robot, peer.address, joined_,
                 slots_.size());
    if (joined_ == slots_.size()) start_run();
  }

  ont::Envelope reply_envelope(const ont::Envelope& request) const {
    ont::Envelope e;
    e.sender = self_;
    e.receivers = {request.sender};
    e.conversation_id = request.conversation_id;
    e.in_reply_to = request.reply_with;
    return e;
  }

  void refuse(const net::Peer& peer, const ont::Received& received, ont::RefuseReason reason,
              const std::string& text) {
    spdlog::warn("leader: refused {} ({}) from {}: {}: {}", received.envelope.sender.name,
                 "subscribe", peer.address, ont::to_string(reason), text);
    hub_->send_and_close(peer.id,
                         acl::encode_message(ont::make_message(reply_envelope(received.envelope),
                                                               ont::Refusal{reason, text})));
  }

  void refuse(const net::Peer& peer, const acl::Message& message, ont::RefuseReason reason,
              const std::string& text) {
    ont::Received r;
    r.envelope.sender = message.sender.value_or(acl::AgentIdentifier{"unknown", {}, {}, {}});
    r.envelope.conversation_id = message.conversation_id ? message.conversation_id->text : "";
    r.envelope.reply_with = message.reply_with ? message.reply_with->text : "";
    refuse(peer, r, reason, text);
  }

  void not_understood(const net::Peer& peer, const acl::Message* message,
                      ont::NotUnderstoodReason reason, const std::string& text) {
    ont::Envelope e;
    e.sender = self_;
    e.receivers = {acl::AgentIdentifier{"unknown", {}, {}, {}}};
    if (message) {
      if (message->sender) e.receivers = {*message->sender};
      if (message->conversation_id) e.conversation_id = message->conversation_id->text;
      if (message->reply_with) e.in_reply_to = message->reply_with->text;
    }
    hub_->send(peer.id,
               acl::encode_message(ont::make_message(e, ont::NotUnderstood{reason, text})));
  }

  void on_disconnect(const net::Peer& peer, const net::SessionEnd& why) {
    handshakes_.erase(peer.id);
    if (finished_) {
      if (hub_->connected() == 0) asio::post(io_, [this] { shut_down(); });
      return;
    }
    if (peer.name.empty()) {
      spdlog::info("leader: {} went away before joining: {}", peer.address, why.what);
      return;
    }
    Slot& slot = slots_[by_name_.at(peer.name)];
    slot.peer.reset();
    on_follower_lost(slot, "connection ended: " + why.what);
  }

  void on_follower_lost(Slot& slot, const std::string& why) {
    if (slot.lost) return;
    if (slot.peer) {
      hub_->close(*slot.peer);
      slot.peer.reset();
    }
    if (!running_) {
      // Before the run: the place is free again.
      --joined_;
      spdlog::warn("leader: {} left before the run started ({}); waiting for it again",
                   slot.spec->name, why);
      return;
    }
    slot.lost = true;
    if (realtime_) {
      spdlog::warn("leader: {} lost at step {} ({}); carrying on without it", slot.spec->name, k_,
                   why);
      return;
    }
    fail("follower " + slot.spec->name + " lost at step " + std::to_string(k_) + " (" + why +
             "); the run ends with every robot's trace complete up to step " +
             std::to_string(k_ - 1),
         kExitRunFailed, ont::CancelReason::kPeerLost);
  }

  void on_join_timeout() {
    if (running_ || finished_) return;
    std::string missing;
    for (const auto& s : slots_) {
      if (!s.peer) missing += (missing.empty() ? "" : ", ") + s.spec->name;
    }
    fail("join timeout: after " + format_number(scenario_.transport.join_timeout) + " s " +
             std::to_string(joined_) + " of " + std::to_string(slots_.size()) +
             " followers have joined; missing: " + missing,
         kExitRunFailed, ont::CancelReason::kError);
  }

  // ------------------------------------------------------------- the run
  void start_run() {
    if (running_ || finished_) return;
    running_ = true;
    join_timer_.cancel();
    run_started_ = Clock::now();
    for (auto& s : slots_) s.heard = run_started_;
    spdlog::info("leader: run started: {} followers in {} levels, {} steps, {} clock",
                 slots_.size(), max_level_, steps_, realtime_ ? "realtime" : "lockstep");
    if (realtime_) {
      period_ = steady_duration(1.0 / scenario_.clock.rate_hz);
      asio::post(io_, [this] { on_tick(); });
    } else {
      asio::post(io_, [this] { start_step(); });
    }
  }

  /// The states and inputs at t_k of the robots `slot` follows (lockstep:
  /// all known once the levels above have answered).
  std::vector<ont::RobotReport> relay_for(const Slot& slot) const {
    std::vector<ont::RobotReport> robots;
    for (const auto& name : slot.leaders) {
      const formation::RobotState s = state_of(name);
      robots.push_back({name, s.pose, s.twist});
    }
    return robots;
  }

  formation::RobotState state_of(const std::string& name) const {
    if (name == scenario_.leader.name) return leader_state_;
    const Slot& s = slots_[by_name_.at(name)];
    if (!realtime_) return *s.state;
    // Realtime: the newest report, carried forward to t_k with its input; a
    // robot lost stays where it was last seen.
    if (!s.state) return {s.spec->initial_pose, Twist{}};
    if (s.lost) return {s.state->pose, Twist{}};
    const auto ahead = k_ - s.state_k;
    if (ahead <= 0) return *s.state;
    return {integrate(s.state->pose, s.state->twist, static_cast<double>(ahead) * scenario_.dt),
            s.state->twist};
  }

  // Lockstep ------------------------------------------------------------
  void start_step() {
    if (finished_) return;
    if (k_ > steps_) {
      complete("run complete");
      return;
    }
    compute_leader();
    level_ = 1;
    send_level();
  }

  void send_level() {
    while (level_ <= max_level_ && levels_[static_cast<std::size_t>(level_)].empty()) ++level_;
    if (level_ > max_level_) {
      complete_step();
      return;
    }
    const double t = scenario_.time(k_);
    const std::string reply_with = ont::step_reply_with(k_);
    // Followers of the same robots get the same step, so its content is
    // encoded once for all of them (:sent is when it was encoded): the
    // piconet's broadcast of the leader's state.
    const std::vector<std::string>* encoded_for = nullptr;
    for (std::size_t i : levels_[static_cast<std::size_t>(level_)]) {
      Slot& slot = slots_[i];
      if (!encoded_for || *encoded_for != slot.leaders) {
        ont::Step step;
        step.k = k_;
        step.t = t;
        step.robots = relay_for(slot);
        step.sent = wall_clock_seconds();
        step_text_.clear();
        ont::encode_content(ont::Content{std::move(step)}, step_text_);
        encoded_for = &slot.leaders;
      }
      pending_.insert(i);
      send_encoded(slot, acl::Performative::kInform, step_text_, reply_with);
    }
    level_deadline_ = Clock::now() + steady_duration(options_.reply_timeout);
    if (!reply_timer_armed_) arm_reply_timer();
  }

  /// Lockstep: one timer for the whole run, not re-armed per level (that
  /// costs a timerfd_settime and an aborted wait per step): when it fires
  /// before the running level's deadline, it waits again until then.
  void arm_reply_timer() {
    reply_timer_armed_ = true;
    step_timer_.expires_at(level_deadline_);
    step_timer_.async_wait([this](const boost::system::error_code& ec) {
      reply_timer_armed_ = false;
      if (ec || finished_) return;
      const auto now = Clock::now();
      if (pending_.empty() || now < level_deadline_) {
        if (level_deadline_ <= now) level_deadline_ = now + steady_duration(options_.reply_timeout);
        arm_reply_timer();
        return;
      }
      std::string late;
      for (std::size_t i : pending_) late += (late.empty() ? "" : ", ") + slots_[i].spec->name;
      fail("no reply to step " + std::to_string(k_) + " within " +
               format_number(options_.reply_timeout) + " s from " + late,
           kExitRunFailed, ont::CancelReason::kPeerLost);
    });
  }

  void on_reply(Slot& slot, const ont::StepReply& reply) {
    if (!running_) return;
    if (realtime_) {
      on_realtime_reply(slot, reply);
      return;
    }
    if (reply.k != k_ || !pending_.contains(slot.index) ||
        reply.status != ont::FollowerStatus::kTracking) {
      spdlog::warn("leader: {} answered step {} ({}) while step {} level {} runs; ignored",
                   slot.spec->name, reply.k, ont::to_string(reply.status), k_, level_);
      return;
    }
    slot.state = formation::RobotState{reply.robot.pose, reply.robot.twist};
    slot.commanded = reply.commanded;
    slot.state_k = reply.k;
    pending_.erase(slot.index);
    if (pending_.empty()) {
      ++level_;
      send_level();
    }
  }

  void complete_step() {
    leader_rows_.push_back(leader_row_);
    record_followers();
    if (k_ < steps_) leader_model_.advance();
    ++k_;
    // The next step starts from the io_context, not from this call stack.
    asio::post(io_, [this] { start_step(); });
  }

  /// The leader's own step k_: its input from its state at t_k.
  void compute_leader() {
    leader_model_.compute(k_);
    leader_row_ = leader_model_.row();
    leader_state_ = leader_model_.state();
    leader_ideal_.push_back(leader_model_.desired_pose());
  }

  /// Every follower's trace row at step k_ and the collisions of every link,
  /// from the states the followers reported for t_k: the same calls in the
  /// same order as simulate().
  void record_followers() {
    const long k = k_;
    std::vector<formation::RobotState> given;
    std::vector<Pose> given_ideal;
    for (std::size_t i : order_) {
      Slot& slot = slots_[i];
      given.clear();
      given_ideal.clear();
      for (const auto& name : slot.leaders) {
        given.push_back(state_of(name));
        given_ideal.push_back(ideal_of(name, k));
      }
      FollowerModel& f = observers_[i];
      f.observe(k, slot.state->pose, slot.state->twist, given, slot.commanded);
      slot.ideal.push_back(f.ideal_pose(given_ideal));
      slot.rows.push_back(f.row(given_ideal));
    }
    const double t = scenario_.time(k);
    for (std::size_t i = 0; i < slots_.size(); ++i) {
      for (const auto& name : slots_[i].leaders) {
        const auto v = formation::check_collision(name, state_of(name).pose, slots_[i].spec->name,
                                                  slots_[i].state->pose, observers_[i].d());
        if (v) collisions_.add(k, t, v->robot_a, v->robot_b, v->l, v->limit);
      }
    }
  }

  /// Where robot `name` would be at t_k if every robot ahead of it were on
  /// the mission reference (its newest one at or before k, realtime).
  Pose ideal_of(const std::string& name, long k) const {
    if (name == scenario_.leader.name) {
      return leader_ideal_[static_cast<std::size_t>(
          std::min<long>(k, static_cast<long>(leader_ideal_.size()) - 1))];
    }
    const Slot& s = slots_[by_name_.at(name)];
    if (s.ideal.empty()) return s.spec->initial_pose;
    return s.ideal.back();
  }

  // Realtime ------------------------------------------------------------
  void on_tick() {
    if (finished_) return;
    const auto scheduled = run_started_ + period_ * k_;
    const auto now = Clock::now();
    if (now - scheduled > period_) {
      ++leader_overruns_;
      spdlog::debug("leader: tick {} is {:.3f} ms late", k_,
                    std::chrono::duration<double, std::milli>(now - scheduled).count());
    }
    // Replies to the previous tick that are not in by now missed their deadline.
    if (k_ > 0) {
      for (auto& s : slots_) {
        if (s.peer && !s.lost && s.sent.contains(k_ - 1) && s.replied_k < k_ - 1) ++late_replies_;
      }
    }
    if (k_ > steps_) {
      complete("run complete");
      return;
    }
    // A link can die without a word (a radio link that is out of range or
    // whose adapter is gone closes only after its supervision timeout).
    for (auto& s : slots_) {
      if (s.peer && !s.lost && now - s.heard > steady_duration(options_.reply_timeout)) {
        on_follower_lost(s, "no reply for " + format_number(options_.reply_timeout) + " s");
      }
    }
    compute_leader();
    leader_rows_.push_back(leader_row_);
    if (k_ < steps_) leader_model_.advance();
    const double t = scenario_.time(k_);
    for (std::size_t i : order_) {
      Slot& slot = slots_[i];
      if (!slot.peer || slot.lost) continue;
      ont::Step step;
      step.k = k_;
      step.t = t;
      step.robots = relay_for(slot);
      step.sent = wall_clock_seconds();
      Slot::Sent sent;
      for (const auto& r : step.robots) sent.leaders.push_back({r.pose, r.twist});
      sent.steady = Clock::now();
      sent.wall = step.sent;
      slot.sent[k_] = std::move(sent);
      while (!slot.sent.empty() && slot.sent.begin()->first < k_ - 256) {
        slot.sent.erase(slot.sent.begin());
      }
      send(slot, step, ont::step_reply_with(k_));
    }
    ++ticks_;
    ++k_;
    step_timer_.expires_at(run_started_ + period_ * k_);
    step_timer_.async_wait([this](const boost::system::error_code& ec) {
      if (!ec) on_tick();
    });
  }

  void on_realtime_reply(Slot& slot, const ont::StepReply& reply) {
    slot.heard = Clock::now();
    if (reply.status == ont::FollowerStatus::kBraking) {
      spdlog::warn("leader: {} reports braking to (0, 0) after step {}", slot.spec->name, reply.k);
      slot.state = formation::RobotState{reply.robot.pose, Twist{}};
      slot.state_k = std::max(slot.state_k, reply.k);
      return;
    }
    const auto it = slot.sent.find(reply.k);
    if (it == slot.sent.end() || reply.k <= slot.replied_k) return;
    const auto now = Clock::now();
    latency_.push_back(reply.sent - it->second.wall);
    round_trip_.push_back(std::chrono::duration<double>(now - it->second.steady).count());
    slot.replied_k = reply.k;
    slot.state = formation::RobotState{reply.robot.pose, reply.robot.twist};
    slot.state_k = reply.k;
    std::vector<Pose> given_ideal;
    for (const auto& name : slot.leaders) given_ideal.push_back(ideal_of(name, reply.k));
    FollowerModel& f = observers_[slot.index];
    f.observe(reply.k, reply.robot.pose, reply.robot.twist, it->second.leaders, reply.commanded);
    slot.ideal.push_back(f.ideal_pose(given_ideal));
    slot.rows.push_back(f.row(given_ideal));
    // Collisions against the robots as they were relayed for that step.
    for (std::size_t j = 0; j < slot.leaders.size(); ++j) {
      const auto v = formation::check_collision(slot.leaders[j], it->second.leaders[j].pose,
                                                slot.spec->name, reply.robot.pose, f.d());
      if (v) {
        collisions_.add(reply.k, scenario_.time(reply.k), v->robot_a, v->robot_b, v->l, v->limit);
      }
    }
    slot.sent.erase(slot.sent.begin(), std::next(it));
  }

  // ------------------------------------------------------------- sending
  template <typename C>
  void send(Slot& slot, const C& content, const std::string& reply_with) {
    if (!slot.peer) return;
    body_.clear();
    ont::encode(envelope_to(slot, reply_with, std::is_same_v<C, ont::Assignment>),
                ont::Content{content}, body_);
    hub_->send(*slot.peer, body_);
  }

  /// A content encoded beforehand (encode_content's text), to one follower.
  void send_encoded(Slot& slot, acl::Performative performative, std::string_view content_text,
                    const std::string& reply_with) {
    if (!slot.peer) return;
    body_.clear();
    ont::encode(envelope_to(slot, reply_with, false), performative, content_text, body_);
    hub_->send(*slot.peer, body_);
  }

  /// The envelope of a message to `slot`'s follower: its conversation with
  /// `reply_with`; :in-reply-to (its join) only on the agree.
  static ont::Envelope envelope_to(const Slot& slot, const std::string& reply_with,
                                   bool answers_join) {
    ont::Envelope e = slot.envelope;
    e.reply_with = reply_with;
    if (!answers_join) e.in_reply_to.clear();
    return e;
  }

  // ------------------------------------------------------------- progress
  void do_progress() {
    print_progress();
    progress_timer_.expires_after(std::chrono::milliseconds(250));
    progress_timer_.async_wait([this](const boost::system::error_code& ec) {
      if (!ec && !finished_) do_progress();
    });
  }

  void print_progress() {
    std::size_t connected = 0;
    for (const auto& s : slots_) connected += (s.peer && !s.lost) ? 1 : 0;
    const long k = std::min<long>(k_, steps_);  // k_ = steps + 1 once the last step is done
    if (options_.terminal_progress) {
      terminal_.update(
          {scenario_.time(k), scenario_.duration, k, steps_, connected, slots_.size()});
    }
    if (!options_.progress) return;
    std::printf("progress t=%.3f duration=%s k=%ld steps=%ld connected=%zu expected=%zu\n",
                scenario_.time(k), format_number(scenario_.duration).c_str(), k, steps_, connected,
                slots_.size());
    std::fflush(stdout);
  }

  // ------------------------------------------------------------ live view
  /// At the view's rate, while it asks: the newest recorded step of every
  /// robot (a timer on this io_context; the step code is not touched).
  void do_view() {
    if (options_.view->wants())
      options_.view->publish(view_snapshot(running_ ? "running" : "waiting"));
    view_timer_.expires_after(std::chrono::microseconds(1'000'000 / view::LiveView::kRateHz));
    view_timer_.async_wait([this](const boost::system::error_code& ec) {
      if (!ec && !finished_) do_view();
    });
  }

  view::ViewSnapshot view_snapshot(const char* phase) const {
    view::ViewSnapshot s;
    s.phase = phase;
    if (!leader_rows_.empty()) {
      s.k = leader_rows_.back().k;
      s.t = leader_rows_.back().t;
      s.robots.push_back(view_robot(scenario_.leader.name, leader_rows_.back(), "running"));
    } else {
      s.robots.push_back(
          {scenario_.leader.name, scenario_.leader.initial_pose, {}, {}, {}, {}, "running"});
    }
    for (const auto& slot : slots_) {
      const char* link = slot.lost ? "lost" : slot.peer ? "connected" : "waiting";
      if (!slot.rows.empty()) {
        s.robots.push_back(view_robot(slot.spec->name, slot.rows.back(), link));
      } else {
        s.robots.push_back({slot.spec->name, slot.spec->initial_pose, {}, {}, {}, {}, link});
      }
    }
    return s;
  }

  // --------------------------------------------------------------- ending
  void on_signal(int signo) {
    const char* name = signo == SIGINT ? "SIGINT" : "SIGTERM";
    fail(std::string(name) + " received at step " + std::to_string(k_) +
             "; the run ends with every completed step written",
         kExitInterrupted, ont::CancelReason::kShutdown);
  }

  void complete(const std::string& why) {
    spdlog::info("leader: {}: {} steps in {:.3f} s", why, k_,
                 std::chrono::duration<double>(Clock::now() - run_started_).count());
    end(kExitOk, ont::CancelReason::kRunComplete, why);
  }

  void fail(const std::string& why, int code, ont::CancelReason reason) {
    if (finished_) return;
    spdlog::error("leader: {}", why);
    error_ = why;
    end(code, reason, why);
  }

  void end(int code, ont::CancelReason reason, const std::string& why) {
    if (finished_) return;
    finished_ = true;
    exit_code_ = code;
    join_timer_.cancel();
    step_timer_.cancel();
    progress_timer_.cancel();
    view_timer_.cancel();
    if (options_.view) options_.view->publish(view_snapshot(code == kExitOk ? "done" : "failed"));
    signals_.cancel();
    handshakes_.clear();
    if (options_.progress || options_.terminal_progress) print_progress();
    terminal_.done();
    for (auto& s : slots_) {
      if (!s.peer) continue;
      ont::Envelope e = s.envelope;
      e.in_reply_to.clear();
      hub_->send_and_close(
          *s.peer, acl::encode_message(ont::make_message(e, ont::Cancellation{reason, why})));
    }
    write_outputs();
    if (hub_->joined() == 0) {
      asio::post(io_, [this] { shut_down(); });
      return;
    }
    // Give the cancels time to go out; a follower that does not close its
    // end is cut off after the linger.
    linger_timer_.expires_after(std::chrono::seconds(2));
    linger_timer_.async_wait([this](const boost::system::error_code& ec) {
      if (!ec) shut_down();
    });
  }

  void shut_down() {
    linger_timer_.cancel();
    hub_->stop();
  }

  void write_outputs() {
    if (options_.out.empty()) return;
    RunSummary summary;
    summary.scenario = scenario_.name;
    summary.dt = scenario_.dt;
    summary.duration = scenario_.duration;
    summary.steps = steps_;
    summary.clock = realtime_ ? "realtime" : "lockstep";
    summary.robots.push_back(summarize_robot(scenario_.leader.name,
                                             controller_name(scenario_.leader), leader_rows_,
                                             scenario_.leader.limits));
    for (const auto& s : slots_) {
      summary.robots.push_back(
          summarize_robot(s.spec->name, controller_name(*s.spec), s.rows, s.spec->limits));
    }
    summary.collisions = collisions_.records();
    nlohmann::json network = {{"listen", bound_},
                              {"followers", slots_.size()},
                              {"levels", max_level_},
                              {"completed_steps", leader_rows_.size()}};
    if (!error_.empty()) network["error"] = error_;
    nlohmann::json lost = nlohmann::json::array();
    for (const auto& s : slots_) {
      if (s.lost) lost.push_back(s.spec->name);
    }
    network["lost"] = lost;
    summary.extra["network"] = network;
    if (realtime_) {
      summary.extra["realtime"] = {
          {"rate_hz", scenario_.clock.rate_hz},
          {"stale_after", scenario_.clock.stale_after},
          {"ticks", ticks_},
          {"deadline_misses", leader_overruns_ + late_replies_},
          {"leader_overruns", leader_overruns_},
          {"late_replies", late_replies_},
          {"latency",
           {{"what", "follower's reply send time - leader's step send time (wall clocks) [s]"},
            {"count", latency_.size()},
            {"p50", percentile(latency_, 50)},
            {"p99", percentile(latency_, 99)},
            {"max", percentile(latency_, 100)}}},
          {"round_trip",
           {{"what", "step sent -> reply received on the leader's steady clock [s]"},
            {"count", round_trip_.size()},
            {"p50", percentile(round_trip_, 50)},
            {"p99", percentile(round_trip_, 99)},
            {"max", percentile(round_trip_, 100)}}}};
    }
    std::vector<RobotTrace> traces;
    traces.push_back({scenario_.leader.name, leader_rows_});
    for (const auto& s : slots_) traces.push_back({s.spec->name, s.rows});
    try {
      write_run_directory(options_.out, traces, summary);
      spdlog::info("leader: wrote {} steps of {} robots to {}", leader_rows_.size(), traces.size(),
                   options_.out.string());
    } catch (const std::exception& e) {
      spdlog::error("leader: {}", e.what());
      if (exit_code_ == kExitOk) exit_code_ = kExitRunFailed;
    }
  }

  std::string describe(const net::Peer& peer) const {
    return peer.name.empty() ? peer.address : peer.name + " (" + peer.address + ")";
  }

  asio::io_context& io_;
  const Scenario& scenario_;
  NetworkOptions options_;
  bool realtime_;
  long steps_;
  asio::signal_set signals_;
  asio::steady_timer join_timer_;
  asio::steady_timer step_timer_;
  asio::steady_timer progress_timer_;
  asio::steady_timer linger_timer_;
  asio::steady_timer view_timer_;
  TerminalProgress terminal_;
  std::unique_ptr<net::Hub> hub_;
  std::string bound_;
  acl::AgentIdentifier self_;

  std::vector<Slot> slots_;
  std::map<std::string, std::size_t> by_name_;
  std::vector<std::size_t> order_;
  std::vector<std::vector<std::size_t>> levels_;
  int max_level_ = 0;
  std::map<net::PeerId, std::unique_ptr<asio::steady_timer>> handshakes_;
  std::size_t joined_ = 0;

  LeaderModel leader_model_;
  /// One model per follower, fed the state each follower reports: its trace
  /// row and ideal pose come from the same code as simulate()'s.
  std::vector<FollowerModel> observers_;
  TraceRow leader_row_;
  formation::RobotState leader_state_;
  std::vector<Pose> leader_ideal_;  ///< desired pose per step
  std::vector<TraceRow> leader_rows_;
  CollisionLog collisions_;

  bool running_ = false;
  bool finished_ = false;
  int exit_code_ = kExitOk;
  std::string error_;
  std::int64_t k_ = 0;
  int level_ = 1;
  std::set<std::size_t> pending_;
  std::string step_text_;             ///< lockstep: the content of the step being sent
  std::string body_;                  ///< the frame body being sent
  Clock::time_point level_deadline_;  ///< lockstep: replies of the running level due by then
  bool reply_timer_armed_ = false;
  Clock::time_point run_started_;
  Clock::duration period_{};
  long ticks_ = 0;
  long leader_overruns_ = 0;
  long late_replies_ = 0;
  std::vector<double> latency_, round_trip_;
};

}  // namespace

int run_network(const Scenario& scenario, const NetworkOptions& options) {
  asio::io_context io;
  NetworkRun run(io, scenario, options);
  run.start();
  io.run();
  return run.exit_code();
}

}  // namespace piconet::leader
