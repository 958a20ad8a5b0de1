#pragma once
// The whole formation in one process: the oracle of every distributed run.
//
// At each step k = 0..N (N = scenario.steps()):
//   1. the leader's input at t_k from its state (LeaderModel::compute);
//   2. each follower's input at t_k, in formation_order(): from the states at
//      t_k of the robots it follows and the inputs they hold over the step
//      (a follower of a follower uses that follower's input of the same step);
//   3. every robot's trace row and every collision l < 2d of a link (deeper
//      than kCollisionTolerance), grouped into episodes (CollisionLog);
//   4. (k < N) every robot advances to t_k+1.
// Row k = N holds the final pose (with the input it would hold next).

#include <string>
#include <vector>

#include "common/scenario.hpp"
#include "common/trace.hpp"

namespace piconet {

/// Collision violations shallower than this [m] are rounding, not contact:
/// the paper's formations sit exactly on the limit (l_d = 2d, Eq. 47 and 49),
/// so a converged follower touches it from both sides by ~1e-16 m.
inline constexpr double kCollisionTolerance = 1e-9;

struct RobotRun {
  std::string name;
  std::string controller;
  std::vector<TraceRow> rows;  ///< k = 0..N
};

struct SimulationResult {
  std::vector<RobotRun> robots;  ///< the leader first, then followers in scenario order
  RunSummary summary;            ///< statistics over every row, collisions
  /// The traces as write_run_directory() takes them (views into `robots`).
  std::vector<RobotTrace> traces() const;
};

SimulationResult simulate(const Scenario& scenario);

}  // namespace piconet
