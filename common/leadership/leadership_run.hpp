#pragma once
// simulate() of a scenario with leadership that moves (scenario.leadership;
// README "Leadership that moves", scenarios/README.md "Leadership").
//
// The run is a sequence of formations, each led by one master
// (common/leadership/handover.hpp makes the next from the one in force).
// Every formation runs the lockstep sequence of common/link/lockstep_links.hpp
// (ideal links too, so every row has data_age and stale_action) from its
// first step, with a new LockstepLinks: the new master's piconet starts
// empty, nothing of the old one's is delivered. At each step k, in order:
//   1. losses due (t_k >= t): the master is lost: it stands still
//      (LeaderModel::halt) and sends nothing (LockstepLinks::starve), so its
//      followers act on what they hold by their stale rules;
//   2. a change due (t_k >= t) while the master is not lost: the handover
//      happens now, before step k: the next formation starts at step k
//      (no gap). A change with no one available to take over is skipped;
//   3. the step of every robot (the master's row, then each follower's in
//      formation order);
//   4. the silence check: when no follower has received anything new from
//      the master (a newer state of a robot it follows, the master's own or
//      one it relayed; at the step it arrived, the formation's start
//      counting as heard: a slow link is not a silent one) for longer than
//      leadership.lost_after, the master counts as lost ("silent": its links
//      are down; "lost": a scheduled loss), it is out of the formation from
//      now on, and the next in line takes over from step k + 1;
//   5. every robot advances.
// A robot out of the formation (lost, or stopped after a change) stands
// still; its rows have its pose and (0, 0) only.
//
// Rows: every robot's trace has the link columns and `master` (the master
// at t_k, "-" from a loss until the next takes over or to the end when no
// one is left). summary.json's robots are over all of a robot's rows (its
// controller: the one it starts with); "leadership" lists the masters, the
// handovers (t, from, to, why, last_heard: the last t_k at which a follower
// received from the old master, gap, the formation error in the
// report window before and after) and the skipped changes.

#include <cstddef>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/link/link_schedule.hpp"
#include "common/scenario.hpp"
#include "common/simulate.hpp"

namespace piconet::leadership {

/// "-" in the master column: no robot is master.
inline const std::string kNoMaster = "-";

/// One handover of a run (summary.json's leadership.handovers).
struct HandoverRecord {
  double t = 0.0;  ///< the new master's first step's time
  long k = 0;
  std::string from;
  std::string to;                    ///< empty: no one was left to take over
  std::string why;                   ///< "scheduled", "lost" or "silent"
  std::optional<double> lost_at;     ///< a scheduled loss's time
  std::optional<double> last_heard;  ///< the last t_k at which a follower received from the master
  /// Its summary.json entry but the formation error around it (which needs
  /// the rows of both masters: leadership_result() adds it).
  nlohmann::json to_json() const;
  /// The inverse of to_json(). Throws nlohmann::json::exception.
  static HandoverRecord from_json(const nlohmann::json& j);
};

/// The whole run's result from every robot's rows (in the scenario's robot
/// order, each in step order) and what its masters recorded: the periods
/// (summary.json's leadership.masters), the handovers, the changes skipped
/// and the collision episodes. simulate_leadership() ends with it, and so
/// does the merge of a piconet of processes' periods
/// (leader/leadership_merge.hpp), so both write the same summary.
SimulationResult leadership_result(const Scenario& scenario,
                                   std::vector<std::vector<TraceRow>> rows, nlohmann::json masters,
                                   const std::vector<HandoverRecord>& handovers,
                                   nlohmann::json skipped, std::vector<CollisionRecord> collisions);

/// Where a new master's bookkeeping of leadership.changes and .losses goes
/// on after a handover to it at step k: the first change and the first loss
/// it has still to act on, as simulate_leadership() has them when it starts
/// the formation at k. `scheduled`: the handover was a change (then the
/// change that made it is the first one due in (t_{k-1}, t_k] that
/// simulate_leadership() did not skip, from `old_master` of the formation
/// `old_formation`); else the master was found lost or silent at step k - 1.
struct ScheduleIndex {
  std::size_t next_change = 0;
  std::size_t next_loss = 0;
};
ScheduleIndex resume_schedule(const Scenario& scenario, long k, bool scheduled,
                              const std::string& old_master,
                              const std::set<std::string>& old_formation);

/// The run of `scenario` (which has leadership). Throws ScenarioError when a
/// handover's formation is not one (handover_formation()).
SimulationResult simulate_leadership(const Scenario& scenario, const link::MessageSizer& sizer);

}  // namespace piconet::leadership
