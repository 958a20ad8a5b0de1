#pragma once
// The realtime clock (DESIGN.md section 3): a tick every 1/rate_hz s on the
// steady clock; each tick computes the leader's step and sends every active
// follower the newest states of the robots it follows, carried forward to t_k
// with their inputs; nobody waits. A follower's reply is recorded when it
// arrives, against the states that were relayed to it for that step.
// Deadline misses (a tick later than one period, a reply not in by the next
// tick) and latencies are counted for summary.json's "realtime" section. A
// follower silent for reply_timeout is lost; the run carries on without it,
// and the followers of a lost robot are released (cancel, peer-lost).
//
// Rejoining (acl/PROTOCOL.md section 5, "Rejoining"): a follower whose
// connection ends (or that falls silent) is first `away` for the scenario's
// transport.rejoin_within. Meanwhile the robots that follow it get steps
// with `:link` once its newest state is older than their stale_after: their
// stale_policy's action (hold, brake, extrapolate) with the step each state
// is of, as in lockstep under a link model; the leader's traces of them
// carry data_age and stale_action. When it joins again its agree starts it
// from its current pose (its subscribe's :pose, else the leader's newest
// state of it moved over that state's step, at rest since). Not back in
// time, it is lost and its followers are released. summary.json's
// network.rejoins lists every gap.
//
// A master's period of a run whose leadership moves (RunContext::period,
// leader/master_period.hpp; in realtime a robot takes over when its master
// falls silent): the ticks count from the period's first step, every row
// has the master column, the robots out of the formation stand still, and
// summary.json has the period's "leadership".
//
// A reply is taken only for a step sent to its follower and not answered yet
// (a newer one than its last reply): :t and :in-reply-to must be that step's.
// A braking state (no :in-reply-to) says where the follower stopped.

#include <boost/asio/steady_timer.hpp>
#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "common/robot_model.hpp"
#include "leader/clock_policy.hpp"

namespace piconet::leader {

class RealtimeClock final : public ClockPolicy {
 public:
  explicit RealtimeClock(const RunContext& context);

  void start() override;
  void on_reply(std::size_t i, const acl::ontology::StepReply& reply,
                const acl::ontology::Envelope& envelope) override;
  void on_lost(std::size_t i, const std::string& why) override;
  void on_away(std::size_t i, const std::string& why) override;
  Pose on_rejoin(std::size_t i, const std::optional<Pose>& pose) override;
  void stop() override;
  long step() const override { return static_cast<long>(k_); }
  std::string_view clock() const override { return "realtime"; }
  void summarize(nlohmann::json& extra) const override;
  std::vector<TraceRow> standing_rows(const std::string& robot) const override;

 private:
  using Clock = std::chrono::steady_clock;
  /// What was sent to a follower for one step.
  struct Sent {
    std::vector<formation::RobotState> leaders;  ///< the states relayed
    Clock::time_point steady;
    double wall = 0.0;
    LinkColumns link;  ///< the data's age and what the step said to do with it
  };
  /// One time a follower was away (summary.json's network.rejoins).
  struct Gap {
    std::size_t follower = 0;
    std::string why;
    std::int64_t lost_k = 0;
    Clock::time_point lost;
    std::optional<std::int64_t> rejoined_k;
    double seconds = 0.0;   ///< lost -> rejoined on the steady clock
    std::string pose_from;  ///< "subscribe" or "leader"
    Pose pose;              ///< the agree's initial pose
  };
  struct Follower {
    std::optional<formation::RobotState>
        state;  ///< newest reported: pose at t_k, input over step k
    std::int64_t state_k = -1;
    std::map<std::int64_t, Sent> sent;  ///< recent steps only
    std::int64_t replied_k = -1;        ///< newest step answered
    Clock::time_point heard;            ///< the newest reply (or the run's start)
  };

  void on_tick();
  /// Robot's newest state carried forward to t_k.
  formation::RobotState state_of(std::size_t robot) const;
  /// A lost follower among those follower i follows.
  std::optional<std::size_t> lost_leader(std::size_t i) const;
  /// The step robot's newest state is of (k_ for the leader, 0 before any).
  std::int64_t held_k(std::size_t robot) const;

  RunContext context_;
  LeaderModel leader_;
  formation::RobotState leader_state_;
  std::vector<FollowerModel> observers_;
  std::vector<Follower> followers_;
  std::vector<StalePolicy> policy_;  ///< per follower
  std::vector<double> stale_after_;  ///< per follower [s]
  std::vector<Gap> gaps_;
  boost::asio::steady_timer tick_timer_;
  Clock::time_point started_;
  Clock::duration period_{};
  std::int64_t k_ = 0;
  const MasterPeriod* leadership_ = nullptr;  ///< a master's period, or none
  std::int64_t first_ = 0;                    ///< the first step (a period's)
  long ticks_ = 0;
  long leader_overruns_ = 0;
  long late_replies_ = 0;
  /// Replies to a step older than the window of steps kept, dropped.
  long replies_past_window_ = 0;
  std::vector<double> latency_;
  /// The round trips, per follower (summary.json realtime.round_trip is
  /// all of them, round_trip_by_follower each follower's; the followers are
  /// sent to in formation order within a tick). With tick_lateness (how late
  /// each tick's timer fired) and tick_work (how long the tick's own work
  /// took: the leader's step, its row, encoding and sending every
  /// follower's step) they say where a round trip goes.
  std::vector<std::vector<double>> round_trip_by_;
  std::vector<double> tick_late_, tick_work_;
  std::string step_text_;
  bool stopped_ = false;
};

}  // namespace piconet::leader
