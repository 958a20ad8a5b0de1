#pragma once
// The lockstep clock (DESIGN.md section 3): per step k and per level of the
// formation graph, an inform to each follower of the level with the states
// and inputs at t_k of the robots it follows; the next level starts when
// every reply of this one is in (a reply carries the follower's input over
// step k, which the next level needs). Once the last level has answered, every
// follower's row is recorded in formation_order() from what it reported, with
// the calls simulate() makes, and the leader advances.
//
// Under a link model (common/link/lockstep_links.hpp) the clock runs step
// k's message sequence of simulate() at the start of the step, with
// placeholder states (which step's state each follower holds does not depend
// on the values), and sends each follower, instead of the states at t_k, the
// states of the steps the model has delivered by t_k, which it keeps, with
// the step's `link` (PROTOCOL.md section 11): the action and each state's
// step. Rows get the link columns and summary.json the "links" section, the
// same as simulate()'s. Nothing waits for a simulated delay.
//
// A master's period of a run whose leadership moves (RunContext::period,
// leader/master_period.hpp) runs simulate_leadership()'s sequence for its
// formation: the steps from the period's first, the links always, losses,
// changes and the silence check; a handover sends every follower `inform
// (handover ...)` and ends the run with `cancel (end :reason handover)`
// (handover() then says what was sent).
//
// A reply is taken only for the step and level awaited from its follower:
// :k, :t (bit for bit) and :in-reply-to must be the step's, the status
// `tracking`. Anything else is answered not-understood naming the field and
// ignored; the step then waits for a correct reply, until reply_timeout.

#include <boost/asio/steady_timer.hpp>
#include <chrono>
#include <deque>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "common/leadership/master_watch.hpp"
#include "common/link/lockstep_links.hpp"
#include "common/robot_model.hpp"
#include "leader/clock_policy.hpp"

namespace piconet::leader {

class LockstepClock final : public ClockPolicy {
 public:
  explicit LockstepClock(const RunContext& context);

  void start() override;
  void on_reply(std::size_t i, const acl::ontology::StepReply& reply,
                const acl::ontology::Envelope& envelope) override;
  void on_lost(std::size_t i, const std::string& why) override;
  void stop() override;
  long step() const override { return static_cast<long>(k_); }
  std::string_view clock() const override { return "lockstep"; }
  /// Under a link model: "links", as simulate() writes it; a master's
  /// period: "leadership" (its period, the handovers it made, the changes
  /// it skipped).
  void summarize(nlohmann::json& extra) const override;

  /// A period that handed over: what it sent.
  std::optional<HandoverOutcome> handover() const override { return handover_; }
  /// A period: the rows of a robot out of the formation over the steps run
  /// (its pose, the master column), as simulate_leadership() writes them.
  std::vector<TraceRow> standing_rows(const std::string& robot) const override;

 private:
  using Clock = std::chrono::steady_clock;
  /// One follower's part of the running step.
  struct Follower {
    bool awaited = false;            ///< sent step k_, no reply taken yet
    formation::RobotState state;     ///< reported at t_k: pose and input over step k
    std::optional<Twist> commanded;  ///< the law's input before the limits, when they changed it
  };

  void start_step();
  void send_level();
  void complete_step();
  void arm_reply_timer();
  /// The states at t_k of the robots follower i follows.
  void gather(std::size_t i);
  /// Under a link model: step k_'s content for follower i.
  void encode_linked_step(std::size_t i);
  /// Keeps robot r's state of step k_; drops those no follower can be
  /// given any more (a follower's held step never decreases).
  void keep(std::size_t robot, const formation::RobotState& state);
  void forget_old_states();
  /// A period, at the start of step k_: a loss or a change due. True when a
  /// handover was made (the step is not run).
  bool leadership_before_step();
  /// A period, once step k_ is recorded: the silence check.
  void leadership_after_step();
  /// A period: hands over to `due_` before step k_.
  void hand_over();

  RunContext context_;
  LeaderModel leader_;
  std::vector<FollowerModel> observers_;  ///< fed each follower's report: its rows are simulate()'s
  std::vector<Follower> followers_;
  std::vector<formation::RobotState> state_;  ///< robot index -> state at t_k this step
  std::vector<formation::RobotState> given_;  ///< scratch
  std::optional<link::LockstepLinks> links_;  ///< under a link model
  /// Under a link model, per robot: its states from step kept_from_[r] on.
  std::vector<std::deque<formation::RobotState>> kept_;
  std::vector<std::int64_t> kept_from_;
  boost::asio::steady_timer reply_timer_;
  bool reply_timer_armed_ = false;
  Clock::time_point level_deadline_;
  std::int64_t k_ = 0;
  int level_ = 1;
  std::size_t pending_ = 0;
  std::string reply_with_;  ///< step-K of the running step
  std::string step_text_;   ///< the content of the step being sent
  bool stopped_ = false;

  // A master's period (context_.period): what it decides step by step.
  const MasterPeriod* period_ = nullptr;
  std::optional<leadership::MasterWatch> watch_;
  std::optional<leadership::Due> due_;  ///< the handover to make
  std::optional<HandoverOutcome> handover_;
};

}  // namespace piconet::leader
