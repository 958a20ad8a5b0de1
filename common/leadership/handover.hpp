#pragma once
// A handover of the master's role (README "Leadership that moves",
// scenarios/README.md "Leadership"): who takes over, and the formation it
// then leads. Pure functions of the scenario, the formation in force and the
// robots' poses at the handover; simulate() (common/leadership/
// leadership_run.hpp) runs the formations one after the other.
//
// The formation after a handover to S at t_h (step k_h), from the formation
// in force (master M, its followers):
//   - S is the master, from its pose at t_h, with M's task: the same law and
//     gains, and the reference (trajectory or goal) shifted by
//     delta = p_S(t_h) - p_M(t_h) (LeadershipSpec::Reference::kShifted, the
//     default), so that S starts where the formation's shape puts it and
//     does not drive into M's place, or the same reference (kSame).
//     Dynamic feedback's compensator starts at xi = v_d(t_h) (Table 1's rule
//     at the handover's time).
//   - every robot the succession entry of S remaps takes the law it gives;
//   - M, after a scheduled change with OldMaster::kFollow, follows S by SBC
//     at its separation and bearing of t_h (l_d = max(l, 2 d), phi_d = phi,
//     Eq. 6), its castor offset d its own (as a follower in the scenario) or
//     else S's, gains 1/s (the defaults);
//   - every other robot keeps its law and gains, with M replaced by S: the
//     old master's followers follow the new one, and S's own former
//     followers keep following it unchanged. With LeadershipSpec::Keep::
//     kGeometry (the default) a robot that followed M takes, for S, its
//     separation and bearing of t_h (SBC l_d = max(l, 2 d), phi_d = phi;
//     SSC l_nd = max(l, 2 d) and phi_nd, if given, = phi, of Eq. 6 from S),
//     so the formation keeps its shape through the handover; its schedule
//     is dropped. With kTargets it keeps its own targets and schedule, now
//     relative to S. An SSC robot whose two robots would both be S keeps M
//     in M's place when M follows S; when M is gone it follows S by SBC at
//     its separation and bearing of t_h (kTargets: at the separation its law
//     gave S, l_nd).
//   - with wait_for_robots the reference is also delayed by the time S takes
//     to page its robots (wait_of()): S stands still until then and its
//     mission resumes where it was left;
//   - robots that are lost (and M when it is lost or stops) are out: they
//     stand still and follow no one; nobody may follow them.
// Each follower keeps its own link (SuccessorSpec::link overrides every
// link of S's piconet), stale rule, limits and d.

#include <map>
#include <optional>
#include <set>
#include <string>

#include "common/pose.hpp"
#include "common/scenario.hpp"

namespace piconet::leadership {

/// The entry of the line of succession that takes over from `master`:
/// `preferred` (a change's `to`) when it is available, else the first
/// available robot after it in the line; with no `preferred`, the first
/// available robot after `master`'s place in the line (from the start when
/// `master` is not in it). Available: in `formation` (not out) and not the
/// master. None: no one is left to take over.
std::optional<std::size_t> next_in_line(const LeadershipSpec& spec, const std::string& master,
                                        const std::string& preferred,
                                        const std::set<std::string>& formation);

/// The task shifted by `delta` [m] (a trajectory's offsets, a goal's
/// position) and, a trajectory, delayed by `delay` [s]: x_d'(t) =
/// x_d(t - delay) + delta, each axis's offset less rate * delay and its
/// phase less frequency * delay.
std::variant<TrackingTask, PostureTask> shifted_task(
    const std::variant<TrackingTask, PostureTask>& task, Point delta, double delay = 0.0);

/// How long the new master of `formation` waits before it moves
/// (LeadershipSpec::wait_for_robots: until its last robot is paged,
/// page_time per robot; else 0) [s].
double wait_of(const LeadershipSpec& spec, const Scenario& formation);

/// What a handover needs to know.
struct Handover {
  std::size_t successor = 0;  ///< index into scenario.leadership->succession
  bool old_master_follows = false;
  std::set<std::string> out;  ///< robots out of the formation from now on (lost, stopped)
  long k = 0;                 ///< the new master's first step
};

/// The formation after the handover: a Scenario whose leader is the new
/// master (initial pose: its pose at t_h) and whose followers are the
/// robots that stay, in the order they have in `current` (the master first
/// when it follows), each from its pose at t_h. `scenario` is the run's
/// (the robots' own specs), `current` the formation in force, `poses` every
/// robot's pose at t_h by name. Throws ScenarioError naming
/// leadership.succession[j] when the formation it makes is not one (a remap
/// naming a robot that is out, or a cycle).
Scenario handover_formation(const Scenario& scenario, const Scenario& current,
                            const Handover& handover, const std::map<std::string, Pose>& poses);

}  // namespace piconet::leadership
