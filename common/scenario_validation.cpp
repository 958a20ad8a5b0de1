// The rules of a follower's own fields, written once: the scenario reader
// (common/scenario_json.cpp) calls validate() after it has read a follower's
// JSON for shape, and a follower calls it on the spec its leader's agree
// carries. Field paths are the scenario file's JSON names.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <stdexcept>
#include <string>
#include <string_view>
#include <variant>

#include <nlohmann/json.hpp>

#include "common/formation/target_validation.hpp"
#include "common/scenario.hpp"
#include "common/validation.hpp"
#include "common/value_bounds.hpp"

namespace piconet {
namespace {

std::string join(const std::string& parent, std::string_view key) {
  return parent.empty() ? std::string(key) : parent + "." + std::string(key);
}

/// A name as a message shows it: a JSON string, shortened if long (as the
/// scenario reader shows values).
std::string quoted(const std::string& text) {
  std::string out =
      nlohmann::json(text).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  if (out.size() > 60) out = out.substr(0, 57) + "...";
  return out;
}

[[noreturn]] void fail(const std::string& path, double value, const std::string& rule) {
  throw ScenarioError(path, " = " + format_double(value) + ": " + rule);
}

void require_finite(const std::string& path, double value) {
  if (!std::isfinite(value)) fail(path, value, "must be finite");
}

/// Finite and within the bounds of a value on the wire (common/value_bounds.hpp).
void require_within(const std::string& path, double value, double bound) {
  require_finite(path, value);
  if (!within(value, bound)) fail(path, value, "must be within +-" + format_double(bound));
}

/// A struct's own rules (the law's targets and gains, the input limits), with
/// the path of the struct in front of the field its message names.
template <class Rules>
void validate_fields(const Rules& rules, const std::string& path) {
  try {
    rules.validate();
  } catch (const std::invalid_argument& e) {
    throw ScenarioError::of_field(path, e.what());
  }
}

/// A desired separation of a schedule entry: the targets' collision rule.
void require_separation(const std::string& entry, std::string_view field, double value, double d) {
  try {
    formation::detail::require_at_least_two_d(field, value, d);
  } catch (const std::invalid_argument& e) {
    throw ScenarioError::of_field(entry, e.what());
  }
}

void validate_schedule(const FollowerSpec& f, const std::string& path) {
  const bool is_sbc = std::holds_alternative<SbcLaw>(f.law);
  const double d = is_sbc ? std::get<SbcLaw>(f.law).target.d : std::get<SscLaw>(f.law).target.d;
  for (std::size_t i = 0; i < f.schedule.size(); ++i) {
    const ScheduleEntry& e = f.schedule[i];
    const std::string entry = path + "[" + std::to_string(i) + "]";
    if (!(e.t >= 0.0)) fail(join(entry, "t"), e.t, "must be >= 0");
    require_finite(join(entry, "t"), e.t);
    if (i > 0 && !(e.t > f.schedule[i - 1].t)) {
      fail(join(entry, "t"), e.t, "must be later than the previous entry's t");
    }
    if (is_sbc) {
      if (e.l_1d) fail(join(entry, "l_1d"), *e.l_1d, "applies to \"ssc\" followers only");
      if (e.l_2d) fail(join(entry, "l_2d"), *e.l_2d, "applies to \"ssc\" followers only");
      if (e.l_d) require_separation(entry, "l_d", *e.l_d, d);
      if (e.phi_d) require_finite(join(entry, "phi_d"), *e.phi_d);
      if (!e.l_d && !e.phi_d) throw ScenarioError(entry, ": must change \"l_d\" or \"phi_d\"");
    } else {
      if (e.l_d) fail(join(entry, "l_d"), *e.l_d, "applies to \"sbc\" followers only");
      if (e.phi_d) fail(join(entry, "phi_d"), *e.phi_d, "applies to \"sbc\" followers only");
      if (e.l_1d) require_separation(entry, "l_1d", *e.l_1d, d);
      if (e.l_2d) require_separation(entry, "l_2d", *e.l_2d, d);
      if (!e.l_1d && !e.l_2d) throw ScenarioError(entry, ": must change \"l_1d\" or \"l_2d\"");
    }
  }
}

}  // namespace

void validate_robot_name(const std::string& name, const std::string& path) {
  const bool ok = !name.empty() && name.size() <= kMaxRobotNameBytes &&
                  std::isalpha(static_cast<unsigned char>(name[0])) &&
                  std::all_of(name.begin(), name.end(), [](char c) {
                    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
                  });
  if (!ok) {
    throw ScenarioError(path, " = " + quoted(name) +
                                  ": must be 1 to 32 characters of A-Z a-z 0-9 _ -, starting "
                                  "with a letter");
  }
}

void validate(const FollowerSpec& follower, const std::string& path) {
  validate_robot_name(follower.name, join(path, "name"));
  const std::string pose = join(path, "initial_pose");
  require_within(join(pose, "x"), follower.initial_pose.x, kMaxCoordinate);
  require_within(join(pose, "y"), follower.initial_pose.y, kMaxCoordinate);
  require_within(join(pose, "theta"), follower.initial_pose.theta, kMaxHeading);

  const std::string controller = join(path, "controller");
  const std::string target = join(controller, "target");
  const std::string gains = join(controller, "gains");
  if (const auto* sbc = std::get_if<SbcLaw>(&follower.law)) {
    validate_robot_name(sbc->leader, join(controller, "leader"));
    validate_fields(sbc->target, target);
    validate_fields(sbc->gains, gains);
  } else {
    const auto& ssc = std::get<SscLaw>(follower.law);
    validate_robot_name(ssc.leader_1, join(controller, "leader_1"));
    validate_robot_name(ssc.leader_2, join(controller, "leader_2"));
    if (ssc.leader_1 == ssc.leader_2) {
      throw ScenarioError(join(controller, "leader_2"),
                          " = " + quoted(ssc.leader_2) + ": must differ from leader_1");
    }
    validate_fields(ssc.target, target);
    if (ssc.phi_1d) require_finite(join(target, "phi_1d"), *ssc.phi_1d);
    if (ssc.phi_2d) require_finite(join(target, "phi_2d"), *ssc.phi_2d);
    validate_fields(ssc.gains, gains);
  }
  validate_schedule(follower, join(path, "schedule"));
  validate_fields(follower.limits, join(path, "limits"));
  if (follower.sensing) validate_fields(*follower.sensing, join(path, "sensing"));
}

}  // namespace piconet
