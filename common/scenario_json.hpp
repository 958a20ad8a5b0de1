#pragma once
// Reading a Scenario from JSON. Every field is validated; an unknown field is
// an error; every error is a ScenarioError naming the JSON path, the value and
// the rule ("leader.controller.gains.k_p1 = -1: must be > 0"). The schema is
// documented field by field in scenarios/README.md.

#include <filesystem>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "common/scenario.hpp"

namespace piconet {

/// Reads and validates a whole scenario: every field (JSON shape here, each
/// follower's own rules by validate() of common/scenario.hpp), then the
/// formation graph (unique names, known leaders, no cycle). Throws ScenarioError.
Scenario scenario_from_json(const nlohmann::json& j);

/// Reads a scenario file. A file that cannot be read or is not JSON is a
/// ScenarioError whose path is the file name; the scenario's name defaults to
/// the file's stem when the file has no "name".
Scenario load_scenario(const std::filesystem::path& file);

/// {"v_max": .., "omega_max": ..} with the limits given (the scenario's
/// "limits" object; also summary.json's).
nlohmann::json to_json(const InputLimits& limits);

/// The tiny expression reader for real-valued fields written as strings:
/// numbers, `pi`, unary +/-, + - * / and parentheses, e.g. "pi/3", "-pi/2",
/// "4*pi/3", "pi + pi/3". Throws std::invalid_argument naming the byte offset
/// and what was expected there.
double parse_real_expression(std::string_view text);

}  // namespace piconet
