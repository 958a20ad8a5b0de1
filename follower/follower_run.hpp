#pragma once
// A follower process (a piconet slave), put together from its units (DESIGN.md
// section 8): the link to the leader (follower/leader_link.hpp), the step
// (follower/follower_step.hpp: the same FollowerModel as simulate()), and its
// trace. It joins the formation with a `subscribe`, checks the `agree` as
// strictly as a scenario file, then answers every step the leader relays;
// it ends on `cancel` (exit 0), on a refusal, on a leader that vanishes,
// falls silent or sends what cannot be acted on, or on SIGINT/SIGTERM
// (non-zero), its trace written in every case once it has its agree: streamed
// while it runs, flushed twice a second and at every end.
//
// Realtime, once it has its agree, a connection that ends (not on a frame
// that failed authentication) is not the end: the robot drives on under its
// own model (braking after stale_after) and the follower connects again with
// backoff (kFirstRetry doubling to kMaxRetry) until leader_timeout has passed
// since it last heard the leader; it joins with a subscribe that carries its
// pose and goes on from the leader's next step (PROTOCOL.md section 5,
// "Rejoining").
//
// A run whose leadership moves (its agree's :succession, PROTOCOL.md section
// 15; lockstep): the master sends `inform (handover ...)` instead of the next
// step, then `cancel (end :reason handover)`. The follower checks it (the next
// step's k, a robot of the line, its own pose bit for bit), and then leaves
// when it is out of the formation (exit 0), or hands itself to its owner
// when it is the new master (Takeover::take_over, exit 0), or else connects
// to the new master's endpoint, joins with its pose at the handover and goes
// on from the handover's step under the new agree's law, its trace the same
// file. Connecting there is retried with backoff until the succession's
// deadline.
//
// Realtime with a :succession, a master is lost when the follower has heard
// nothing from it for the succession's lost-after: the follower then tries
// the candidates of the line in order (those not known lost, with an
// endpoint in the agree), joining each with its pose; a candidate that can
// not be reached, closes the connection or sends no agree within the
// deadline is lost too. Reaching itself in the line (a candidate), it takes
// over (Takeover::take_over with a handover it makes: :k its next step,
// :why lost, :robots its own state and the master's newest). The new
// master's agree gives the law it goes on with from its pose.

#include <boost/asio/any_io_executor.hpp>
#include <boost/asio/steady_timer.hpp>
#include <chrono>
#include <filesystem>
#include <functional>
#include <optional>
#include <set>
#include <string>
#include <utility>

#include "acl/ontology.hpp"
#include "acl/representation.hpp"
#include "common/trace_stream.hpp"
#include "follower/follower_step.hpp"
#include "follower/leader_link.hpp"

namespace piconet::follower {

struct Options {
  std::string name;           ///< the follower's robot name in the scenario
  std::string connect;        ///< the leader's endpoint URI
  std::filesystem::path out;  ///< directory of trace_<name>.csv (or .npy); empty: none
  TraceFormat trace_format = TraceFormat::kCsv;  ///< --trace-format
  std::string adapter;                           ///< rfcomm: local adapter "hciN"; empty: any
  std::chrono::milliseconds connect_timeout{10000};
  /// Lockstep: give up when the leader says nothing for this long (the
  /// leader may wait for other followers to join before the first step).
  /// Realtime: give up after this long without a command (the follower has
  /// braked after stale_after already). Longer than the leader's reply
  /// timeout (60 s), so that a run stalled by another follower ends by the
  /// leader's cancel (exit 0), not by this timeout.
  std::chrono::milliseconds leader_timeout{90000};
  /// The session's link layer (net::SessionOptions::link); null = ideal.
  std::shared_ptr<net::LinkLayer> link;
  /// The representation asked for at join (--encoding).
  acl::Representation encoding = acl::Representation::kString;
  /// Authenticate the leader and every frame with these keys (net/auth.hpp);
  /// empty: none.
  net::KeyRing keys;
  /// A robot of the line of succession: the endpoint it listens on once it
  /// is master (bound before it joins), sent in its subscribe's :listen.
  std::optional<std::string> listen;
  /// Joins a master that has taken over (the old master, which follows it
  /// after a scheduled change): its subscribe carries this pose and its
  /// first step is first_step (PROTOCOL.md section 15).
  std::optional<Pose> join_pose;
  std::int64_t first_step = 0;
  /// How long the joins of a handover may take (the agree's
  /// succession :deadline once known).
  std::chrono::milliseconds handover_deadline{30000};
};

/// What the owner of a candidate's FollowerRun does at a handover
/// (follower/candidate.hpp).
struct Takeover {
  /// Every handover this robot is told of, from `master`, before it acts on
  /// it (a candidate follows the formations it would lead): an empty text,
  /// or why the handover cannot be followed (the follower then leaves).
  std::function<std::string(const acl::ontology::Handover& handover, const std::string& master)>
      told;
  /// The digest of the scenario the candidate was started with (to compare
  /// with the agree's :succession :digest); empty: not a candidate.
  std::string digest;
  /// The handover names this robot: it is the master from handover.k on (its
  /// follower run has ended with exit 0 and its trace closed).
  std::function<void(const acl::ontology::Handover& handover)> take_over;
};

/// Process exit codes.
enum ExitCode : int {
  kExitOk = 0,           ///< the leader ended the run with cancel
  kExitError = 1,        ///< a local error (cannot write the trace, bad option)
  kExitRefused = 3,      ///< the leader refused the join
  kExitLeaderLost = 4,   ///< the leader vanished, fell silent, was not understood or sent
                         ///< what cannot be acted on (a bad agree, a step out of order)
  kExitConnect = 5,      ///< could not connect
  kExitInterrupted = 6,  ///< SIGINT or SIGTERM
};

class FollowerRun {
 public:
  /// `on_finished` runs once the run has ended (the owner stops what else
  /// it keeps running, e.g. its signal wait).
  FollowerRun(const boost::asio::any_io_executor& executor, Options options, LeaderLink& link,
              std::function<void()> on_finished = {}, Takeover takeover = {});

