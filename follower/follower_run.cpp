#include "follower/follower_run.hpp"

#include <spdlog/spdlog.h>

#include <boost/asio/io_context.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/signal_set.hpp>
#include <csignal>
#include <exception>
#include <fstream>
#include <stdexcept>

#include <algorithm>

#include "common/scenario.hpp"
#include "common/trace.hpp"
#include "net/process_cpu.hpp"
#include "net/timestamp.hpp"

namespace piconet::follower {

namespace ont = acl::ontology;
using Clock = std::chrono::steady_clock;

namespace {

bool same_pose(const Pose& a, const Pose& b) {
  return a.x == b.x && a.y == b.y && a.theta == b.theta;
}

std::string pose_text(const Pose& p) {
  return "(" + format_number(p.x) + ", " + format_number(p.y) + ", " + format_number(p.theta) + ")";
}

}  // namespace

FollowerRun::FollowerRun(const boost::asio::any_io_executor& executor, Options options,
                         LeaderLink& link, std::function<void()> on_finished, Takeover takeover)
    : executor_(executor),
      options_(std::move(options)),
      link_(link),
      on_finished_(std::move(on_finished)),
      silence_timer_(executor),
      stale_timer_(executor),
      flush_timer_(executor),
      retry_timer_(executor),
      takeover_(std::move(takeover)),
      master_timer_(executor) {}

bool FollowerRun::watches_master() const {
  return step_ && step_->realtime() && step_->assignment().succession.has_value();
}

void FollowerRun::arm_master_timer() {
  const double lost_after = step_->assignment().succession->lost_after;
  const auto due = handing_over_ ? attempt_due_ : last_heard_ + net::steady_duration(lost_after);
  master_timer_.expires_at(due);
  master_timer_.async_wait([this](const boost::system::error_code& ec) {
    if (ec || finished_) return;
    const double lost_after = step_->assignment().succession->lost_after;
    if (handing_over_) {
      if (Clock::now() < attempt_due_) return arm_master_timer();
      return master_lost(trying_ + " sent no agree within " +
                         format_number(step_->assignment().succession->deadline) + " s");
    }
    if (Clock::now() < last_heard_ + net::steady_duration(lost_after)) return arm_master_timer();
    master_lost("nothing heard from the master " + master_ + " for " + format_number(lost_after) +
                " s");
  });
}

void FollowerRun::master_lost(const std::string& why) {
  if (finished_) return;
  const std::string lost = handing_over_ ? trying_ : master_;
  lost_masters_.insert(lost);
  spdlog::warn("{}: {} is lost ({})", options_.name, lost, why);
  stream_rows();
  try_next_candidate();
}

void FollowerRun::try_next_candidate() {
  const ont::Succession& s = *step_->assignment().succession;
  const std::string& self = options_.name;
  for (const std::string& c : s.line) {
    if (lost_masters_.contains(c)) continue;
    if (c == self) {
      if (!takeover_.take_over) continue;  // not started as a candidate
      // Every robot before it in the line is lost: it takes over from its
      // next step, from where it is (PROTOCOL.md section 15).
      ont::Handover h;
      h.k = step_->next_k();
      h.to = self;
      h.why = ont::HandoverReason::kLost;
      h.robots.push_back({self, step_->pose(), Twist{}});
      if (master_state_) h.robots.push_back(*master_state_);
      for (const auto& m : lost_masters_) h.out.push_back(m);
      spdlog::warn("{}: takes over as master (every robot before it in the line is lost)", self);
      handing_over_ = false;
      rejoining_ = false;
      takeover_.take_over(h);  // before finish(): the owner knows its role goes on
      finish(kExitOk, "");
      return;
    }
    const std::string* endpoint = s.endpoint_of(c);
    if (!endpoint) {
      lost_masters_.insert(c);  // it gave no endpoint: it can not lead
      continue;
    }
    try {
      link_.redirect(*endpoint);
    } catch (const std::exception& e) {
      spdlog::warn("{}: {}'s endpoint {}: {}", self, c, *endpoint, e.what());
      lost_masters_.insert(c);
      continue;
    }
    trying_ = c;
    handing_over_ = true;
    rejoining_ = false;
    retry_timer_.cancel();
    ++handovers_;
    attempt_due_ = Clock::now() + net::steady_duration(s.deadline);
    spdlog::warn("{}: joining {}, next in the line of succession, at {}", self, c, *endpoint);
    arm_master_timer();
    boost::asio::post(executor_, [this] {
      if (!finished_) link_.reconnect();
    });
    return;
  }
  finish(kExitLeaderLost,
         "the master is lost and no one left in the line of succession can take over");
}

bool FollowerRun::take_new_master_agree(const ont::Received& received, const ont::Assignment& a,
                                        const std::string& master, std::int64_t first) {
  const ont::Assignment& old = step_->assignment();
  std::string bad;
  try {
    FollowerStep check(options_.name, a, first);
  } catch (const std::exception& e) {
    bad = e.what();
  }
  if (bad.empty()) {
    if (received.envelope.sender.name != master) {
      bad = ":sender: got " + received.envelope.sender.name + ", expected " + master;
    } else if (a.dt != old.dt || a.steps != old.steps || a.clock.mode != old.clock.mode) {
      bad = "agree.dt/steps/clock: not the run it joined first";
    } else if (!a.succession || a.succession->digest != old.succession->digest) {
      bad = "agree.succession: not the run's";
    } else if (!same_pose(a.follower.initial_pose, step_->pose())) {
      bad = "agree.initial-pose: got " + pose_text(a.follower.initial_pose) +
            ", expected its pose at the handover " + pose_text(step_->pose());
    }
  }
  if (!bad.empty()) {
    finish(kExitLeaderLost, "the new master's agree is not acceptable: " + bad,
           ont::Cancellation{ont::CancelReason::kError, bad});
    return false;
  }
  stream_rows();
  step_.reset();
  step_.emplace(options_.name, a, first);
  return true;
}

void FollowerRun::on_candidate_agree(const ont::Received& received, const ont::Assignment& a) {
  if (!take_new_master_agree(received, a, trying_, step_->next_k())) return;
  handing_over_ = false;
  master_ = trying_;
  master_state_.reset();
  link_.set_leader(received.envelope.sender);
  spdlog::warn("{}: joined the new master {}: {} law following {}", options_.name, master_,
               controller_name(a.follower), leaders_of(a.follower).front());
  arm_master_timer();
}

void FollowerRun::start() {
  if (!options_.out.empty()) check_writable_directory(options_.out);
  if (options_.join_pose) handover_due_ = Clock::now() + options_.handover_deadline;
  link_.start({
      .connected =
          [this] {
            if (finished_) return;
            ont::Join join{options_.name, ont::kProtocolVersion, std::nullopt, options_.listen};
            if (rejoining_ || handing_over_) {
              // A robot that knows where it is says so (PROTOCOL.md sections
              // 5 and 15).
              join.pose = step_->pose();
              spdlog::info("{}: asking to join {} at its pose", options_.name,
                           handing_over_ ? "the new master" : "again");
            } else if (options_.join_pose && !step_) {
              join.pose = options_.join_pose;
              spdlog::info("{}: asking to join the new master at its pose {}", options_.name,
                           pose_text(*options_.join_pose));
              last_heard_ = Clock::now();
              arm_silence_timer();
            } else {
              spdlog::info("{}: asking to join", options_.name);
              last_heard_ = Clock::now();
              arm_silence_timer();
            }
            link_.send(join, ont::join_reply_with(options_.name), "");
          },
      .unreachable =
          [this](const std::string& why) {
            if (rejoining_) return retry(why);
            if (handing_over_ && step_->realtime()) return master_lost(why);
            if (handing_over_ || (options_.join_pose && !step_)) {
              // The new master listens from before it joined; until the
              // deadline a failure is tried again.
              if (Clock::now() < handover_due_) return retry(why);
              return finish(
                  kExitConnect,
                  why + " (the new master, for " +
                      format_number(
                          std::chrono::duration<double>(options_.handover_deadline).count()) +
                      " s)");
            }
            finish(kExitConnect, why);
          },
      .received = [this](ont::Received r) { on_received(std::move(r)); },
      .ended = [this](const std::string& why, bool refused) { on_link_ended(why, refused); },
  });
}

void FollowerRun::on_link_ended(const std::string& why, bool refused) {
  if (finished_) return;
  // Lockstep cannot make a step good; a frame that failed authentication is
  // not a leader to go back to; before the agree there is nothing to resume.
  if (handing_over_ && step_->realtime() && !refused) return master_lost(why);
  if (handing_over_ && !refused && Clock::now() < handover_due_) return retry(why);
  if (refused || !step_ || !step_->realtime()) return finish(kExitLeaderLost, why);
  if (!rejoining_) {
    rejoining_ = true;
    backoff_ = kFirstRetry;
    spdlog::warn("{}: {}; driving on under its own model and connecting again for up to {} s",
                 options_.name, why,
                 format_number(std::chrono::duration<double>(options_.leader_timeout).count()));
  }
  retry(why);
}

void FollowerRun::retry(const std::string& why) {
  if (finished_) return;
  spdlog::debug("{}: {}; next attempt in {} ms", options_.name, why, backoff_.count());
  retry_timer_.expires_after(backoff_);
  backoff_ = std::min(backoff_ * 2, kMaxRetry);
  retry_timer_.async_wait([this](const boost::system::error_code& ec) {
    if (!ec && !finished_) link_.reconnect();
  });
}

void FollowerRun::on_received(ont::Received received) {
  if (finished_) return;
  if (rejoining_ && std::holds_alternative<ont::Refusal>(received.content) &&
      std::get<ont::Refusal>(received.content).reason == ont::RefuseReason::kDuplicateRobot) {
    // The leader has not yet seen the old connection end: try again.
    const auto& refusal = std::get<ont::Refusal>(received.content);
    return retry("refused again: " + refusal.text);
  }
  if ((rejoining_ || handing_over_) && !std::holds_alternative<ont::Assignment>(received.content) &&
      !std::holds_alternative<ont::Refusal>(received.content)) {
    return;  // nothing counts before the new agree
  }
  last_heard_ = Clock::now();
  if (auto* step = std::get_if<ont::Step>(&received.content)) {
    if (handover_) {
      unexpected(received, "a step after the handover");
      return;
    }
    on_step(received, std::move(*step));
  } else if (auto* h = std::get_if<ont::Handover>(&received.content)) {
    on_handover(received, std::move(*h));
  } else if (const auto* a = std::get_if<ont::Assignment>(&received.content)) {
    if (handing_over_ && step_->realtime()) return on_candidate_agree(received, *a);
    if (handing_over_) return on_handover_agree(received, *a);
    on_assignment(received, *a);
  } else if (const auto* refusal = std::get_if<ont::Refusal>(&received.content)) {
    finish(kExitRefused, "the leader refused to let '" + options_.name +
                             "' join: " + std::string(ont::to_string(refusal->reason)) +
                             (refusal->text.empty() ? "" : ": " + refusal->text));
  } else if (const auto* c = std::get_if<ont::Cancellation>(&received.content)) {
    if (c->reason == ont::CancelReason::kHandover) {
      if (handover_) return follow_handover();
      finish(kExitLeaderLost, "the leader ended the run for a handover it did not send",
             ont::Cancellation{ont::CancelReason::kError, "cancel handover without a handover"});
      return;
    }
    const std::string why =
        std::string(ont::to_string(c->reason)) + (c->text.empty() ? "" : ": " + c->text);
    const std::size_t rows = step_ ? step_->rows_recorded() : 0;
    if (c->reason == ont::CancelReason::kRunComplete) {
      // scripts/bench adds this CPU (from the agree to the cancel) to the leader's.
      spdlog::info("{}: the leader ended the run ({}) after {} steps, CPU {:.6f} s", options_.name,
                   why, rows, net::process_cpu_seconds() - cpu_at_agree_);
    } else {
      spdlog::warn("{}: the leader ended the run early ({}) after {} steps", options_.name, why,
                   rows);
    }
    finish(kExitOk, "");
  } else if (const auto* nu = std::get_if<ont::NotUnderstood>(&received.content)) {
    finish(kExitLeaderLost, "the leader did not understand us: " +
                                std::string(ont::to_string(nu->reason)) + ": " + nu->text);
  } else {
    unexpected(received, "this content");
  }
}

void FollowerRun::on_assignment(const ont::Received& received, const ont::Assignment& a) {
  if (step_ && rejoining_) {
    // The new agree: the same run (its rules, dt, steps, clock); the robot
    // goes on from its own pose, which it sent.
    const ont::Assignment& old = step_->assignment();
    std::string bad;
    try {
      FollowerStep check(options_.name, a);
    } catch (const std::exception& e) {
      bad = e.what();
    }
    if (bad.empty() && (a.dt != old.dt || a.steps != old.steps || a.clock.mode != old.clock.mode)) {
      bad = "agree.dt/steps/clock: not the run it joined first";
    }
    if (!bad.empty()) {
      finish(kExitLeaderLost, "the leader's new agree is not acceptable: " + bad,
             ont::Cancellation{ont::CancelReason::kError, bad});
      return;
    }
    rejoining_ = false;
    ++rejoins_;
    link_.set_leader(received.envelope.sender);
    spdlog::warn("{}: joined again at step {} (rejoin {})", options_.name, step_->next_k(),
                 rejoins_);
    return;
  }
  if (step_) {
    unexpected(received, "a second agree");
    return;
  }
  std::string bad;
  if (a.succession && !takeover_.digest.empty() && a.succession->digest != takeover_.digest) {
    bad = "agree.succession.digest: not the scenario this candidate was started with";
  } else if (options_.join_pose && !same_pose(a.follower.initial_pose, *options_.join_pose)) {
    bad = "agree.initial-pose: got " + pose_text(a.follower.initial_pose) +
          ", expected its pose at the handover " + pose_text(*options_.join_pose);
  }
  if (!bad.empty()) {
    finish(kExitLeaderLost, "the leader's agree is not acceptable: " + bad,
           ont::Cancellation{ont::CancelReason::kError, bad});
    return;
  }
  if (a.succession) {
    options_.handover_deadline =
        std::chrono::milliseconds(static_cast<long>(a.succession->deadline * 1e3));
  }
  try {
    if (options_.join_pose) {
      step_.emplace(options_.name, a, options_.first_step);
    } else {
      step_.emplace(options_.name, a);
    }
  } catch (const std::exception& e) {
    // A leader whose parameters break the rules of a scenario file is not
    // followed (PROTOCOL.md section 4): the follower leaves, saying why.
    finish(kExitLeaderLost, std::string("the leader's agree is not acceptable: ") + e.what(),
           ont::Cancellation{ont::CancelReason::kError, e.what()});
    return;
  }
  if (!options_.out.empty()) {
    try {
      trace_ = std::make_unique<TraceStream>(
          trace_file(options_.out, options_.name, options_.trace_format), false,
          options_.trace_format);
    } catch (const std::exception& e) {
      finish(kExitError, e.what(), ont::Cancellation{ont::CancelReason::kError, e.what()});
      return;
    }
    do_flush();
  }
  link_.set_leader(received.envelope.sender);
  cpu_at_agree_ = net::process_cpu_seconds();
  if (watches_master()) {
    master_ = received.envelope.sender.name;
    arm_master_timer();
  }
  spdlog::info("{}: joined: {} law following {}, dt {} s, {} steps, {} clock", options_.name,
               controller_name(a.follower), leaders_of(a.follower).front(), a.dt, a.steps,
               step_->realtime() ? "realtime" : "lockstep");
}

void FollowerRun::on_step(const ont::Received& received, ont::Step step) {
  if (!step_) {
    unexpected(received, "a step before the agree");
    return;
  }
  if (braking_) {
    braking_ = false;
    spdlog::info("{}: commands again at step {}; tracking", options_.name, step.k);
  }
  if (!master_.empty()) {
    for (const auto& r : step.robots) {
      if (r.name == master_) master_state_ = r;
    }
  }
  if (!step_->realtime()) {
    try {
      link_.send(step_->lockstep(step), "", received.envelope.reply_with);
      stream_rows();
    } catch (const StepError& e) {
      cannot_act(e);
    }
    return;
  }
  pending_ = std::make_pair(received.envelope.reply_with, std::move(step));
  if (!act_posted_) {
    act_posted_ = true;
    boost::asio::post(executor_, [this] { act_realtime(); });
  }
  arm_stale_timer();
}

void FollowerRun::on_handover(const ont::Received& received, ont::Handover h) {
  if (!step_) {
    unexpected(received, "a handover before the agree");
    return;
  }
  // Every field checked before anything is acted on (PROTOCOL.md section 15):
  // only the master of this session hands over, to a robot of the agree's
  // line, at the next step, knowing where this robot is.
  const auto& succession = step_->assignment().succession;
  const std::string& self = options_.name;
  const std::string& master = received.envelope.sender.name;
  std::string bad;
  if (step_->realtime() && succession && h.to == master && master == master_ &&
      h.why == ont::HandoverReason::kLost) {
    // Realtime: the new master says how it took over from the silent one
    // (the poses it gathered), so that every candidate follows the
    // formation it leads (PROTOCOL.md section 15).
    if (takeover_.told) bad = takeover_.told(h, master);
    if (!bad.empty()) {
      finish(kExitLeaderLost, "the new master's handover can not be followed: " + bad,
             ont::Cancellation{ont::CancelReason::kError, bad});
    }
    return;
  }
  const auto in = [](const std::vector<std::string>& names, const std::string& name) {
    return std::find(names.begin(), names.end(), name) != names.end();
  };
  if (!succession) {
    bad = "handover: this run has no leadership (its agree has no :succession)";
  } else if (handover_) {
    bad = "handover: a second one before the cancel of the first";
  } else if (h.k != step_->next_k()) {
    bad = "handover.k: got " + std::to_string(h.k) + ", expected " +
          std::to_string(step_->next_k()) + " (the next step)";
  } else if (!in(succession->line, h.to)) {
    bad = "handover.to: " + h.to + " is not in the line of succession";
  } else if (h.to == master) {
    bad = "handover.to: " + h.to + " is the master itself";
  } else if (h.to == self && !takeover_.take_over) {
    bad = "handover.to: " + self +
          " is this robot, which was not started as a candidate (follower --scenario FILE "
          "--listen URI)";
  } else if (in(h.out, h.to)) {
    bad = "handover.out: names " + h.to + ", the new master";
  } else if (h.to != self && !in(h.out, self) && succession->endpoint_of(h.to) == nullptr) {
    bad = "handover.to: the agree gave no endpoint of " + h.to;
  } else if (h.to != self && !in(h.out, self) && *succession->endpoint_of(h.to) != h.endpoint) {
    // The endpoint is the agree's, never one the handover names (PROTOCOL.md
    // section 15): a frame that could redirect the formation anywhere is not
    // followed, whoever sealed it.
    bad = "handover.endpoint: " + h.endpoint + ", but the agree gave " + h.to + "'s as " +
          *succession->endpoint_of(h.to);
  } else {
    const auto it = std::find_if(h.robots.begin(), h.robots.end(),
                                 [&](const ont::RobotReport& r) { return r.name == self; });
    if (it == h.robots.end()) {
      bad = "handover.robots: no state of " + self;
    } else if (!same_pose(it->pose, step_->pose())) {
      bad = "handover.robots[" + std::to_string(it - h.robots.begin()) + "]: " + self + " at " +
            pose_text(it->pose) + ", but it is at " + pose_text(step_->pose());
    }
  }
  if (bad.empty() && h.to != self && !in(h.out, self)) {
    try {
      (void)net::Endpoint::parse(h.endpoint);
    } catch (const net::EndpointError& e) {
      bad = std::string("handover.endpoint: ") + e.what();
    }
  }
  if (bad.empty() && takeover_.told) bad = takeover_.told(h, master);
  if (!bad.empty()) {
    finish(kExitLeaderLost, "the master's handover can not be followed: " + bad,
           ont::Cancellation{ont::CancelReason::kError, bad});
    return;
  }
  spdlog::info("{}: {} hands over to {} at step {} ({})", self, master, h.to, h.k,
               ont::to_string(h.why));
  handover_ = std::move(h);
}

void FollowerRun::follow_handover() {
  const ont::Handover h = *handover_;
  const std::string& self = options_.name;
  stream_rows();
  if (std::find(h.out.begin(), h.out.end(), self) != h.out.end()) {
    spdlog::info("{}: out of the formation from step {} ({} leads); it stands still", self, h.k,
                 h.to);
    finish(kExitOk, "");
    return;
  }
  if (h.to == self) {
    spdlog::info("{}: takes over as master at step {}", self, h.k);
    takeover_.take_over(h);  // before finish(): the owner knows its role goes on
    finish(kExitOk, "");
    return;
  }
  handing_over_ = true;
  ++handovers_;
  handover_due_ = Clock::now() + options_.handover_deadline;
  backoff_ = kFirstRetry;
  link_.redirect(h.endpoint);  // checked in on_handover()
  spdlog::info("{}: joining the new master {} at {}", self, h.to, h.endpoint);
  // Not from inside the old session's frame handler.
  boost::asio::post(executor_, [this] {
    if (!finished_) link_.reconnect();
  });
}

void FollowerRun::on_handover_agree(const ont::Received& received, const ont::Assignment& a) {
  if (!take_new_master_agree(received, a, handover_->to, handover_->k)) return;
  handing_over_ = false;
  handover_.reset();
  link_.set_leader(received.envelope.sender);
  spdlog::info("{}: joined the new master {} at step {}: {} law following {}", options_.name,
               received.envelope.sender.name, step_->next_k(), controller_name(a.follower),
               leaders_of(a.follower).front());
}

void FollowerRun::act_realtime() {
  act_posted_ = false;
  if (finished_ || !pending_) return;
  auto [reply_with, newest] = std::move(*pending_);
  pending_.reset();
  try {
    if (auto reply = step_->realtime(newest)) link_.send(*reply, "", reply_with);
    stream_rows();
  } catch (const StepError& e) {
    cannot_act(e);
  }
}

void FollowerRun::cannot_act(const StepError& e) {
  // The law gave what the robot cannot apply: it has braked; in realtime it
  // says so as after stale-after (PROTOCOL.md section 5).
  if (dynamic_cast<const LawError*>(&e) && step_->realtime()) link_.send(step_->brake(), "", "");
  // The step is not acted on; the follower leaves, saying why.
  finish(kExitLeaderLost, e.what(), ont::Cancellation{ont::CancelReason::kError, e.what()});
}

void FollowerRun::unexpected(const ont::Received& received, const std::string& what) {
  spdlog::warn("{}: {} from {} has no place here; answering not-understood", options_.name, what,
               received.envelope.sender.name);
  link_.send(ont::NotUnderstood{ont::NotUnderstoodReason::kUnexpected, what + " has no place here"},
             "", received.envelope.reply_with);
}

void FollowerRun::arm_stale_timer() {
  stale_timer_.expires_after(net::steady_duration(step_->assignment().clock.stale_after));
  stale_timer_.async_wait([this](const boost::system::error_code& ec) {
    if (ec || finished_ || braking_) return;
    braking_ = true;
    const ont::StepReply reply = step_->brake();
    spdlog::warn("{}: no command for {} s after step {}: braking to (0, 0)", options_.name,
                 step_->assignment().clock.stale_after, reply.k);
    link_.send(reply, "", "");
  });
}

/// One timer for the whole run, not re-armed per frame (that costs a
/// timerfd_settime and an aborted wait per step): when it fires, it waits
/// again until the deadline counted from the newest frame.
void FollowerRun::arm_silence_timer() {
  silence_timer_.expires_at(last_heard_ + options_.leader_timeout);
  silence_timer_.async_wait([this](const boost::system::error_code& ec) {
    if (ec || finished_) return;
    if (Clock::now() < last_heard_ + options_.leader_timeout) return arm_silence_timer();
    finish(kExitLeaderLost,
           "the leader has been silent for " +
               format_number(std::chrono::duration<double>(options_.leader_timeout).count()) +
               " s; giving up");
  });
}

void FollowerRun::interrupt(int signo) {
  if (finished_) return;
  const char* name = signo == SIGINT ? "SIGINT" : "SIGTERM";
  spdlog::warn("{}: {} received: leaving the formation", options_.name, name);
  finish(kExitInterrupted, "",
         ont::Cancellation{ont::CancelReason::kShutdown, std::string(name) + " received"});
}

void FollowerRun::finish(int code, const std::string& why, std::optional<ont::Cancellation> leave) {
  if (finished_) return;
  finished_ = true;
  exit_code_ = code;
  silence_timer_.cancel();
  master_timer_.cancel();
  stale_timer_.cancel();
  flush_timer_.cancel();
  retry_timer_.cancel();
  close_trace();
  // The reason is the last line the follower writes.
  if (!why.empty()) spdlog::error("{}: {}", options_.name, why);
  // A cancel goes out before the link closes (only once the follower is in
  // the formation: before its agree it has nothing to leave).
  if (leave && (step_ || code == kExitLeaderLost)) {
    link_.send_and_close(*leave);
  } else {
    link_.stop();
  }
  if (on_finished_) on_finished_();
}

void FollowerRun::stream_rows() {
  if (!step_) return;
  if (trace_) {
    for (const TraceRow& row : step_->rows()) trace_->append(row);
    streamed_ += step_->rows().size();
  }
  step_->forget_rows();  // streamed (or no trace asked for): not kept
}

void FollowerRun::do_flush() {
  if (trace_) {
    try {
      trace_->flush();
    } catch (const std::exception& e) {
      finish(kExitError, e.what(), ont::Cancellation{ont::CancelReason::kError, e.what()});
      return;
    }
  }
  flush_timer_.expires_after(std::chrono::milliseconds(500));
  flush_timer_.async_wait([this](const boost::system::error_code& ec) {
    if (!ec && !finished_) do_flush();
  });
}

void FollowerRun::close_trace() {
  if (!trace_) return;
  try {
    stream_rows();
    auto trace = std::move(trace_);
    trace->close();
    spdlog::info("{}: wrote {} rows to {}", options_.name, streamed_, trace->path().string());
  } catch (const std::exception& e) {
    spdlog::error("{}: {}", options_.name, e.what());
    if (exit_code_ == kExitOk) exit_code_ = kExitError;
  }
}

int run(const Options& options) {
  boost::asio::io_context io;
  SessionLink link(io.get_executor(),
                   {options.name, options.connect, options.adapter, options.connect_timeout,
                    options.link, options.encoding, options.keys});
  boost::asio::signal_set signals(io, SIGINT, SIGTERM);
  FollowerRun follower(io.get_executor(), options, link, [&] { signals.cancel(); });
  signals.async_wait([&](const boost::system::error_code& ec, int signo) {
    if (!ec) follower.interrupt(signo);
  });
  follower.start();
  io.run();
  return follower.exit_code();
}

}  // namespace piconet::follower
