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

/// No successor.
constexpr std::size_t kNone = static_cast<std::size_t>(-1);

LeaderModel first_leader(const RunContext& context) {
  if (context.period) {
    return LeaderModel(context.scenario.leader, context.scenario.dt, context.period->first);
  }
  return LeaderModel(context.scenario.leader, context.scenario.dt);
}

ont::HandoverReason reason_of(const std::string& why) {
  if (why == "lost") return ont::HandoverReason::kLost;
  if (why == "silent") return ont::HandoverReason::kSilent;
  return ont::HandoverReason::kScheduled;
}

}  // namespace

LockstepClock::LockstepClock(const RunContext& context)
    : context_(context),
      leader_(first_leader(context)),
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
  const LeadershipSpec& spec = *period_->run.leadership;
  schedule_ = period_->schedule;
  const double t0 = scenario.time(first);
  const std::size_t n = scenario.followers.size();
  connected_.assign(n, t0);
  if (period_->after_handover) {
    // The new master pages its robots one after the other.
    for (std::size_t i = 0; i < n; ++i) {
      connected_[i] += static_cast<double>(i + 1) * spec.page_time;
      if (spec.page_time > 0.0) links_->connect_from(i, connected_[i]);
    }
  }
  heard_ = connected_;
  held_before_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    held_before_[i].assign(leaders_of(scenario.followers[i]).size(), -1);
  }
  wait_ = period_->after_handover ? leadership::wait_of(spec, scenario) : 0.0;
  moves_from_ = t0 + wait_;
  if (wait_ > 0.0) leader_.halt();
  formation_.insert(scenario.leader.name);
  for (const auto& f : scenario.followers) formation_.insert(f.name);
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
  for (const auto& h : orphan_records_) handovers.push_back(h.to_json());
  if (handover_) handovers.push_back(handover_->record.to_json());
  extra["leadership"] =
      period_section(*period_, context_.scenario, end,
                     link::has_link_model(context_.scenario) ? links_->summary() : json(nullptr),
                     handovers, skipped_);
}

std::vector<TraceRow> LockstepClock::standing_rows(const std::string& robot) const {
  if (!period_) return {};
  return leader::standing_rows(*period_, robot, context_.scenario.leader.name,
                               period_->first + static_cast<long>(context_.recorder.leader_rows()),
                               lost_from_);
}

bool LockstepClock::leadership_before_step() {
  const LeadershipSpec& spec = *period_->run.leadership;
  const std::string& master = context_.scenario.leader.name;
  const long k = static_cast<long>(k_);
  const double t = context_.scenario.time(k);
  for (; schedule_.next_loss < spec.losses.size() && spec.losses[schedule_.next_loss] <= t;
       ++schedule_.next_loss) {
    if (lost_from_) continue;  // a loss while the master is lost already finds no master
    lost_from_ = k;
    lost_at_ = spec.losses[schedule_.next_loss];
    leader_.halt();
    context_.recorder.set_master(leadership::kNoMaster);
    spdlog::warn(
        "leader: {} is lost at t = {} s (leadership.losses): it stands still and sends nothing",
        master, format_number(t));
  }
  for (; schedule_.next_change < spec.changes.size() && spec.changes[schedule_.next_change].t <= t;
       ++schedule_.next_change) {
    const LeadershipChange& change = spec.changes[schedule_.next_change];
    const bool already = change.to == master;
    const std::size_t j =
        lost_from_ || already
            ? kNone
            : leadership::next_in_line(spec, master, change.to, formation_).value_or(kNone);
    if (j == kNone) {
      skipped_.push_back({{"t", change.t},
                          {"to", change.to.empty() ? json(nullptr) : json(change.to)},
                          {"why", lost_from_ ? "the master is lost"
                                  : already  ? "already the master"
                                             : "no one left in line"}});
      continue;
    }
    Due due;
    due.successor = j;
    due.old_master_follows = spec.old_master == LeadershipSpec::OldMaster::kFollow;
    for (const auto& [name, pose] : period_->out) due.out.insert(name);
    if (!due.old_master_follows) due.out.insert(master);
    due.record = {t, k, master, spec.succession[j].robot, "scheduled", {}, {}};
    due_ = std::move(due);
    ++schedule_.next_change;
    hand_over();
    return true;
  }
  if (wait_ > 0.0 && !lost_from_ && t >= moves_from_) leader_.resume();
  return false;
}

