#include "follower/follower_step.hpp"

#include <algorithm>
#include <cmath>

#include "acl/bounds.hpp"
#include "common/link/lockstep_links.hpp"
#include "common/scenario.hpp"
#include "common/unicycle.hpp"
#include "net/timestamp.hpp"

namespace piconet::follower {

namespace ont = acl::ontology;

namespace {

const ont::Assignment& checked(const std::string& name, const ont::Assignment& a) {
  if (a.follower.name != name) {
    throw std::invalid_argument("agree.robot: got " + a.follower.name + ", expected " + name);
  }
  validate(a.follower, "agree");
  if (const std::string bad = ont::check_timing(a); !bad.empty()) throw std::invalid_argument(bad);
  if (a.follower.sensing) {
    try {
      a.follower.sensing->check_rate(a.dt);
    } catch (const std::invalid_argument& e) {
      throw ScenarioError::of_field("agree.sensing", e.what());
    }
    if (senses(a.follower) && a.clock.mode == ClockSpec::Mode::kRealtime) {
      throw std::invalid_argument(
          "agree.sensing.mode = " +
          std::string(estimation::sensing_mode_name(a.follower.sensing->mode)) +
          ": a realtime run does not sense (lockstep only)");
    }
  }
  return a;
}

}  // namespace

FollowerStep::FollowerStep(const std::string& name, const ont::Assignment& assignment)
    : name_(name),
      assignment_(checked(name, assignment)),
      model_(assignment_.follower, assignment_.dt) {
  if (senses(assignment_.follower)) {
    observer_.emplace(*assignment_.follower.sensing, name_, model_.leaders().size(),
                      assignment_.dt);
  }
}

FollowerStep::FollowerStep(const std::string& name, const ont::Assignment& assignment,
                           std::int64_t first_step)
    : FollowerStep(name, assignment) {
  if (first_step < 0 || first_step > assignment_.steps) {
    throw std::invalid_argument("handover.k: got " + std::to_string(first_step) +
                                ", expected 0 to " + std::to_string(assignment_.steps));
  }
  model_.restart(static_cast<long>(first_step), assignment_.follower.initial_pose);
  next_k_ = first_step;
}

void FollowerStep::check(const ont::Step& step) const {
  if (const std::string bad = ont::check_step(step, assignment_.steps, assignment_.dt);
      !bad.empty()) {
    throw StepError("the leader sent a value out of bounds: " + bad);
  }
}

ont::StepReply FollowerStep::lockstep(const ont::Step& step) {
  check(step);
  if (step.k != next_k_) {
    throw StepError("the leader sent step " + std::to_string(step.k) + " where step " +
                    std::to_string(next_k_) + " was due");
  }
  return act(step);
}

std::optional<ont::StepReply> FollowerStep::realtime(const ont::Step& step) {
  check(step);
  if (step.k < next_k_) return std::nullopt;  // older than what we acted on
  if (step.k > model_.step()) {
    // The steps in between passed with the input held (or braked).
    const Twist held = braked_ ? Twist{} : held_;
    const std::int64_t missed = step.k - model_.step();
    Pose pose = model_.pose();
    if (held == Twist{}) {
      // At rest: one step of integration gives the pose of any number.
      pose = integrate(pose, held, assignment_.dt);
    } else if (missed > kMaxCatchUp) {
      throw StepError("the leader sent step.k = " + std::to_string(step.k) + ": a jump of " +
                      std::to_string(missed) + " steps from step " + std::to_string(model_.step()) +
                      " with the input held; at most " + std::to_string(kMaxCatchUp));
    } else {
      for (std::int64_t j = 0; j < missed; ++j) pose = integrate(pose, held, assignment_.dt);
    }
    model_.restart(static_cast<long>(step.k), pose);
  }
  braked_ = false;
  return act(step);
}

void FollowerStep::gather(const ont::Step& step) {
  leaders_.clear();
  const bool extrapolate = step.link && step.link->action == StaleAction::kExtrapolate;
  for (const std::string& name : model_.leaders()) {
    const auto it = std::find_if(step.robots.begin(), step.robots.end(),
                                 [&](const ont::RobotReport& r) { return r.name == name; });
    if (it == step.robots.end()) {
      throw StepError("step " + std::to_string(step.k) + " lacks the state of " + name);
    }
    formation::RobotState state{it->pose, it->twist};
    if (extrapolate) {
      // Moved to t_k along its held twist (PROTOCOL.md section 11).
      const auto n = static_cast<std::size_t>(it - step.robots.begin());
      const double held_for = step.t - static_cast<double>(step.link->held[n]) * assignment_.dt;
      state = link::extrapolated(state, held_for);
    }
    leaders_.push_back(state);
  }
}

ont::StepReply FollowerStep::act_without_law(const ont::Step& step) {
  // hold, brake or waiting (PROTOCOL.md section 11): no law; the robot holds
  // its previous input or (0, 0) over the step.
  const Pose pose = model_.pose();
  const Twist input = step.link->action == StaleAction::kHold ? held_ : Twist{};
  held_ = input;
  TraceRow row;
  row.k = step.k;
  row.t = step.t;
  row.pose = pose;
  row.twist = input;
  if (assignment_.follower.limits.any()) row.commanded = input;
  rows_.push_back(row);
  if (step.k < assignment_.steps) {
    model_.restart(static_cast<long>(step.k + 1), integrate(pose, input, assignment_.dt));
  }
  ont::StepReply reply;
  reply.k = step.k;
  reply.t = step.t;
  reply.status = ont::FollowerStatus::kTracking;
  reply.robot = ont::RobotReport{name_, pose, input};
  reply.sent = net::wall_clock_seconds();
  next_k_ = step.k + 1;
  return reply;
}

bool FollowerStep::sense(const ont::Step& step) {
  if (!observer_) {
    if (!step.seen.empty()) {
      throw StepError("the leader sent step.seen in step " + std::to_string(step.k) +
                      ": this follower does not sense");
    }
    return false;
  }
  seen_.clear();
  if (step.link) {
    // Under a link model :robots may be old: the sensor sees :seen.
    if (step.seen.size() != model_.leaders().size()) {
      throw StepError("step " + std::to_string(step.k) + ": step.seen has " +
                      std::to_string(step.seen.size()) +
                      " poses, expected one per followed robot (" +
                      std::to_string(model_.leaders().size()) + ")");
    }
    seen_ = step.seen;
  } else {
    if (!step.seen.empty()) {
      throw StepError("the leader sent step.seen in step " + std::to_string(step.k) +
                      " without step.link: step.robots are the true states then");
    }
    gather(step);
    for (const auto& l : leaders_) seen_.push_back(l.pose);
  }
  observer_->step(static_cast<long>(step.k), model_.pose(), std::span<const Pose>(seen_));
  return observer_->uses_estimate(step.link ? std::optional(step.link->action) : std::nullopt);
}

ont::StepReply FollowerStep::act(const ont::Step& step) {
  const bool estimated = sense(step);
  if (!estimated && step.link && step.link->action != StaleAction::kFresh &&
      step.link->action != StaleAction::kExtrapolate) {
    return act_without_law(step);
  }
  if (estimated) {
    leaders_ = observer_->estimates();
  } else {
    gather(step);
  }
  const Pose pose = model_.pose();
  const Twist input = model_.compute(static_cast<long>(step.k), leaders_);
  // The law's result must be a value the robot can apply and the leader
  // takes (acl/bounds.hpp); if not, the robot stops (PROTOCOL.md section 5).
  ont::RobotReport result{name_, pose, input};
  std::string bad = ont::check_robot(result, "input");
  if (bad.empty()) {
    result.twist = model_.commanded();
    bad = ont::check_robot(result, "commanded");
  }
  if (!bad.empty()) {
    braked_ = true;
    held_ = Twist{};
    throw LawError("step " + std::to_string(step.k) + ": the " +
                   controller_name(assignment_.follower) + " law's " + bad + "; braking to (0, 0)");
  }
  held_ = input;
  poses_.clear();
  for (const auto& l : leaders_) poses_.push_back(l.pose);
  TraceRow row = model_.row(poses_);
  row.position_error.reset();
  rows_.push_back(row);
  if (step.k < assignment_.steps) model_.advance();
  ont::StepReply reply;
  reply.k = step.k;
  reply.t = step.t;
  reply.status = ont::FollowerStatus::kTracking;
  reply.robot = ont::RobotReport{name_, pose, input};
  if (model_.commanded() != input) reply.commanded = model_.commanded();
  reply.sent = net::wall_clock_seconds();
  next_k_ = step.k + 1;
  return reply;
}

ont::StepReply FollowerStep::brake() {
  braked_ = true;
  ont::StepReply reply;
  reply.k = next_k_ > 0 ? next_k_ - 1 : 0;
  reply.t = static_cast<double>(reply.k) * assignment_.dt;
  reply.status = ont::FollowerStatus::kBraking;
  reply.robot = ont::RobotReport{name_, model_.pose(), Twist{}};
  reply.sent = net::wall_clock_seconds();
  return reply;
}

}  // namespace piconet::follower
