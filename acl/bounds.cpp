#include "acl/bounds.hpp"

#include <cmath>

#include "common/validation.hpp"
#include "common/value_bounds.hpp"

namespace piconet::acl::ontology {
namespace {

std::string number(double value) { return piconet::format_double(value); }

std::string bound(double value, double limit, const std::string& path, const char* unit) {
  if (within(value, limit)) return "";
  return path + " = " + number(value) + ": must be finite and within +-" + number(limit) + " " +
         unit;
}

// Every value of a robot within its bound: the usual answer, which builds
// no text (the checks run on every step and state, on both sides).
bool twist_within(const Twist& u) {
  return within(u.v, kMaxSpeed) && within(u.omega, kMaxTurnRate);
}

bool robot_within(const RobotReport& r) {
  return within(r.pose.x, kMaxCoordinate) && within(r.pose.y, kMaxCoordinate) &&
         within(r.pose.theta, kMaxHeading) && twist_within(r.twist);
}

std::string twist(const Twist& u, const std::string& path) {
  if (twist_within(u)) return "";
  if (auto text = bound(u.v, kMaxSpeed, path + ".v", "m/s"); !text.empty()) return text;
  return bound(u.omega, kMaxTurnRate, path + ".omega", "rad/s");
}

std::string k_range(std::int64_t k, std::int64_t steps, const std::string& path) {
  if (k >= 0 && k <= steps) return "";
  return path + " = " + std::to_string(k) + ": must be within 0.." + std::to_string(steps);
}

}  // namespace

std::string check_robot(const RobotReport& robot, const std::string& path) {
  if (robot_within(robot)) return "";
  if (auto t = bound(robot.pose.x, kMaxCoordinate, path + ".x", "m"); !t.empty()) return t;
  if (auto t = bound(robot.pose.y, kMaxCoordinate, path + ".y", "m"); !t.empty()) return t;
  if (auto t = bound(robot.pose.theta, kMaxHeading, path + ".theta", "rad"); !t.empty()) return t;
  return twist(robot.twist, path);
}

std::string check_join(const Join& join) {
  if (!join.pose) return "";
  return check_robot(RobotReport{join.robot, *join.pose, Twist{}}, "join.pose");
}

std::string check_state(const StepReply& state) {
  if (auto t = check_robot(state.robot, "state.robot"); !t.empty()) return t;
  if (state.commanded) {
    if (auto t = twist(*state.commanded, "state.commanded"); !t.empty()) return t;
  }
  if (!std::isfinite(state.sent)) return "state.sent = " + number(state.sent) + ": must be finite";
  return "";
}

std::string check_step(const Step& step, std::int64_t steps, double dt) {
  if (auto t = k_range(step.k, steps, "step.k"); !t.empty()) return t;
  const double t_k = static_cast<double>(step.k) * dt;
  if (step.t != t_k) {
    return "step.t = " + number(step.t) + ": must be k * dt = " + number(t_k) + " bit for bit";
  }
  if (!std::isfinite(step.sent)) return "step.sent = " + number(step.sent) + ": must be finite";
  for (std::size_t n = 0; n < step.robots.size(); ++n) {
    if (robot_within(step.robots[n])) continue;
    if (auto t = check_robot(step.robots[n], "step.robots[" + std::to_string(n) + "]");
        !t.empty()) {
      return t;
    }
  }
  if (step.link) {
    const auto& held = step.link->held;
    if (held.size() != step.robots.size()) {
      return "step.link.held = " + std::to_string(held.size()) +
             " entries: must be one per robot of step.robots (" +
             std::to_string(step.robots.size()) + ")";
    }
    if (step.link->action == StaleAction::kWaiting && !step.robots.empty()) {
      return "step.link.action = waiting: step.robots must be empty, has " +
             std::to_string(step.robots.size());
    }
    if (step.link->action != StaleAction::kWaiting && step.robots.empty()) {
      return "step.link.action = " + std::string(to_string(step.link->action)) +
             ": step.robots must not be empty";
    }
    for (std::size_t n = 0; n < held.size(); ++n) {
      if (auto t = k_range(held[n], step.k, "step.link.held[" + std::to_string(n) + "]");
          !t.empty()) {
        return t;
      }
    }
  }
  if (!step.seen.empty() && !step.link) {
    return "step.seen: only under a link model (step.link), where step.robots may be old";
  }
  for (std::size_t n = 0; n < step.seen.size(); ++n) {
    const std::string path = "step.seen[" + std::to_string(n) + "]";
    const Pose& p = step.seen[n];
    if (auto t = bound(p.x, kMaxCoordinate, path + ".x", "m"); !t.empty()) return t;
    if (auto t = bound(p.y, kMaxCoordinate, path + ".y", "m"); !t.empty()) return t;
    if (auto t = bound(p.theta, kMaxHeading, path + ".theta", "rad"); !t.empty()) return t;
  }
  return "";
}

std::string check_timing(const Assignment& a) {
  if (!(std::isfinite(a.dt) && a.dt > 0.0)) {
    return "agree.dt = " + number(a.dt) + ": must be finite and > 0";
  }
  if (!(std::isfinite(a.duration) && a.duration >= a.dt)) {
    return "agree.duration = " + number(a.duration) + ": must be finite and >= dt";
  }
  if (a.steps < 0 || a.steps > kMaxSteps) {
    return "agree.steps = " + std::to_string(a.steps) + ": must be within 0.." +
           std::to_string(kMaxSteps);
  }
  const double expected = std::round(a.duration / a.dt);
  if (static_cast<double>(a.steps) != expected) {
    return "agree.steps = " + std::to_string(a.steps) +
           ": must be round(duration / dt) = " + number(expected);
  }
  if (!(std::isfinite(a.clock.rate_hz) && a.clock.rate_hz > 0.0 && a.clock.rate_hz <= kMaxRateHz)) {
    return "agree.clock.rate-hz = " + number(a.clock.rate_hz) + ": must be > 0 and at most " +
           number(kMaxRateHz);
  }
  if (!(std::isfinite(a.clock.stale_after) && a.clock.stale_after > 0.0 &&
        a.clock.stale_after <= kMaxStaleAfter)) {
    return "agree.clock.stale-after = " + number(a.clock.stale_after) +
           ": must be > 0 and at most " + number(kMaxStaleAfter);
  }
  return "";
}

}  // namespace piconet::acl::ontology
