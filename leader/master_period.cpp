#include "leader/master_period.hpp"

namespace piconet::leader {

nlohmann::json period_section(const MasterPeriod& period, const Scenario& formation, long end,
                              const nlohmann::json& links, const nlohmann::json& handovers,
                              const nlohmann::json& skipped) {
  using nlohmann::json;
  const long first = period.first;
  json entry = {{"robot", formation.leader.name},
                {"from", formation.time(first)},
                {"to", formation.time(std::max(first, end - 1))},
                {"steps", end - first}};
  if (!links.is_null()) entry["links"] = links;
  json out = json::array();
  for (const auto& [name, pose] : period.out) out.push_back(name);
  return {{"period", entry},
          {"first_step", first},
          {"end_step", end},
          {"started_by", period.started_by ? period.started_by->to_json() : json(nullptr)},
          {"handovers", handovers},
          {"skipped_changes", skipped},
          {"out", out}};
}

std::vector<TraceRow> standing_rows(const MasterPeriod& period, const std::string& robot,
                                    const std::string& master, long end,
                                    std::optional<long> lost_from) {
  std::vector<TraceRow> rows;
  const Pose& pose = period.out.at(robot);
  for (long k = period.first; k < end; ++k) {
    TraceRow row;
    row.k = k;
    row.t = period.run.time(k);
    row.pose = pose;
    row.master = lost_from && k >= *lost_from ? leadership::kNoMaster : master;
    rows.push_back(std::move(row));
  }
  return rows;
}

}  // namespace piconet::leader
