#pragma once
// Shared by the tests of scenario files: a file of scenarios/, and the
// message reading one throws.

#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "common/scenario_json.hpp"

namespace piconet::test {

/// A file of scenarios/ (PICONET_SCENARIO_DIR, as "paper/fig12_ssc_eq44.json"),
/// parsed.
inline nlohmann::json scenario_file_json(const std::string& file) {
  std::ifstream in(std::string(PICONET_SCENARIO_DIR) + "/" + file);
  return nlohmann::json::parse(in);
}

/// The message of the ScenarioError that reading `j` throws ("" if none).
inline std::string scenario_error(const nlohmann::json& j) {
  try {
    scenario_from_json(j);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}

}  // namespace piconet::test
