#pragma once
// The value checks of what arrives from the wire (acl/PROTOCOL.md sections
// 7 and 9), on both sides: every number finite and within the bounds of
// common/value_bounds.hpp, k within 0 .. steps, t = k * dt bit for bit, a
// run's timing consistent (steps = round(duration / dt), at most kMaxSteps).
// Each check returns the empty string when the value passes, or the reason
// "FIELD = VALUE: must be ..." with the field's wire path
// (`state.robot.x = 1.8e+308: must be finite and within +-1e6 m`).
//
// The codec already refuses what is not a number (NaN, infinity, overflow);
// these are the rules of the numbers it reads.

#include <cstdint>
#include <string>

#include "acl/ontology.hpp"

namespace piconet::acl::ontology {

/// A robot's pose and input at `path` ("state.robot", "step.robots[1]").
std::string check_robot(const RobotReport& robot, const std::string& path);
/// A subscribe's :pose when it has one (`join.pose.x` ...), as a state's.
std::string check_join(const Join& join);
/// A follower's state: its robot, :commanded and :sent. (Its :k and :t, the
/// step it answers, are the clock's checks, PROTOCOL.md section 7.)
std::string check_state(const StepReply& state);
/// A step from the leader: :k within 0 .. steps, :t = k * dt bit for bit,
/// :sent finite, every robot's pose and input; under a link model one
/// :held per robot, each within 0 .. k, and no robots exactly when waiting.
std::string check_step(const Step& step, std::int64_t steps, double dt);
/// An agree's timing: dt and duration finite and > 0, steps within
/// 0 .. kMaxSteps and equal to round(duration / dt), the clock's rate-hz and
/// stale-after finite, > 0 and within their bounds. (The follower's own
/// fields are validate()'s.)
std::string check_timing(const Assignment& assignment);

}  // namespace piconet::acl::ontology
