#pragma once
// A master's period of a run whose leadership moves (acl/PROTOCOL.md section
// 15, README "Leadership that moves"): one formation, led by one robot from
// its first step until it hands over (or the run ends). The leader process
// runs the first period; each robot that takes over runs the next in its own
// process (follower/candidate.hpp). The lockstep clock runs a period with
// the sequence of simulate_leadership() (common/leadership/leadership_run.hpp)
// for one formation, so that the periods of a piconet of processes, put
// together (leader/leadership_merge.hpp), are simulate()'s run bit for bit:
//   - the links of the formation run the lockstep model of section 11 always
//     (ideal links too: every row has data_age and stale_action) and every
//     row has the master column;
//   - after a handover the new master pages its robots one after the other
//     (leadership.page_time) and, with wait_for_robots, stands still until
//     its last one is paged;
//   - a scheduled loss (leadership.losses) halts the master and starves its
//     links; a change due hands over before its step; when no follower has
//     received anything new from the master for longer than lost_after, the
//     next in line takes over from the next step;
//   - robots out of the formation (a lost or stopped master) stand still:
//     the master writes their rows.

#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "acl/ontology.hpp"
#include "common/leadership/handover.hpp"
#include "common/leadership/leadership_run.hpp"
#include "common/pose.hpp"
#include "common/robot_model.hpp"
#include "common/scenario.hpp"
#include "common/trace.hpp"

namespace piconet::leader {

struct MasterPeriod {
  /// The run's scenario (with leadership): every robot's spec, the line of
  /// succession, the changes and losses. The period's formation is the
  /// scenario the run is given (its leader is this master).
  Scenario run;
  /// The scenario's digest (net::scenario_digest()), in every agree.
  std::string digest;
  /// This master's first step.
  long first = 0;
  /// After a handover: the master pages its robots and may wait for them.
  bool after_handover = false;
  /// The first change and loss still to act on.
  leadership::ScheduleIndex schedule;
  /// The robots out of the formation, standing still where they are.
  std::map<std::string, Pose> out;
  /// Where the candidates listen, as far as known (from the agree this
  /// master got as a follower; its robots' joins add theirs).
  std::vector<acl::ontology::CandidateEndpoint> endpoints;
  /// The handover that started this period (none for the first).
  std::optional<leadership::HandoverRecord> started_by;
};

/// The leader's model a master starts from: at the period's first step, or
/// at step 0 when the run's leadership does not move (`period` null).
LeaderModel first_leader(const Scenario& formation, const MasterPeriod* period);

/// summary.json's "leadership" of a period that ran steps first .. end - 1
/// of `formation` (its leader the master): the period as simulate_leadership()
/// lists it in leadership.masters ("links": its links' summary, when given),
/// the steps, the handover that started it, the handovers it made and the
/// changes it skipped, the robots out; what leader/leadership_merge.hpp reads.
nlohmann::json period_section(const MasterPeriod& period, const Scenario& formation, long end,
                              const nlohmann::json& links, const nlohmann::json& handovers,
                              const nlohmann::json& skipped);

/// What a period ended with when it handed over: the message every robot
/// of its formation was sent, and the record of summary.json.
struct HandoverOutcome {
  acl::ontology::Handover message;
  leadership::HandoverRecord record;
  /// The old master follows the new one (a scheduled change, old_master:
  /// follow): its process joins the new master.
  bool old_master_follows = false;
};

}  // namespace piconet::leader
