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
// A reply is taken only for a step sent to its follower and not answered yet
// (a newer one than its last reply): :t and :in-reply-to must be that step's.
// A braking state (no :in-reply-to) says where the follower stopped.

#include <boost/asio/steady_timer.hpp>
#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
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
  void stop() override;
  long step() const override { return static_cast<long>(k_); }
  std::string_view clock() const override { return "realtime"; }
  void summarize(nlohmann::json& extra) const override;

 private:
  using Clock = std::chrono::steady_clock;
  /// What was sent to a follower for one step.
  struct Sent {
    std::vector<formation::RobotState> leaders;  ///< the states relayed
    Clock::time_point steady;
    double wall = 0.0;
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

  RunContext context_;
  LeaderModel leader_;
  formation::RobotState leader_state_;
  std::vector<FollowerModel> observers_;
  std::vector<Follower> followers_;
  boost::asio::steady_timer tick_timer_;
  Clock::time_point started_;
  Clock::duration period_{};
  std::int64_t k_ = 0;
  long ticks_ = 0;
  long leader_overruns_ = 0;
  long late_replies_ = 0;
  std::vector<double> latency_, round_trip_;
  std::string step_text_;
  bool stopped_ = false;
};

}  // namespace piconet::leader
