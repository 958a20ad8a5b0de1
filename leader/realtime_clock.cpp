#include "leader/realtime_clock.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <boost/asio/post.hpp>
#include <cmath>
#include <iterator>
#include <utility>

#include "common/error_stats.hpp"
#include "common/leadership/master_watch.hpp"
#include "common/trace.hpp"
#include "common/unicycle.hpp"
#include "net/timestamp.hpp"

namespace piconet::leader {
namespace {

namespace ont = acl::ontology;

nlohmann::json percentiles(const char* what, const std::vector<double>& samples) {
  return {{"what", what},
          {"count", samples.size()},
          {"p50", percentile(samples, 50)},
          {"p99", percentile(samples, 99)},
          {"max", percentile(samples, 100)}};
}

/// Steps kept per follower for matching late replies.
constexpr std::int64_t kSentWindow = 256;

}  // namespace

RealtimeClock::RealtimeClock(const RunContext& context)
    : context_(context),
      leader_(first_leader(context.scenario, context.period)),
      followers_(context.scenario.followers.size()),
      tick_timer_(context.executor),
      leadership_(context.period),
      round_trip_by_(context.scenario.followers.size()) {
  const Scenario& scenario = context.scenario;
  for (const auto& f : scenario.followers) {
    observers_.emplace_back(f, scenario.dt);
    policy_.push_back(f.stale_policy.value_or(scenario.stale_policy));
    stale_after_.push_back(
        f.stale_after.value_or(scenario.stale_after.value_or(scenario.clock.stale_after)));
  }
  if (leadership_) {
    first_ = leadership_->first;
    k_ = first_;
    for (std::size_t i = 0; i < observers_.size(); ++i) {
      observers_[i].restart(static_cast<long>(first_), scenario.followers[i].initial_pose);
    }
    context.recorder.set_master(scenario.leader.name);
  }
}

std::vector<TraceRow> RealtimeClock::standing_rows(const std::string& robot) const {
  if (!leadership_) return {};
  return leadership::standing_rows(
      leadership_->run, leadership_->out.at(robot), leadership_->first,
      leadership_->first + static_cast<long>(context_.recorder.leader_rows()),
      context_.scenario.leader.name, std::nullopt);
}

void RealtimeClock::start() {
  started_ = Clock::now();
  period_ = net::steady_duration(1.0 / context_.scenario.clock.rate_hz);
  for (auto& f : followers_) f.heard = started_;
  boost::asio::post(context_.executor, [this] { on_tick(); });
}

void RealtimeClock::stop() {
  stopped_ = true;
  tick_timer_.cancel();
}

std::optional<std::size_t> RealtimeClock::lost_leader(std::size_t i) const {
  for (const std::size_t robot : context_.plan.leader_robots[i]) {
    if (robot > 0 && context_.roster.lost(robot - 1)) return robot - 1;
  }
  return std::nullopt;
}

std::int64_t RealtimeClock::held_k(std::size_t robot) const {
  if (robot == 0) return k_;
  return std::clamp<std::int64_t>(followers_[robot - 1].state_k, 0, k_);
}

formation::RobotState RealtimeClock::state_of(std::size_t robot) const {
  if (robot == 0) return leader_state_;
  const std::size_t i = robot - 1;
  const Follower& f = followers_[i];
  if (!f.state) return {context_.scenario.followers[i].initial_pose, Twist{}};
  const auto ahead = k_ - f.state_k;
  if (ahead <= 0) return *f.state;
  return {
      integrate(f.state->pose, f.state->twist, static_cast<double>(ahead) * context_.scenario.dt),
      f.state->twist};
}

void RealtimeClock::on_tick() {
  if (stopped_) return;
  const auto scheduled = started_ + period_ * (k_ - first_);
  const auto now = Clock::now();
  if (now - scheduled > period_) {
    ++leader_overruns_;
    spdlog::debug("leader: tick {} is {:.3f} ms late", k_,
                  std::chrono::duration<double, std::milli>(now - scheduled).count());
  }
  // Replies to the previous tick that are not in by now missed their deadline.
  if (k_ > first_) {
    for (std::size_t i = 0; i < followers_.size(); ++i) {
      const Follower& f = followers_[i];
      if (context_.roster.active(i) && f.sent.contains(k_ - 1) && f.replied_k < k_ - 1) {
        ++late_replies_;
      }
    }
  }
  if (k_ > context_.scenario.steps()) {
    context_.end(kExitOk, ont::CancelReason::kRunComplete, "run complete");
    return;
  }
  tick_late_.push_back(std::chrono::duration<double>(now - scheduled).count());
  // A link can die without a word (a radio link that is out of range or
  // whose adapter is gone closes only after its supervision timeout).
  for (std::size_t i = 0; i < followers_.size(); ++i) {
    if (context_.roster.active(i) &&
        now - followers_[i].heard > net::steady_duration(context_.reply_timeout)) {
      const std::string why = "no reply for " + format_number(context_.reply_timeout) + " s";
      context_.roster.lose_connection(i, why);  // away (its place kept) or dropped
      if (context_.roster.lost(i)) on_lost(i, why);
    }
  }
  leader_.compute(static_cast<long>(k_));
  leader_state_ = leader_.state();
  context_.recorder.record_leader(leader_);
  if (k_ < context_.scenario.steps()) leader_.advance();
  const double t = context_.scenario.time(static_cast<long>(k_));
  const std::string reply_with = ont::step_reply_with(k_);
  for (const std::size_t i : context_.plan.order) {
    if (!context_.roster.active(i)) continue;
    // A follower of a lost robot is not fed that robot's last state: it is
    // released with cancel (peer-lost), stops its robot and ends; so are its
    // own followers, later in this loop (PROTOCOL.md section 5).
    if (const auto lost = lost_leader(i)) {
      context_.roster.release(i, context_.roster.name(*lost) + ", which " +
                                     context_.roster.name(i) + " follows, is lost (step " +
                                     std::to_string(k_) + ")");
      continue;
    }
    ont::Step step;
    step.k = k_;
    step.t = t;
    Sent sent;
    const auto& robots = context_.plan.leader_robots[i];
    // While a robot it follows is away, once that state is older than its
    // stale_after, the step says what to do (its stale_policy) and carries
    // each state as it was reported, with the step it is of.
    std::int64_t oldest = k_;
    bool away = false;
    for (const std::size_t robot : robots) {
      oldest = std::min(oldest, held_k(robot));
      away = away || (robot > 0 && context_.roster.away(robot - 1));
    }
    const double age = t - context_.scenario.time(static_cast<long>(oldest));
    const bool stale = away && age > stale_after_[i];
    if (stale) step.link = ont::StepLink{stale_action_of(policy_[i]), {}};
    sent.link = {age, stale_action_name(stale ? step.link->action : StaleAction::kFresh)};
    for (std::size_t n = 0; n < robots.size(); ++n) {
      const formation::RobotState s = state_of(robots[n]);
      sent.leaders.push_back(s);
      if (stale) {
        const std::size_t r = robots[n];
        const formation::RobotState reported =
            r == 0 || !followers_[r - 1].state ? s : *followers_[r - 1].state;
        step.robots.push_back({context_.plan.leader_names[i][n], reported.pose, reported.twist});
        step.link->held.push_back(held_k(r));
      } else {
        step.robots.push_back({context_.plan.leader_names[i][n], s.pose, s.twist});
      }
    }
    step.sent = net::wall_clock_seconds();
    sent.steady = Clock::now();
    sent.wall = step.sent;
    Follower& f = followers_[i];
    f.sent[k_] = std::move(sent);
    while (!f.sent.empty() && f.sent.begin()->first < k_ - kSentWindow)
      f.sent.erase(f.sent.begin());
    step_text_.clear();
    ont::encode_content(ont::Content{std::move(step)}, step_text_);
    context_.roster.send(i, acl::Performative::kInform, step_text_, reply_with);
  }
  ++ticks_;
  ++k_;
  tick_work_.push_back(std::chrono::duration<double>(Clock::now() - now).count());
  tick_timer_.expires_at(started_ + period_ * (k_ - first_));
  tick_timer_.async_wait([this](const boost::system::error_code& ec) {
    if (!ec) on_tick();
  });
}

void RealtimeClock::on_reply(std::size_t i, const ont::StepReply& reply,
                             const ont::Envelope& envelope) {
  if (stopped_) return;
  Follower& f = followers_[i];
  f.heard = Clock::now();  // alive, whatever it says
  // PROTOCOL.md section 7: a tracking state answers a step sent to i; a
  // braking state says where i stopped after a step it was sent.
  const std::int64_t newest = k_ - 1;
  const double t = context_.scenario.time(static_cast<long>(reply.k));
  const auto kt = [&]() -> std::string {
    if (reply.k < 0 || reply.k > newest) {
      return "state.k: got " + std::to_string(reply.k) + ", expected a step sent (0.." +
             std::to_string(newest) + ")";
    }
    if (reply.t != t) {
      return "state.t: got " + format_number(reply.t) + ", expected " + format_number(t);
    }
    return "";
  };
  if (reply.status == ont::FollowerStatus::kBraking) {
    if (const std::string text = kt(); !text.empty()) {
      context_.roster.refuse_state(i, envelope.reply_with, text);
      return;
    }
    spdlog::warn("leader: {} reports braking to (0, 0) after step {}", context_.roster.name(i),
                 reply.k);
    f.state = formation::RobotState{reply.robot.pose, Twist{}};
    f.state_k = std::max(f.state_k, reply.k);
    return;
  }
  if (reply.k <= f.replied_k) return;  // late or repeated: counted as a deadline miss
  const auto it = f.sent.find(reply.k);
  std::string text = kt();
  if (text.empty() && it == f.sent.end()) {
    if (reply.k < k_ - kSentWindow) {
      // The step it answers was sent (k is at most the newest) but has left
      // the window of steps kept: a reply that late is of no use, not wrong
      // (an overloaded link, a follower descheduled for seconds). Dropped and
      // counted; it missed its deadline (late_replies) when its tick passed.
      ++replies_past_window_;
      spdlog::debug("leader: {}'s reply to step {} came after the window of {} steps; dropped",
                    context_.roster.name(i), reply.k, kSentWindow);
      return;
    }
    text = "state.k: got " + std::to_string(reply.k) + ", expected a step sent to " +
           context_.roster.name(i);
  }
  if (text.empty() && envelope.in_reply_to != ont::step_reply_with(reply.k)) {
    text =
        ":in-reply-to: got " + envelope.in_reply_to + ", expected " + ont::step_reply_with(reply.k);
  }
  if (!text.empty()) {
    context_.roster.refuse_state(i, envelope.reply_with, text);
    return;
  }
  const auto now = Clock::now();
  latency_.push_back(reply.sent - it->second.wall);
  round_trip_by_[i].push_back(std::chrono::duration<double>(now - it->second.steady).count());
  f.replied_k = reply.k;
  f.state = formation::RobotState{reply.robot.pose, reply.robot.twist};
  f.state_k = reply.k;
  FollowerModel& model = observers_[i];
  model.observe(static_cast<long>(reply.k), reply.robot.pose, reply.robot.twist, it->second.leaders,
                reply.commanded);
  context_.recorder.record_follower(i, model, it->second.leaders, it->second.link);
  f.sent.erase(f.sent.begin(), std::next(it));
}

void RealtimeClock::on_lost(std::size_t i, const std::string& why) {
  spdlog::warn("leader: {} lost at step {} ({}); carrying on without it", context_.roster.name(i),
               k_, why);
}

void RealtimeClock::on_away(std::size_t i, const std::string& why) {
  spdlog::warn("leader: {} lost at step {} ({}); carrying on without it, its place kept for {} s",
               context_.roster.name(i), k_, why,
               format_number(context_.scenario.transport.rejoin_within));
  Gap gap;
  gap.follower = i;
  gap.why = why;
  gap.lost_k = k_;
  gap.lost = Clock::now();
  gaps_.push_back(std::move(gap));
}

Pose RealtimeClock::on_rejoin(std::size_t i, const std::optional<Pose>& pose) {
  Follower& f = followers_[i];
  const FollowerSpec& spec = context_.scenario.followers[i];
  Pose now = spec.initial_pose;
  if (pose) {
    now = *pose;  // a robot that knows where it is (checked by the roster)
  } else if (f.state) {
    // The leader's newest state of it: where that state's input took it by
    // the end of its step; a robot whose process is gone stands still.
    now = f.state_k < context_.scenario.steps() && f.state->twist != Twist{}
              ? integrate(f.state->pose, f.state->twist, context_.scenario.dt)
              : f.state->pose;
  }
  f.state = formation::RobotState{now, Twist{}};
  f.state_k = k_;
  f.sent.clear();
  f.heard = Clock::now();
  for (auto it = gaps_.rbegin(); it != gaps_.rend(); ++it) {
    if (it->follower != i || it->rejoined_k) continue;
    it->rejoined_k = k_;
    it->seconds = std::chrono::duration<double>(f.heard - it->lost).count();
    it->pose_from = pose ? "subscribe" : "leader";
    it->pose = now;
    break;
  }
  return now;
}

void RealtimeClock::summarize(nlohmann::json& extra) const {
  const ClockSpec& clock = context_.scenario.clock;
  std::vector<double> round_trip;
  for (const auto& r : round_trip_by_) round_trip.insert(round_trip.end(), r.begin(), r.end());
  extra["realtime"] = {
      {"rate_hz", clock.rate_hz},
      {"stale_after", clock.stale_after},
      {"ticks", ticks_},
      {"deadline_misses", leader_overruns_ + late_replies_},
      {"leader_overruns", leader_overruns_},
      {"late_replies", late_replies_},
      {"replies_past_window", replies_past_window_},
      {"latency", percentiles("follower's reply send time - leader's step send time (wall "
                              "clocks) [s]",
                              latency_)},
      {"round_trip",
       percentiles("step sent -> reply received on the leader's steady clock [s]", round_trip)},
      {"tick_lateness",
       percentiles("tick's timer fired - tick's scheduled time, steady clock [s]", tick_late_)},
      {"tick_work",
       percentiles("tick start -> every follower's step sent, steady clock [s]", tick_work_)}};
  nlohmann::json by_follower = nlohmann::json::object();
  for (const std::size_t i : context_.plan.order) {
    by_follower[context_.roster.name(i)] =
        percentiles("round_trip of this follower's steps (sent in this order within a tick) [s]",
                    round_trip_by_[i]);
  }
  extra["realtime"]["round_trip_by_follower"] = by_follower;
  // Every gap: where the run was when the leader lost the robot and when it
  // was back (steps and run time), how long it was away on the wall clock.
  nlohmann::json rejoins = nlohmann::json::array();
  for (const Gap& g : gaps_) {
    const double lost_t = context_.scenario.time(static_cast<long>(g.lost_k));
    nlohmann::json entry = {{"robot", context_.roster.name(g.follower)},
                            {"why", g.why},
                            {"lost_at", {{"k", g.lost_k}, {"t", lost_t}}}};
    if (g.rejoined_k) {
      entry["rejoined_at"] = {{"k", *g.rejoined_k},
                              {"t", context_.scenario.time(static_cast<long>(*g.rejoined_k))}};
      entry["gap"] = g.seconds;
      entry["pose_from"] = g.pose_from;
      entry["pose"] = {{"x", g.pose.x}, {"y", g.pose.y}, {"theta", g.pose.theta}};
    } else {
      entry["rejoined_at"] = nullptr;
      entry["gap"] = nullptr;
    }
    rejoins.push_back(std::move(entry));
  }
  extra["network"]["rejoins"] = rejoins;
  extra["network"]["rejoin_within"] = context_.scenario.transport.rejoin_within;
  if (leadership_) {
    extra["leadership"] =
        period_section(*leadership_, context_.scenario,
                       leadership_->first + static_cast<long>(context_.recorder.leader_rows()),
                       nullptr, nlohmann::json::array(), nlohmann::json::array());
  }
}

}  // namespace piconet::leader
