#pragma once
// The one recorder of a formation run (DESIGN.md section 8): trace rows, the
// ideal poses that feed the position error down the formation, collision
// episodes and the summary. simulate() and the leader process both feed it,
// so "the same calls in the same order as simulate()" is written once, here.
//
// Robot indices: 0 = the leader, 1 + i = scenario.followers[i].
//
// Per step k, in this order:
//   1. record_leader(leader) after leader.compute(k);
//   2. record_follower(i, model, given) for each follower, in
//      formation_order(), after model.compute(k, given) (in one process) or
//      model.observe(k, ...) (the leader's model of a follower process).
//      `given` are the states at t_k of the robots the follower follows, as
//      its law took them; the collision condition l > 2d of every link is
//      checked against them here.
// A realtime run records a follower's step when its reply arrives; the ideal
// poses it uses are then the leader's of that step and the newest of the
// followers ahead.

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "common/formation/relative.hpp"
#include "common/robot_model.hpp"
#include "common/scenario.hpp"
#include "common/trace.hpp"

namespace piconet {

/// Collision violations shallower than this [m] are rounding, not contact:
/// the paper's formations sit exactly on the limit (l_d = 2d, Eq. 47 and 49),
/// so a converged follower touches it from both sides by ~1e-16 m.
inline constexpr double kCollisionTolerance = 1e-9;

/// Where a Recorder streams each row as it records it (optional): the
/// leader's trace files (common/trace_stream.hpp), written while it runs.
class TraceSink {
 public:
  virtual ~TraceSink() = default;
  /// Robot `robot`'s row, just recorded.
  virtual void row(std::size_t robot, const TraceRow& row) = 0;
  /// The run has sent what it could and waits for its peers: a sink that
  /// holds rows back (TraceFiles::hold_rows) writes them now.
  virtual void catch_up() {}
};

/// The columns a follower's row has under a link model.
struct LinkColumns {
  std::optional<double> data_age;  ///< age of the oldest state its input used [s]
  std::string stale_action;        ///< empty: no link model
};

/// One robot's recorded run.
struct RobotRun {
  std::string name;
  std::string controller;
  std::vector<TraceRow> rows;  ///< k = 0..N (RowRetention::kAll), else the newest row only
};

/// What a Recorder keeps of the rows it records. simulate() keeps them all
/// (its result holds the traces); a process that streams its rows to a
/// TraceSink keeps only each robot's newest one, so its memory does not grow
/// with the run's length (the summary's statistics are kept as rows are
/// recorded, RunningRobotSummary).
enum class RowRetention { kAll, kNewest };

class Recorder {
 public:
  /// Keeps the scenario's structure (names, links, limits); `scenario` need
  /// not outlive the recorder.
  explicit Recorder(const Scenario& scenario, RowRetention retention = RowRetention::kAll);
  /// The same for a run that starts at step `first_step` (the formation a
  /// handover makes, common/leadership/): rows from that step on.
  Recorder(const Scenario& scenario, long first_step, RowRetention retention = RowRetention::kAll);

  /// Streams every row from now on to `sink` too (nullptr: none); `sink`
  /// outlives its use here.
  void set_sink(TraceSink* sink) { sink_ = sink; }
  /// Tells the sink that the run waits for its peers (TraceSink::catch_up).
  void catch_up() {
    if (sink_) sink_->catch_up();
  }
  /// A run with leadership (common/leadership/): every row recorded from now
  /// on has `master` in its master column ("-" while no robot is master);
  /// empty: none (the default).
  void set_master(std::string master) { master_ = std::move(master); }

  /// The leader's row of its last compute() and its desired pose.
  void record_leader(const LeaderModel& leader);
  /// Follower i's row of its last compute() or observe(), its ideal pose,
  /// and the collisions of its links with the robots it follows at `given`
  /// (in its leaders() order).
  /// `link` (runs under link models): the row's data_age and stale_action.
  void record_follower(std::size_t i, const FollowerModel& follower,
                       std::span<const formation::RobotState> given, const LinkColumns& link = {});

  std::size_t robot_count() const { return runs_.size(); }
  /// Robot `robot`'s run: every row so far, or only the newest one under
  /// RowRetention::kNewest.
  const RobotRun& run(std::size_t robot) const { return runs_[robot]; }
  /// Rows recorded of robot `robot` so far (kept or not).
  std::size_t recorded(std::size_t robot) const { return recorded_[robot]; }
  /// Rows of the leader so far (the steps completed).
  std::size_t leader_rows() const { return recorded_[0]; }
  /// Robot indices follower i follows, in its law's order.
  const std::vector<std::size_t>& leaders_of(std::size_t i) const { return inputs_[i]; }

  /// summary.json's content (without a network run's sections): every
  /// robot's error statistics over its rows, and the collision episodes.
  RunSummary summary(const std::string& clock) const;
  /// The traces as write_run_directory() takes them (views into this
  /// recorder; RowRetention::kAll).
  std::vector<RobotTrace> traces() const;
  /// Moves the runs out (the recorder is empty afterwards).
  std::vector<RobotRun> take_runs();

 private:
  /// Where robot j would be at t_k if every robot ahead of it were on the
  /// mission reference: the leader's desired pose of step k, a follower's
  /// newest ideal pose (its initial pose before its first row).
  Pose ideal_of(std::size_t robot, long k) const;

  std::string scenario_;
  double dt_ = 0.0;
  double duration_ = 0.0;
  long steps_ = 0;
  long first_step_ = 0;
  std::vector<InputLimits> limits_;
  RowRetention retention_;
  std::vector<RobotRun> runs_;
  std::vector<std::size_t> recorded_;       ///< rows recorded per robot
  std::vector<RunningRobotSummary> stats_;  ///< per robot, of its rows so far
  std::vector<std::vector<std::size_t>> inputs_;
  std::vector<Pose> leader_ideal_;  ///< desired pose per step
  std::vector<Pose> ideal_;         ///< newest ideal pose per robot
  CollisionLog collisions_;
  std::string master_;             ///< set_master()
  std::vector<Pose> given_ideal_;  ///< scratch
  TraceSink* sink_ = nullptr;
};

}  // namespace piconet
