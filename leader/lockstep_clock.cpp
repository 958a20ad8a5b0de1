#include "leader/lockstep_clock.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <boost/asio/post.hpp>
#include <cassert>
#include <utility>

#include "common/trace.hpp"
#include "net/timestamp.hpp"

namespace piconet::leader {

namespace ont = acl::ontology;
using nlohmann::json;

namespace {

ont::HandoverReason reason_of(const std::string& why) {
  if (why == "lost") return ont::HandoverReason::kLost;
  if (why == "silent") return ont::HandoverReason::kSilent;
  return ont::HandoverReason::kScheduled;
}

}  // namespace

LockstepClock::LockstepClock(const RunContext& context)
    : context_(context),
      leader_(first_leader(context.scenario, context.period)),
      followers_(context.scenario.followers.size()),
      state_(1 + context.scenario.followers.size()),
      reply_timer_(context.executor),
      period_(context.period) {
  const Scenario& scenario = context.scenario;
  for (const auto& f : scenario.followers) observers_.emplace_back(f, scenario.dt);
  const long first = period_ ? period_->first : 0;
  if (period_ || link::has_link_model(scenario)) {
    // A master's period runs the links' sequence also when they are ideal,
    // as simulate_leadership() does (every row has the link columns).
    links_.emplace(scenario);
    kept_.resize(state_.size());
    kept_from_.assign(state_.size(), first);
  }
  if (!period_) return;
  // simulate_leadership()'s start of a formation.
  k_ = first;
  for (std::size_t i = 0; i < observers_.size(); ++i) {
    observers_[i].restart(first, scenario.followers[i].initial_pose);
  }
  std::set<std::string> out;
  for (const auto& [name, pose] : period_->out) out.insert(name);
  watch_.emplace(period_->run, scenario, first, period_->after_handover, period_->schedule,
                 std::move(out));
  watch_->page(*links_);
  context.recorder.set_master(scenario.leader.name);
}

void LockstepClock::summarize(nlohmann::json& extra) const {
  if (!period_) {
    if (links_) extra["links"] = links_->summary();
    return;
  }
  // This period as simulate_leadership() lists it in leadership.masters,
  // and what it recorded, for the merge of the run's periods.
  const long end = period_->first + static_cast<long>(context_.recorder.leader_rows());
  json handovers = json::array();
  for (const auto& h : watch_->orphaned()) handovers.push_back(h.to_json());
  if (handover_) handovers.push_back(handover_->record.to_json());
  extra["leadership"] =
      period_section(*period_, context_.scenario, end,
                     link::has_link_model(context_.scenario) ? links_->summary() : json(nullptr),
                     handovers, watch_->skipped());
}

std::vector<TraceRow> LockstepClock::standing_rows(const std::string& robot) const {
  if (!period_) return {};
  return leadership::standing_rows(
      period_->run, period_->out.at(robot), period_->first,
      period_->first + static_cast<long>(context_.recorder.leader_rows()), watch_->master(),
      watch_->lost_from());
}

bool LockstepClock::leadership_before_step() {
  const long k = static_cast<long>(k_);
  const bool was_lost = watch_->lost_from().has_value();
  due_ = watch_->before_step(k);
  if (due_) {
    hand_over();
    return true;
  }
  if (!was_lost && watch_->lost_from()) {
    spdlog::warn(
        "leader: {} is lost at t = {} s (leadership.losses): it stands still and sends nothing",
        watch_->master(), format_number(context_.scenario.time(k)));
  }
  watch_->halted(k) ? leader_.halt() : leader_.resume();
  context_.recorder.set_master(watch_->master_at(k));
  return false;
}

void LockstepClock::leadership_after_step() {
  const long k = static_cast<long>(k_);
  const std::size_t orphaned = watch_->orphaned().size();
  due_ = watch_->after_step(k, *links_);
  if (watch_->orphaned().size() > orphaned) {
    spdlog::warn("leader: {} counts as {} after step {} and no one is left in line to take over",
                 watch_->master(), watch_->orphaned().back().why, k);
  }
}

void LockstepClock::hand_over() {
  const LeadershipSpec& spec = *period_->run.leadership;
  const Scenario& scenario = context_.scenario;
  const std::string& master = scenario.leader.name;
  const long k = static_cast<long>(k_);
  const leadership::Handover& due = due_->handover;
  const leadership::HandoverRecord& record = due_->record;
  // Every robot's state at t_k: the pose after step k - 1 with the input it
  // held, the same doubles as its own process has (a follower's observer
  // advanced as the follower advanced itself); a period that has run no
  // step yet hands over the poses it started from.
  const bool stepped = k > period_->first;
  ont::Handover h;
  h.k = k;
  h.to = spec.succession[due.successor].robot;
  h.why = reason_of(record.why);
  h.out.assign(due.out.begin(), due.out.end());
  h.robots.push_back({master, leader_.pose(), stepped ? state_[0].twist : Twist{}});
  for (std::size_t i = 0; i < observers_.size(); ++i) {
    FollowerModel at = observers_[i];
    if (stepped) at.advance();
    h.robots.push_back({at.name(), at.pose(), stepped ? at.twist() : Twist{}});
  }
  for (const auto& [name, pose] : period_->out) h.robots.push_back({name, pose, Twist{}});
  if (const auto f = context_.plan.follower(h.to)) {
    if (const auto& listen = context_.roster.listen(*f)) h.endpoint = *listen;
  }
  if (h.endpoint.empty()) {
    context_.end(kExitRunFailed, ont::CancelReason::kError,
                 h.to + " is to lead from step " + std::to_string(k) + " (" + record.why +
                     ") but joined without :listen: no one can take over (a robot of the line "
                     "of succession is started with follower --scenario FILE --listen URI)");
    return;
  }
  const std::string text = ont::encode_content(ont::Content{h});
  const std::string reply_with = "handover-" + std::to_string(k);
  for (std::size_t i = 0; i < followers_.size(); ++i) {
    context_.roster.send(i, acl::Performative::kInform, text, reply_with);
  }
  spdlog::info("leader: handover ({}) to {} at step {} (t = {} s): {} listens on {}", record.why,
               h.to, k, format_number(scenario.time(k)), h.to, h.endpoint);
  handover_ = HandoverOutcome{std::move(h), record, due.old_master_follows};
  context_.end(kExitOk, ont::CancelReason::kHandover,
               handover_->message.to + " leads from step " + std::to_string(k));
}

void LockstepClock::keep(std::size_t robot, const formation::RobotState& state) {
  kept_[robot].push_back(state);
  assert(kept_from_[robot] + static_cast<std::int64_t>(kept_[robot].size()) == k_ + 1);
}

void LockstepClock::forget_old_states() {
  std::vector<std::int64_t> needed(kept_.size(), k_ + 1);
  for (std::size_t i = 0; i < followers_.size(); ++i) {
    const auto& held = links_->use(i).held;
    for (std::size_t n = 0; n < held.size(); ++n) {
      const std::size_t robot = context_.plan.leader_robots[i][n];
      needed[robot] = std::min<std::int64_t>(needed[robot], std::max<long>(held[n], 0));
    }
  }
  for (std::size_t r = 0; r < kept_.size(); ++r) {
    while (kept_from_[r] < needed[r] && !kept_[r].empty()) {
      kept_[r].pop_front();
      ++kept_from_[r];
    }
  }
}

void LockstepClock::encode_linked_step(std::size_t i) {
  const link::LinkUse& use = links_->use(i);
  ont::Step step;
  step.k = k_;
  step.t = context_.scenario.time(static_cast<long>(k_));
  ont::StepLink link{use.action, {}};
  if (use.action != StaleAction::kWaiting) {
    const auto& robots = context_.plan.leader_robots[i];
    for (std::size_t n = 0; n < robots.size(); ++n) {
      const std::size_t r = robots[n];
      const std::int64_t held = use.held[n];
      assert(held >= kept_from_[r] &&
             held < kept_from_[r] + static_cast<std::int64_t>(kept_[r].size()));
      const formation::RobotState& s = kept_[r][static_cast<std::size_t>(held - kept_from_[r])];
      step.robots.push_back({context_.plan.leader_names[i][n], s.pose, s.twist});
      link.held.push_back(held);
    }
  }
  step.link = std::move(link);
  if (senses(context_.scenario.followers[i])) {
    // What its sensor sees: the true poses at t_k (PROTOCOL.md section 14).
    for (const std::size_t r : context_.plan.leader_robots[i]) step.seen.push_back(state_[r].pose);
  }
  step.sent = net::wall_clock_seconds();
  step_text_.clear();
  ont::encode_content(ont::Content{std::move(step)}, step_text_);
}

void LockstepClock::start() {
  boost::asio::post(context_.executor, [this] { start_step(); });
}

void LockstepClock::stop() {
  stopped_ = true;
  reply_timer_.cancel();
}

void LockstepClock::start_step() {
  if (stopped_) return;
  if (k_ > context_.scenario.steps()) {
    context_.end(kExitOk, ont::CancelReason::kRunComplete, "run complete");
    return;
  }
  if (period_ && leadership_before_step()) return;
  leader_.compute(static_cast<long>(k_));
  state_[0] = leader_.state();
  if (links_) {
    // Which step's state each follower holds at t_k: simulate()'s sequence,
    // with placeholders for the followers' states of this step.
    keep(0, state_[0]);
    const auto placeholder = [](std::size_t, const link::LinkUse&) {
      return formation::RobotState{};
    };
    if (period_ && watch_->lost_from() && static_cast<long>(k_) >= *watch_->lost_from()) {
      links_->starve(static_cast<long>(k_), placeholder);  // a lost master sends nothing
    } else {
      links_->step(static_cast<long>(k_), state_[0], placeholder);
    }
  }
  reply_with_ = ont::step_reply_with(k_);
  level_ = 1;
  send_level();
}

void LockstepClock::gather(std::size_t i) {
  given_.clear();
  for (const std::size_t robot : context_.plan.leader_robots[i]) given_.push_back(state_[robot]);
}

void LockstepClock::send_level() {
  const auto& levels = context_.plan.levels;
  while (level_ <= context_.plan.max_level && levels[static_cast<std::size_t>(level_)].empty()) {
    ++level_;
  }
  if (level_ > context_.plan.max_level) {
    complete_step();
    return;
  }
  // Followers of the same robots get the same step, so its content is
  // encoded once for all of them (:sent is when it was encoded): the
  // piconet's broadcast of the leader's state.
  const std::vector<std::size_t>* encoded_for = nullptr;
  for (const std::size_t i : levels[static_cast<std::size_t>(level_)]) {
    const auto& robots = context_.plan.leader_robots[i];
    if (links_) {
      encode_linked_step(i);
    } else if (!encoded_for || *encoded_for != robots) {
      ont::Step step;
      step.k = k_;
      step.t = context_.scenario.time(static_cast<long>(k_));
      for (std::size_t n = 0; n < robots.size(); ++n) {
        const formation::RobotState& s = state_[robots[n]];
        step.robots.push_back({context_.plan.leader_names[i][n], s.pose, s.twist});
      }
      step.sent = net::wall_clock_seconds();
      step_text_.clear();
      ont::encode_content(ont::Content{std::move(step)}, step_text_);
      encoded_for = &robots;
    }
    followers_[i].awaited = true;
    ++pending_;
    context_.roster.send(i, acl::Performative::kInform, step_text_, reply_with_);
  }
  level_deadline_ = Clock::now() + net::steady_duration(context_.reply_timeout);
  if (!reply_timer_armed_) arm_reply_timer();
  // The level is on its way: while its followers compute, the rows of the
  // step before are written (TraceFiles::hold_rows).
  context_.recorder.catch_up();
}

/// One timer for the whole run, not re-armed per level (that costs a
/// timerfd_settime and an aborted wait per step): when it fires before the
/// running level's deadline, it waits again until then.
void LockstepClock::arm_reply_timer() {
  reply_timer_armed_ = true;
  reply_timer_.expires_at(level_deadline_);
  reply_timer_.async_wait([this](const boost::system::error_code& ec) {
    reply_timer_armed_ = false;
    if (ec || stopped_) return;
    const auto now = Clock::now();
    if (pending_ == 0 || now < level_deadline_) {
      if (level_deadline_ <= now) {
        level_deadline_ = now + net::steady_duration(context_.reply_timeout);
      }
      arm_reply_timer();
      return;
    }
    std::string late;
    for (std::size_t i = 0; i < followers_.size(); ++i) {
      if (followers_[i].awaited) late += (late.empty() ? "" : ", ") + context_.roster.name(i);
    }
    context_.end(kExitRunFailed, ont::CancelReason::kPeerLost,
                 "no reply to step " + std::to_string(k_) + " within " +
                     format_number(context_.reply_timeout) + " s from " + late);
  });
}

void LockstepClock::on_reply(std::size_t i, const ont::StepReply& reply,
                             const ont::Envelope& envelope) {
  if (stopped_) return;
  Follower& f = followers_[i];
  // PROTOCOL.md section 7: only the state of the step awaited from i.
  const double t = context_.scenario.time(static_cast<long>(k_));
  std::string text;
  if (!f.awaited) {
    text = "state.k: got " + std::to_string(reply.k) + ", expected no state (step " +
           std::to_string(k_) + " awaits level " + std::to_string(level_) + ")";
  } else if (reply.k != k_) {
    text = "state.k: got " + std::to_string(reply.k) + ", expected " + std::to_string(k_);
  } else if (reply.t != t) {
    text = "state.t: got " + format_number(reply.t) + ", expected " + format_number(t);
  } else if (envelope.in_reply_to != reply_with_) {
    text = ":in-reply-to: got " + envelope.in_reply_to + ", expected " + reply_with_;
  } else if (reply.status != ont::FollowerStatus::kTracking) {
    text = "state.status: got " + std::string(ont::to_string(reply.status)) + ", expected tracking";
  }
  if (!text.empty()) {
    context_.roster.refuse_state(i, envelope.reply_with, text);
    return;
  }
  f.awaited = false;
  f.state = formation::RobotState{reply.robot.pose, reply.robot.twist};
  f.commanded = reply.commanded;
  state_[1 + i] = f.state;
  if (links_) keep(1 + i, f.state);
  if (--pending_ == 0) {
    ++level_;
    send_level();
  }
}

void LockstepClock::complete_step() {
  // Every follower's row of step k from what it reported: the same calls in
  // the same order as simulate(). (The leader's row too is recorded only
  // now, so that a run ended mid-step leaves every trace at the same step.)
  context_.recorder.record_leader(leader_);
  for (const std::size_t i : context_.plan.order) {
    gather(i);
    FollowerModel& model = observers_[i];
    const Follower& f = followers_[i];
    model.observe(static_cast<long>(k_), f.state.pose, f.state.twist, given_, f.commanded);
    if (links_) {
      const link::LinkUse& use = links_->use(i);
      context_.recorder.record_follower(i, model, given_,
                                        LinkColumns{use.age, stale_action_name(use.action)});
    } else {
      context_.recorder.record_follower(i, model, given_);
    }
  }
  if (links_) forget_old_states();
  if (period_) leadership_after_step();
  if (k_ < context_.scenario.steps()) leader_.advance();
  ++k_;
  if (due_) {
    hand_over();
    return;
  }
  // The next step starts from the executor, not from this call stack.
  boost::asio::post(context_.executor, [this] { start_step(); });
}

void LockstepClock::on_lost(std::size_t i, const std::string& why) {
  if (stopped_) return;
  context_.end(kExitRunFailed, ont::CancelReason::kPeerLost,
               "follower " + context_.roster.name(i) + " lost at step " + std::to_string(k_) +
                   " (" + why + "); the run ends with every robot's trace complete up to step " +
                   std::to_string(k_ - 1));
}

}  // namespace piconet::leader
