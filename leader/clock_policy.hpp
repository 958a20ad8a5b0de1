#pragma once
// How the leader's run advances in time (DESIGN.md section 3), one policy per
// clock mode, each with its own per-follower state:
//   - LockstepClock (leader/lockstep_clock.hpp): step k ends when every
//     follower has answered it, one exchange per level of the formation; the
//     run equals simulate() to the last bit.
//   - RealtimeClock (leader/realtime_clock.hpp): a tick every 1/rate_hz s of
//     the steady clock; nobody waits.
// A policy computes the leader's own step, relays states through the
// Roster, checks each reply against the step it answers, feeds the Recorder
// the same calls simulate() makes, and ends the run through RunContext::end.

#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <boost/asio/any_io_executor.hpp>
#include <nlohmann/json.hpp>

#include "acl/ontology.hpp"
#include "common/recorder.hpp"
#include "common/scenario.hpp"
#include "leader/formation_plan.hpp"
#include "leader/master_period.hpp"
#include "leader/roster.hpp"

namespace piconet::leader {

/// Process exit codes of a network run.
enum ExitCode : int {
  kExitOk = 0,
  kExitRunFailed = 1,    ///< join timeout, a follower lost in lockstep, ...
  kExitInterrupted = 6,  ///< SIGINT or SIGTERM
};

/// What a policy works with; all of it outlives the policy.
struct RunContext {
  boost::asio::any_io_executor executor;
  const Scenario& scenario;
  const FormationPlan& plan;
  Roster& roster;
  Recorder& recorder;
  /// Ends the run (the owner sends cancel with `reason` and writes the
  /// outputs); called at most once by a policy.
  std::function<void(int exit_code, acl::ontology::CancelReason reason, const std::string& why)>
      end;
  /// Lockstep: the run ends when a level's replies take longer than this [s].
  /// Realtime: a follower that has not replied for this long is lost.
  double reply_timeout = 60.0;
  /// A run whose leadership moves (lockstep only): this master's period
  /// (leader/master_period.hpp); null for every other run.
  const MasterPeriod* period = nullptr;
};

class ClockPolicy {
 public:
  virtual ~ClockPolicy() = default;
  /// Every follower has joined: step 0 begins (from the executor, not from
  /// this call).
  virtual void start() = 0;
  /// A state reply of follower i from its conversation (the roster checked
  /// the robot's name and :conversation-id).
  virtual void on_reply(std::size_t i, const acl::ontology::StepReply& reply,
                        const acl::ontology::Envelope& envelope) = 0;
  /// Follower i is gone.
  virtual void on_lost(std::size_t i, const std::string& why) = 0;
  /// Realtime: follower i's connection ended and its place is kept for a
  /// rejoin (Roster::away()).
  virtual void on_away(std::size_t i, const std::string& why) {
    (void)i;
    (void)why;
  }
  /// Realtime: follower i joins again; `pose` is the subscribe's when it
  /// gave one. Returns the pose its new agree starts it from.
  virtual Pose on_rejoin(std::size_t i, const std::optional<Pose>& pose) {
    (void)i;
    return pose.value_or(Pose{});
  }
  /// Cancels the policy's timers; nothing runs afterwards.
  virtual void stop() = 0;
  /// The step the run is at (N + 1 once step N is done).
  virtual long step() const = 0;
  /// "lockstep" or "realtime" (summary.json's clock).
  virtual std::string_view clock() const = 0;
  /// The policy's own sections of summary.json (realtime: "realtime").
  virtual void summarize(nlohmann::json& extra) const { (void)extra; }
  /// A master's period that handed over: what it sent (lockstep).
  virtual std::optional<HandoverOutcome> handover() const { return std::nullopt; }
  /// A master's period: the rows of a robot out of the formation over the
  /// steps run (its pose, the master column), as simulate_leadership()
  /// writes them.
  virtual std::vector<TraceRow> standing_rows(const std::string& robot) const {
    (void)robot;
    return {};
  }
};

/// The policy of the scenario's clock mode.
std::unique_ptr<ClockPolicy> make_clock_policy(const RunContext& context);

}  // namespace piconet::leader