void LockstepClock::leadership_after_step() {
  // The silence check: no follower has received anything new from the
  // master (a newer state of some robot it follows) for longer than
  // lost_after, counted from when it arrived, not from its age. A robot the
  // new master has not paged yet does not count.
  const LeadershipSpec& spec = *period_->run.leadership;
  const Scenario& scenario = context_.scenario;
  const std::string& master = scenario.leader.name;
  const long k = static_cast<long>(k_);
  const double t = scenario.time(k);
  bool silent = !orphaned_;
  bool anyone = false;
  double last_heard = scenario.time(period_->first);
  for (std::size_t i = 0; i < followers_.size(); ++i) {
    const auto& now = links_->use(i).held;
    if (!std::equal(now.begin(), now.end(), held_before_[i].begin(), held_before_[i].end())) {
      heard_[i] = t;
    }
    held_before_[i].assign(now.begin(), now.end());
    if (t < connected_[i]) continue;
    anyone = true;
    last_heard = std::max(last_heard, heard_[i]);
    if (!(t - heard_[i] > spec.lost_after)) silent = false;
  }
  if (!(silent && anyone)) return;
  const std::string why = lost_from_ ? "lost" : "silent";
  std::set<std::string> remaining = formation_;
  remaining.erase(master);
  const std::size_t j = k < scenario.steps()
                            ? leadership::next_in_line(spec, master, "", remaining).value_or(kNone)
                            : kNone;
  leadership::HandoverRecord lost{
      scenario.time(k + 1), k + 1, master, "", why, lost_at_, last_heard};
  if (j != kNone) {
    Due due;
    due.successor = j;
    for (const auto& [name, pose] : period_->out) due.out.insert(name);
    due.out.insert(master);
    lost.to = spec.succession[j].robot;
    due.record = lost;
    due_ = std::move(due);
    return;
  }
  // No one left to take over (or the run ends): the formation goes on
  // without a master.
  orphaned_ = true;
  if (!lost_from_) {
    lost_from_ = k + 1;
    leader_.halt();
    context_.recorder.set_master(leadership::kNoMaster);
  }
  orphan_records_.push_back(lost);
  spdlog::warn("leader: {} counts as {} after step {} and no one is left in line to take over",
               master, why, k);
}

void LockstepClock::hand_over() {
  const LeadershipSpec& spec = *period_->run.leadership;
  const Scenario& scenario = context_.scenario;
  const std::string& master = scenario.leader.name;
  const long k = static_cast<long>(k_);
  // Every robot's state at t_k: the pose after step k - 1 with the input it
  // held, the same doubles as its own process has (a follower's observer
  // advanced as the follower advanced itself); a period that has run no
  // step yet hands over the poses it started from.
  const bool stepped = k > period_->first;
  ont::Handover h;
  h.k = k;
  h.to = spec.succession[due_->successor].robot;
  h.why = reason_of(due_->record.why);
  h.out.assign(due_->out.begin(), due_->out.end());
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
                 h.to + " is to lead from step " + std::to_string(k) + " (" + due_->record.why +
                     ") but joined without :listen: no one can take over (a robot of the line "
                     "of succession is started with follower --scenario FILE --listen URI)");
    return;
  }
  const std::string text = ont::encode_content(ont::Content{h});
  const std::string reply_with = "handover-" + std::to_string(k);
  for (std::size_t i = 0; i < followers_.size(); ++i) {
    context_.roster.send(i, acl::Performative::kInform, text, reply_with);
  }
  spdlog::info("leader: handover ({}) to {} at step {} (t = {} s): {} listens on {}",
               due_->record.why, h.to, k, format_number(scenario.time(k)), h.to, h.endpoint);
  handover_ = HandoverOutcome{std::move(h), due_->record, due_->old_master_follows};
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
    if (lost_from_) {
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
