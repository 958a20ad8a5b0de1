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

#include "common/link/link_schedule.hpp"
#include "common/scenario.hpp"
#include "common/simulate.hpp"

namespace piconet::leadership {

/// The run of `scenario` (which has leadership). Throws ScenarioError when a
/// handover's formation is not one (handover_formation()).
SimulationResult simulate_leadership(const Scenario& scenario, const link::MessageSizer& sizer);

}  // namespace piconet::leadership
