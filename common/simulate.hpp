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

#include <string>
#include <vector>

#include "common/recorder.hpp"
#include "common/scenario.hpp"
#include "common/trace.hpp"

namespace piconet {

struct SimulationResult {
  std::vector<RobotRun> robots;  ///< the leader first, then followers in scenario order
  RunSummary summary;            ///< statistics over every row, collisions
  /// The traces as write_run_directory() takes them (views into `robots`).
  std::vector<RobotTrace> traces() const;
};

SimulationResult simulate(const Scenario& scenario);

}  // namespace piconet
