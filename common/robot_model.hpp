#pragma once
// The deterministic per-robot step shared by simulate() and the leader and
// follower processes, so that a distributed lockstep run and the in-process
// simulation compute the same doubles: the same functions, called in the same
// order with the same arguments, time t_k = k dt (never accumulated).
//
// One step of every robot:
//   1. compute(k, ...) from the states at t_k: the input (v, omega) to hold
//      over [t_k, t_k+1) and the trace-row values of step k;
//   2. advance(): integrate the pose (exact arc, common/unicycle.hpp) and step
//      the compensator state (xi or x_d) to t_k+1.
// A follower's compute() takes the states (pose and held input at t_k) of the
// robots it follows, in the order of leaders(): a follower of a follower uses
// that follower's input computed at the same step k.

#include <optional>
#include <span>
#include <string>
#include <vector>

#include "common/feedforward.hpp"
#include "common/formation/sbc.hpp"
#include "common/formation/ssc.hpp"
#include "common/posture/smooth_time_varying.hpp"
#include "common/scenario.hpp"
#include "common/trace.hpp"
#include "common/tracking/dynamic_feedback.hpp"

namespace piconet {

class LeaderModel {
 public:
  /// Starts at spec.initial_pose. Dynamic-feedback tracking starts with
  /// xi(0) = xi_0 if given, else v_d(0) (Table 1); dynamic-feedback posture
  /// with posture::initial_state(); smooth time-varying with x_d(0) of
  /// posture::initial_state().
  LeaderModel(const LeaderSpec& spec, double dt);
  /// The same from step `first_step` (a robot that takes over as master at
  /// t = first_step dt, common/leadership/): its first compute() is that
  /// step's, and xi(0) defaults to v_d at that time.
  LeaderModel(const LeaderSpec& spec, double dt, long first_step);

  /// The input for step k (must be the next step: 0, 1, 2, ...) from the
  /// state at t_k, saturated to the spec's limits (common/input_limits.hpp).
  Twist compute(long k);
  /// Integrates the pose and the compensator over one step with the input held.
  void advance();
  /// From the next compute() on, the robot stands still: its input is
  /// (0, 0) and its compensator is frozen, while its reference (and the row's
  /// ref and position error) goes on (a master that is lost, common/leadership/).
  void halt() { halted_ = true; }
  /// From the next compute() on, the law's input is applied again.
  void resume() { halted_ = false; }
  bool halted() const { return halted_; }

  const std::string& name() const { return spec_.name; }
  long step() const { return k_; }
  const Pose& pose() const { return pose_; }
  /// The input of the last compute().
  const Twist& twist() const { return twist_; }
  formation::RobotState state() const { return {pose_, twist_}; }
  /// Compensator state at t_k: xi [m/s] (dynamic feedback) or x_d [m] (smooth
  /// time-varying); empty for the static laws.
  std::optional<double> xi() const;
  /// Desired pose at t_k of the last compute(): (x_d, y_d, theta_d) for
  /// tracking, the goal for posture stabilization.
  const Pose& desired_pose() const { return desired_; }
  /// Distance of (x, y) from (x_d, y_d) at t_k [m].
  double position_error() const;
  /// The trace row of the last compute().
  TraceRow row() const;

 private:
  LeaderSpec spec_;
  double dt_;
  long k_ = 0;
  bool computed_ = false;
  bool halted_ = false;
  Pose pose_;
  Twist twist_;
  Twist commanded_;
  Pose desired_;
  double previous_theta_d_ = 0.0;
  std::optional<tracking::DynamicFeedbackState> xi_;
  std::optional<posture::SmoothTimeVaryingState> x_d_;
  tracking::DynamicFeedbackOutput xi_output_;
  posture::SmoothTimeVaryingOutput x_d_output_;
};

class FollowerModel {
 public:
  FollowerModel(const FollowerSpec& spec, double dt);

  /// Names of the robots compute() expects, in order (SBC: the leader; SSC:
  /// robot 1, robot 2).
  const std::vector<std::string>& leaders() const { return leaders_; }

  /// The input for step k (the next step) from the followed robots' states at
  /// t_k (pose and the input they hold over the step), in leaders() order;
  /// saturated to the spec's limits.
  Twist compute(long k, std::span<const formation::RobotState> leaders);
  void advance();

  /// Continues from `pose` at t_k: the next compute() is step k. For a
  /// realtime follower that held its input (or braked) over steps it was
  /// not commanded.
  void restart(long k, const Pose& pose);
  /// Takes what this follower computed in another process for step k, as
  /// if compute(k, leaders) had given it: its pose at t_k, its input, the
  /// law's input before its limits (when they changed it; else the input)
  /// and the followed robots' states. row() and ideal_pose() then describe
  /// that step (the leader's trace of a follower process).
  void observe(long k, const Pose& pose, const Twist& twist,
               std::span<const formation::RobotState> leaders,
               const std::optional<Twist>& commanded = std::nullopt);

  const std::string& name() const { return spec_.name; }
  const FollowerSpec& spec() const { return spec_; }
  long step() const { return k_; }
  const Pose& pose() const { return pose_; }
  const Twist& twist() const { return twist_; }
  /// The law's input of the last compute() before the limits scaled it.
  const Twist& commanded() const { return commanded_; }
  formation::RobotState state() const { return {pose_, twist_}; }
  /// Castor offset d [m].
  double d() const;

  /// The targets in force at time t [s]: the spec's, changed by every
  /// schedule entry with entry.t <= t, in order (Eq. 48).
  formation::SbcTarget sbc_target_at(double t) const;
  formation::SscTarget ssc_target_at(double t) const;

  /// Where this follower's castor point must be at t_k (the last compute())
  /// for the targets in force, given the followed robots' poses (in leaders()
  /// order): SBC p_l + l_d (cos(theta_l + phi_d), sin(theta_l + phi_d)); SSC
  /// the point at l_1d, l_2d from robots 1 and 2 (formation::ssc_formation_point,
  /// chosen by phi_1d if given, else phi_2d seen from robot 2, else nearest the
  /// current castor point).
  Point formation_point(std::span<const Pose> leaders) const;

  /// The pose this follower would have at t_k if the robots it follows were
  /// at `leaders_ideal`: its castor point at formation_point(leaders_ideal),
  /// its heading its own actual heading. Feeds the position error of robots
  /// further down the formation.
  Pose ideal_pose(std::span<const Pose> leaders_ideal) const;

  /// The trace row of the last compute(): ref = formation point from the
  /// actual poses given to compute(), formation_error = |castor - ref|,
  /// position_error = |castor - formation_point(leaders_ideal)|, separations
  /// and bearings to robot 1 (and 2).
  TraceRow row(std::span<const Pose> leaders_ideal) const;

  /// row(), ideal_pose() and the castor point of the last compute() at once,
  /// each sine, cosine and formation point computed once (the Recorder's
  /// per-step call); the same doubles as the three separately.
  struct Record {
    TraceRow row;
    Pose ideal_pose;
    Point castor;
  };
  Record record(std::span<const Pose> leaders_ideal) const;

 private:
  /// formation_point() with this follower's castor point given.
  Point formation_point(std::span<const Pose> leaders, Point castor) const;

  FollowerSpec spec_;
  double dt_;
  long k_ = 0;
  bool computed_ = false;
  std::vector<std::string> leaders_;
  Pose pose_;
  Twist twist_;
  Twist commanded_;
  std::vector<Pose> leader_poses_;  ///< as given to the last compute()
};

}  // namespace piconet
