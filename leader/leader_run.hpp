#pragma once
// The leader's run as the piconet master (DESIGN.md sections 3, 4 and 8),
// put together from its units: the Roster (joining, addressing, disconnects),
// one ClockPolicy (lockstep or realtime) and the Recorder that simulate()
// uses too. LeaderRun owns the run's life: the join timeout, progress lines,
// the live view's feed, the end (cancel to every follower, then traces and
// summary.json, also after an error or a signal, with every step completed
// so far). Every robot's trace is streamed to --out as it is recorded and
// flushed twice a second and at the end; summary.json is written at the end
// (atomically: the whole file or none).
//
// It reaches the network only through net::PeerNetwork and is fed the
// network's events by its owner (run_network() wires a net::Hub to it; a test
// wires a fake), all on one executor.

#include <boost/asio/any_io_executor.hpp>
#include <boost/asio/steady_timer.hpp>
#include <chrono>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "common/recorder.hpp"
#include "common/scenario.hpp"
#include "common/trace_stream.hpp"
#include "leader/clock_policy.hpp"
#include "leader/formation_plan.hpp"
#include "leader/roster.hpp"
#include "leader/terminal_progress.hpp"
#include "net/peer_network.hpp"
#include "net/realtime_link.hpp"
#include "net/session.hpp"
#include "view/live_view.hpp"

namespace piconet::leader {

struct NetworkOptions {
  std::optional<std::string> listen;  ///< overrides the scenario's transport.listen
  std::filesystem::path out;          ///< run directory (endpoint.txt, traces, summary.json)
  TraceFormat trace_format = TraceFormat::kCsv;  ///< --trace-format
  bool progress = false;                         ///< progress lines on stdout for scripts/piconet
  /// A progress line on stderr for a person (leader/terminal_progress.hpp):
  /// main() sets it when stderr is a terminal.
  bool terminal_progress = false;
  /// Close a connection that has not joined within this long [s].
  double handshake_timeout = 5.0;
  /// Lockstep: end the run when a level's replies take longer than this [s].
  /// Realtime: a follower that has not replied for this long is lost.
  double reply_timeout = 60.0;
  /// The live view to feed (`--view`), or none. Fed from a timer on the
  /// run's executor at the view's rate, never from the step itself.
  view::LiveView* view = nullptr;
  /// The link layer of each follower's session (net::HubOptions::make_link);
  /// empty = the ideal link.
  std::function<std::shared_ptr<net::LinkLayer>(const net::Peer&)> make_link;
  /// Realtime under link models: the wall-clock models every follower
  /// session carries (net/realtime_link.hpp; run_network() makes them and
  /// sets them as the hub's layers). The run binds each follower's session
  /// to its link and starts them when the run starts, stops them at its end
  /// (before its cancels) and writes their summary as summary.json's
  /// "links". Null: none.
  std::shared_ptr<net::RealtimeLinks> realtime_links;
  /// Authenticate every follower with these keys (net/auth.hpp); empty: no
  /// authentication, and then the leader listens on loopback only unless
  /// insecure_listen.
  net::KeyRing keys;
  /// Without keys: listen on a non-loopback endpoint anyway (warned once).
  bool insecure_listen = false;
  /// What the recorder keeps of the rows it streams to the traces: the newest
  /// per robot, so the leader's memory does not grow with the run (its
  /// summary's statistics are kept as it records); the tests keep them all
  /// to compare them with simulate()'s.
  RowRetention rows = RowRetention::kNewest;
  /// A run whose leadership moves (lockstep): this master's period
  /// (leader/master_period.hpp; the scenario is its formation). Null: none.
  const MasterPeriod* period = nullptr;
};

class LeaderRun {
 public:
  /// `bound` is the address the network listens on (for logs, endpoint.txt
  /// and summary.json); `shut_down` is called once every follower is gone
  /// after the end (or after a linger), to stop the network.
  LeaderRun(const boost::asio::any_io_executor& executor, const Scenario& scenario,
            const NetworkOptions& options, net::PeerNetwork& network, std::string bound,
            std::function<void()> shut_down);

  /// Checks that --out can be written (throws std::runtime_error naming the
  /// system error), opens every robot's trace there, prints "listening URI",
  /// writes endpoint.txt, arms the join timeout.
  void start();

  // The network's events.
  void on_connect(const net::Peer& peer) { roster_.on_connect(peer); }
  void on_frame(const net::Peer& peer, std::string body);
  void on_disconnect(const net::Peer& peer, const net::SessionEnd& why);

  /// An inform with `content_text` to every joined follower (a realtime
  /// master's handover of the robots it gathered, PROTOCOL.md section 15).
  void inform_all(const std::string& content_text);

  /// SIGINT or SIGTERM: the run ends with every completed step written.
  void interrupt(int signo);

  bool finished() const { return finished_; }
  int exit_code() const { return exit_code_; }
  const Recorder& recorder() const { return recorder_; }
  const Roster& roster() const { return roster_; }
  /// The run's summary.json as written (also without --out).
  const nlohmann::json& summary() const { return summary_; }
  /// A master's period that handed over: what it sent (none otherwise).
  std::optional<HandoverOutcome> handover() const;

 private:
  void start_run();
  void on_join_timeout();
  void end(int code, acl::ontology::CancelReason reason, std::string why);
  void write_outputs();
  /// Once: the linger ends and the owner stops the network.
  void shut_down();
  void do_flush();
  void do_progress();
  void print_progress();
  void do_view();
  view::ViewSnapshot view_snapshot(const char* phase) const;

  boost::asio::any_io_executor executor_;
  const Scenario& scenario_;
  NetworkOptions options_;
  net::PeerNetwork& network_;
  std::string bound_;
  std::function<void()> shut_down_;
  FormationPlan plan_;
  Recorder recorder_;
  Roster roster_;
  std::unique_ptr<ClockPolicy> clock_;
  boost::asio::steady_timer join_timer_;
  boost::asio::steady_timer progress_timer_;
  boost::asio::steady_timer linger_timer_;
  boost::asio::steady_timer view_timer_;
  boost::asio::steady_timer flush_timer_;
  std::unique_ptr<TraceFiles> trace_files_;  ///< the traces, written while the run goes
  /// A period: the traces of the robots out of the formation (written at the end).
  std::vector<std::pair<std::string, std::unique_ptr<TraceStream>>> standing_files_;
  std::string write_error_;  ///< the first failed write of a trace
  TerminalProgress terminal_;
  bool running_ = false;
  std::chrono::steady_clock::time_point run_started_;  ///< every follower joined
  double run_cpu_started_ = 0.0;                       ///< process CPU seconds then
  bool finished_ = false;
  bool shut_ = false;
  int exit_code_ = kExitOk;
  std::string error_;
  nlohmann::json summary_;
};

}  // namespace piconet::leader
