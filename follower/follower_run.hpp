#pragma once
// A follower process (a piconet slave): joins the formation with a
// `subscribe`, learns its parameters from the `agree`, then for every step the
// leader relays computes its input with the same FollowerModel that
// simulate() uses, integrates its own kinematics, answers with its state, and
// writes its own trace. Ends on `cancel` (exit 0), on a refusal, a leader that
// vanishes or falls silent, or SIGINT/SIGTERM (non-zero), its trace flushed
// in every case.

#include <chrono>
#include <filesystem>
#include <string>

namespace piconet::follower {

struct Options {
  std::string name;           ///< the follower's robot name in the scenario
  std::string connect;        ///< the leader's endpoint URI
  std::filesystem::path out;  ///< directory of trace_<name>.csv; empty: none
  std::string adapter;        ///< rfcomm: local adapter "hciN"; empty: any
  std::chrono::milliseconds connect_timeout{10000};
  /// Lockstep: give up when the leader says nothing for this long (the
  /// leader may wait for other followers to join before the first step).
  /// Realtime: give up after this long without a command (the follower has
  /// braked after stale_after already).
  std::chrono::milliseconds leader_timeout{60000};
};

/// Process exit codes.
enum ExitCode : int {
  kExitOk = 0,           ///< the leader ended the run with cancel
  kExitError = 1,        ///< a local error (cannot write the trace, bad option)
  kExitRefused = 3,      ///< the leader refused the join
  kExitLeaderLost = 4,   ///< the leader vanished, fell silent or was not understood
  kExitConnect = 5,      ///< could not connect
  kExitInterrupted = 6,  ///< SIGINT or SIGTERM
};

/// Runs the follower to its end on one io_context thread; returns the exit
/// code. Every notable event is one log line (spdlog).
int run(const Options& options);

}  // namespace piconet::follower
