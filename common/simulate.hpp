#pragma once
// The whole formation in one process: the oracle of every distributed run.
//
// At each step k = 0..N (N = scenario.steps()):
//   1. the leader's input at t_k from its state (LeaderModel::compute);
//   2. each follower's input at t_k, in formation_order(): from the states at
//      t_k of the robots it follows and the inputs they hold over the step
//      (a follower of a follower uses that follower's input of the same step);
//   3. every robot's trace row and every collision l < 2d of a link (deeper
//      than kCollisionTolerance), grouped into episodes: the Recorder
//      (common/recorder.hpp), which the leader process feeds the same way;
//   4. (k < N) every robot advances to t_k+1.
// Row k = N holds the final pose (with the input it would hold next): a run
// has N + 1 rows per robot.
//
// Under link models (any link not ideal; common/link/lockstep_links.hpp, the
// sequence the leader process runs too) step k runs in simulated time: the leader's state is sent
// at t_k; each follower, in formation_order(), takes the newest state of each robot it follows that
// arrived by t_k, then:
//   - nothing received yet of some robot: "waiting", input (0, 0);
//   - every state at most stale_after old: "fresh", its law on those states;
//   - else its stale_policy: "hold" (its previous input), "brake" (0, 0) or
//     "extrapolate" (its law on each state moved to t_k along the held twist,
//     the exact arc of common/unicycle.hpp);
// and sends its state (pose at t_k, that input) to the leader, which relays
// it to the robot's followers. Rows record the true states at t_k (errors,
// collisions), data_age and stale_action; the summary adds "links".
// With every link ideal the run is today's, bit for bit (no new columns).
//
// A follower that senses (its `sensing`, common/estimation/sensing_step.hpp)
// steps its observer at every step on the true states at t_k, and its law
// takes the estimates when its mode says so (observed: always; fused: when
// the link's states are not fresh); its row is then of the true states.
//
// A scenario with `leadership` (leadership that moves) runs as
// common/leadership/leadership_run.hpp says: a sequence of formations, one
// per master, each through the lockstep link sequence above.

#include <string>
#include <vector>

#include "common/link/lockstep_links.hpp"
#include "common/recorder.hpp"
#include "common/robot_model.hpp"
#include "common/scenario.hpp"
#include "common/trace.hpp"

namespace piconet {

struct SimulationResult {
  std::vector<RobotRun> robots;  ///< the leader first, then followers in scenario order
  RunSummary summary;            ///< statistics over every row, collisions
  /// The traces as write_run_directory() takes them (views into `robots`).
  std::vector<RobotTrace> traces() const;
};

/// `sizer` gives the body bytes of each message (under link models that
/// count bytes); the default is acl/PROTOCOL.md's nominal sizes.
SimulationResult simulate(const Scenario& scenario,
                          const link::MessageSizer& sizer = link::nominal_message_size);

/// Follower i's step k (at t_k) on what its link holds for it, as `use`
/// says, without sensing: fresh or extrapolate, the law on the held states
/// (extrapolated to t_k); hold, brake or waiting, no law (hold: its previous
/// input; otherwise (0, 0)); then observed against `truth`, the true states of
/// the robots it follows. `used` is scratch. simulate() and the leadership run
/// step their followers with it (PROTOCOL.md section 11).
void step_on_link(long k, double t, double dt, FollowerModel& f, const link::LockstepLinks& links,
                  std::size_t i, const link::LinkUse& use,
                  const std::vector<formation::RobotState>& truth,
                  std::vector<formation::RobotState>& used);

}  // namespace piconet
