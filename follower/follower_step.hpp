#pragma once
// A follower's step (DESIGN.md section 8; acl/PROTOCOL.md section 6): from
// the leader's assignment and each step it relays, the follower's input by
// the same FollowerModel that simulate() uses, its own trace row, and the
// state reply. No I/O and no clock: the process (follower/follower_run.hpp)
// decides when a step is acted on.
//
// - lockstep: every step in order, none skipped; under a link model the
//   step's `link` says what to do (PROTOCOL.md section 11): fresh: the law
//   on the states given; extrapolate: the law on each state moved to t_k
//   along its held twist over t_k - held * dt; hold: the previous input;
//   brake and waiting: (0, 0);
// - realtime: the newest step only; over the steps it did not hear about the
//   robot moved with its held input (or (0, 0) after braking), integrated
//   one step of dt at a time (at most kMaxCatchUp steps); a step older than
//   the last one acted on is dropped. While a robot it follows is away
//   (PROTOCOL.md section 5, "Rejoining") the step's `link` says what to do,
//   as in lockstep.
// A follower that senses (its agree's `sensing`, PROTOCOL.md section 14;
// lockstep only) steps its observer at every step on the true poses at t_k
// (the step's `seen` under a link model, else its `robots`), and its law takes
// the estimates when its mode says so, the calls simulate() makes
// (common/estimation/sensing_step.hpp).

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "acl/ontology.hpp"
#include "common/estimation/follower_observer.hpp"
#include "common/robot_model.hpp"
#include "common/trace.hpp"

namespace piconet::follower {

/// A step the follower cannot act on (out of order in lockstep, a robot's
/// state missing); what() names the step and the rule.
class StepError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The law's input for a step is not finite or beyond the bounds of
/// acl/bounds.hpp (e.g. a gain of 1e308): the step is not acted on and the
/// follower has braked; what() names the step, the law and the field.
class LawError : public StepError {
 public:
  using StepError::StepError;
};

class FollowerStep {
 public:
  /// Checks the assignment as strictly as a scenario file (validate() of
  /// common/scenario.hpp, paths under "agree"), and that it is for `name`.
  /// Throws ScenarioError or std::invalid_argument naming what is wrong.
  FollowerStep(const std::string& name, const acl::ontology::Assignment& assignment);
  /// The same for a robot that joins at step `first_step` (a master that
  /// took over, PROTOCOL.md section 15): from the agree's initial pose at
  /// that step, the first step due.
  FollowerStep(const std::string& name, const acl::ontology::Assignment& assignment,
               std::int64_t first_step);

  const acl::ontology::Assignment& assignment() const { return assignment_; }
  bool realtime() const { return assignment_.clock.mode == ClockSpec::Mode::kRealtime; }

  /// Realtime: at most this many missed steps are integrated with a held
  /// input that is not (0, 0); a longer jump is the leader's error.
  static constexpr std::int64_t kMaxCatchUp = 100'000;

  /// Every step is first checked for bounds (acl/bounds.hpp: k within
  /// 0 .. steps, t = k dt, poses and inputs); a value out of them throws
  /// StepError naming the field, and the step is not acted on.
  /// Lockstep: acts on step k, which must be the next one. Throws StepError.
  acl::ontology::StepReply lockstep(const acl::ontology::Step& step);
  /// Realtime: acts on the newest step; nullopt for a step older than the
  /// last one acted on. Throws StepError.
  std::optional<acl::ontology::StepReply> realtime(const acl::ontology::Step& step);
  /// Realtime: the follower stops; the state reply that says so (the pose it
  /// has reached, input (0, 0), :k the last step acted on).
  acl::ontology::StepReply brake();

  /// The next step due (lockstep) or the one after the last acted on.
  std::int64_t next_k() const { return next_k_; }
  /// The robot's pose in its own model (where the last step acted on took
  /// it; at rest there after brake()).
  const Pose& pose() const { return model_.pose(); }
  /// This follower's own trace: simulate()'s rows of this robot, but for the
  /// position error, which needs the mission reference only the leader has.
  /// The rows since the last forget_rows().
  const std::vector<TraceRow>& rows() const { return rows_; }
  /// Drops the rows held (a process that has streamed them to its trace):
  /// its memory does not grow with the run.
  void forget_rows() {
    forgotten_ += rows_.size();
    rows_.clear();
  }
  /// Rows recorded so far, forgotten or not.
  std::size_t rows_recorded() const { return forgotten_ + rows_.size(); }

 private:
  acl::ontology::StepReply act(const acl::ontology::Step& step);
  acl::ontology::StepReply act_without_law(const acl::ontology::Step& step);
  /// The followed robots' states of `step` into leaders_, in the law's order
  /// (extrapolated to t_k when its link action says so).
  void gather(const acl::ontology::Step& step);
  void check(const acl::ontology::Step& step) const;
  /// A sensing follower: steps the observer on the step's true poses;
  /// whether the law takes the estimates. False without sensing.
  bool sense(const acl::ontology::Step& step);

  std::string name_;
  acl::ontology::Assignment assignment_;
  FollowerModel model_;
  std::optional<estimation::FollowerObserver> observer_;  ///< when it senses
  std::vector<Pose> seen_;                                ///< scratch
  std::vector<formation::RobotState> leaders_;            ///< scratch
  std::vector<Pose> poses_;                               ///< scratch
  std::vector<TraceRow> rows_;
  std::size_t forgotten_ = 0;  ///< rows dropped by forget_rows()
  std::int64_t next_k_ = 0;
  Twist held_;           ///< the input of the last step acted on
  bool braked_ = false;  ///< the held input is (0, 0) until the next step
};

}  // namespace piconet::follower
