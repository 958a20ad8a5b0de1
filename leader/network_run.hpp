#pragma once
// The leader as the piconet master (DESIGN.md sections 3-4): listens, lets
// the scenario's followers join (subscribe -> agree with each one's
// parameters, or refuse with the reason), then runs the formation over the
// network:
//
// - lockstep: per step k and per level of the formation graph, an inform to
//   each follower of the level with the states and inputs of the robots it
//   follows at t_k; the next level starts when every reply of this one is in
//   (a reply carries the follower's input over step k, which the next level
//   needs). The trajectories equal simulate()'s to the last bit.
// - realtime: a tick every 1/rate_hz s on a steady clock; each follower gets
//   the newest states of the robots it follows; nobody waits. Deadline
//   misses and latencies are counted for summary.json ("realtime").
//
// The leader's traces hold every robot. The run ends with cancel to every
// follower, then traces and summary.json are written (also after an error
// or a signal, with every step completed so far).

#include <filesystem>
#include <optional>
#include <string>

#include "common/scenario.hpp"

namespace piconet::view {
class LiveView;
}

namespace piconet::leader {

struct NetworkOptions {
  std::optional<std::string> listen;  ///< overrides the scenario's transport.listen
  std::filesystem::path out;          ///< run directory (endpoint.txt, traces, summary.json)
  bool progress = false;              ///< progress lines on stdout for scripts/piconet
  /// A progress line on stderr for a person (leader/terminal_progress.hpp):
  /// main() sets it when stderr is a terminal.
  bool terminal_progress = false;
  /// Close a connection that has not joined within this long [s].
  double handshake_timeout = 5.0;
  /// Lockstep: end the run when a level's replies take longer than this [s].
  /// Realtime: a follower that has not replied for this long is lost.
  double reply_timeout = 60.0;
  /// The live view to feed (`--view`), or none. Fed from a timer on the
  /// run's io_context at the view's rate, never from the step itself.
  view::LiveView* view = nullptr;
};

/// Process exit codes of a network run.
enum ExitCode : int {
  kExitOk = 0,
  kExitRunFailed = 1,    ///< join timeout, a follower lost in lockstep, ...
  kExitInterrupted = 6,  ///< SIGINT or SIGTERM
};

/// Runs the scenario as the piconet master on one io_context thread and
/// returns the exit code. Throws net::NetError / net::EndpointError when it
/// cannot listen.
int run_network(const Scenario& scenario, const NetworkOptions& options);

}  // namespace piconet::leader