  /// Checks that --out can be written (throws std::runtime_error naming the
  /// system error), then connects.
  void start();
  /// SIGINT or SIGTERM: leaves the formation with cancel.
  void interrupt(int signo);

  bool finished() const { return finished_; }
  int exit_code() const { return exit_code_; }
  /// The step, once the agree has been taken.
  const FollowerStep* step() const { return step_ ? &*step_ : nullptr; }
  /// Times it joined again after its connection ended.
  int rejoins() const { return rejoins_; }
  /// Handovers it went through to another master.
  int handovers() const { return handovers_; }

  /// Realtime reconnection backoff: the first wait, doubled up to the last.
  static constexpr std::chrono::milliseconds kFirstRetry{100};
  static constexpr std::chrono::milliseconds kMaxRetry{2000};

 private:
  void on_received(acl::ontology::Received received);
  void on_assignment(const acl::ontology::Received& received,
                     const acl::ontology::Assignment& assignment);
  void on_step(const acl::ontology::Received& received, acl::ontology::Step step);
  /// An inform (handover) from the master: checked, kept for its cancel.
  void on_handover(const acl::ontology::Received& received, acl::ontology::Handover handover);
  /// The master's cancel after its handover: leave, take over, or go to
  /// the new master.
  void follow_handover();
  /// The handover's new agree: the law from the handover's step on.
  void on_handover_agree(const acl::ontology::Received& received,
                         const acl::ontology::Assignment& assignment);
  /// Realtime with a succession: the master's silence is watched.
  void arm_master_timer();
  /// Realtime: the master (or the candidate tried) is lost; the next of
  /// the line is tried, or this robot takes over.
  void master_lost(const std::string& why);
  void try_next_candidate();
  /// Realtime: the agree of the candidate tried.
  void on_candidate_agree(const acl::ontology::Received& received,
                          const acl::ontology::Assignment& assignment);
  /// The agree of a new master (`master`): checked against the run it
  /// joined first and its own pose, then its law from step `first` on.
  /// False when it is not taken (the follower has left).
  bool take_new_master_agree(const acl::ontology::Received& received,
                             const acl::ontology::Assignment& assignment, const std::string& master,
                             std::int64_t first);
  bool watches_master() const;
  void act_realtime();
  /// A step that cannot be acted on (a value out of bounds, out of order,
  /// the law's input unusable): exit 4 with a cancel (error) naming why.
  void cannot_act(const StepError& e);
  void unexpected(const acl::ontology::Received& received, const std::string& what);
  void arm_stale_timer();
  /// The connection ended: a realtime rejoin, or the end (exit 4).
  void on_link_ended(const std::string& why, bool refused);
  /// The next connection attempt after the backoff.
  void retry(const std::string& why);
  void arm_silence_timer();
  /// Ends the run: a cancel to the leader when `leave` says why.
  void finish(int code, const std::string& why,
              std::optional<acl::ontology::Cancellation> leave = std::nullopt);
  /// Rows acted on since the last call go to the trace stream.
  void stream_rows();
  void do_flush();
  void close_trace();

  boost::asio::any_io_executor executor_;
  Options options_;
  LeaderLink& link_;
  std::function<void()> on_finished_;
  boost::asio::steady_timer silence_timer_;
  std::chrono::steady_clock::time_point last_heard_;  ///< newest frame from the leader
  boost::asio::steady_timer stale_timer_;
  boost::asio::steady_timer flush_timer_;
  boost::asio::steady_timer retry_timer_;
  std::chrono::milliseconds backoff_ = kFirstRetry;
  bool rejoining_ = false;  ///< its connection ended; joining again
  int rejoins_ = 0;
  Takeover takeover_;
  /// The handover told, until its cancel; then the one being followed.
  std::optional<acl::ontology::Handover> handover_;
  bool handing_over_ = false;                           ///< connecting to the new master
  std::chrono::steady_clock::time_point handover_due_;  ///< its deadline
  int handovers_ = 0;
  // Realtime with a succession.
  boost::asio::steady_timer master_timer_;
  std::string master_;                  ///< the master followed (the agree's sender)
  std::string trying_;                  ///< the candidate being joined
  std::set<std::string> lost_masters_;  ///< masters and candidates known lost
  std::chrono::steady_clock::time_point attempt_due_;
  /// The master's newest state in a step (when this robot follows it).
  std::optional<acl::ontology::RobotReport> master_state_;
  std::unique_ptr<TraceStream> trace_;  ///< trace_<name>.csv, written while the run goes
  std::size_t streamed_ = 0;            ///< rows appended to trace_
  std::optional<FollowerStep> step_;
  /// Realtime: the newest step not yet acted on (frames that arrived in one
  /// read are delivered one after the other; only the last one is acted on).
  std::optional<std::pair<std::string, acl::ontology::Step>> pending_;
  bool act_posted_ = false;
  bool braking_ = false;
  bool finished_ = false;
  int exit_code_ = kExitOk;
  double cpu_at_agree_ = 0.0;  ///< process CPU seconds when the agree was taken
};

/// Runs the follower to its end on one io_context thread (with SIGINT and
/// SIGTERM handled); returns the exit code.
int run(const Options& options);

}  // namespace piconet::follower
