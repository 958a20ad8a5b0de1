#include "leader/master_period.hpp"

#include "common/leadership/master_watch.hpp"

namespace piconet::leader {

LeaderModel first_leader(const Scenario& formation, const MasterPeriod* period) {
  if (period) return LeaderModel(formation.leader, formation.dt, period->first);
  return LeaderModel(formation.leader, formation.dt);
}

nlohmann::json period_section(const MasterPeriod& period, const Scenario& formation, long end,
                              const nlohmann::json& links, const nlohmann::json& handovers,
                              const nlohmann::json& skipped) {
  using nlohmann::json;
  const long first = period.first;
  json out = json::array();
  for (const auto& [name, pose] : period.out) out.push_back(name);
  return {
      {"period", leadership::period_entry(period.run, formation.leader.name, first, end, links)},
      {"first_step", first},
      {"end_step", end},
      {"started_by", period.started_by ? period.started_by->to_json() : json(nullptr)},
      {"handovers", handovers},
      {"skipped_changes", skipped},
      {"out", out}};
}

}  // namespace piconet::leader
