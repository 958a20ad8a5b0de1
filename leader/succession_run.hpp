#pragma once
// A robot's process in a piconet whose leadership moves (acl/PROTOCOL.md
// section 15, README "Leadership that moves"; lockstep). The process takes
// the roles its robot is given, one after the other, on one io_context:
//   - master of a period (leader/master_period.hpp): a LeaderRun over a hub
//     on its endpoint, writing the period's traces and summary.json in
//     MASTERS_OUT/master_from_<k>/ (k: the period's first step);
//   - follower: a FollowerRun joined to the master of the period, its own
//     trace in its --out (from the second follower period on in
//     OUT/from_<k>/).
// The leader process starts as the master of the first period; when it
// hands over and old_master is `follow`, it joins the new master with its
// pose at the handover. A candidate (a robot of the line of succession,
// `follower --scenario FILE --listen URI`) binds its endpoint before it
// joins, tells it in its subscribe's :listen, follows the formations of
// every handover it is told of (common/leadership/handover.hpp, the same
// function simulate() calls) and, named by one, runs the next period as
// master on that endpoint: the robots that were connected to it queue in
// its listener's backlog until it accepts them.
//
// leader/leadership_merge.hpp puts the periods' files together into the
// run's traces and summary.json, equal to simulate()'s bit for bit.

#include <filesystem>
#include <optional>
#include <string>

#include "common/scenario.hpp"
#include "follower/follower_run.hpp"
#include "leader/leader_run.hpp"

namespace piconet::leader {

struct SuccessionOptions {
  /// The run's scenario, with leadership, lockstep.
  Scenario scenario;
  /// Its digest (net::scenario_digest() of the file's JSON).
  std::string digest;
  /// The master periods' options (keys, trace format, progress, timeouts);
  /// out and period are set per period.
  NetworkOptions network;
  /// Where the periods this process masters write: DIR/master_from_<k>/.
  std::filesystem::path masters_out;
  /// The follower periods' options (name, keys, encoding, timeouts, out for
  /// the robot's own trace); connect, listen, join_pose, first_step are set
  /// per period.
  follower::Options follower;
  /// A candidate: the endpoint URI to listen on once it is master (port 0:
  /// the system picks one); the leader: its own endpoint (the scenario's
  /// transport.listen or --listen).
  std::string listen;
};

/// Why a piconet of processes can not run `scenario`'s leadership (empty:
/// it can). Realtime, a master hands over when it falls silent (its
/// process killed, its links gone): the scheduled changes and losses and the
/// link models of a leadership run are lockstep's (leader --local simulates
/// them in either mode).
std::string realtime_leadership_refusal(const Scenario& scenario);

/// The leader process of a run with leadership: master of the first
/// period. Returns the process's exit code (its last role's). Throws what
/// run_network() throws when it cannot listen.
int run_leader_with_succession(const SuccessionOptions& options);

/// A candidate follower process (`follower --scenario FILE --listen URI`),
/// joined to the master at options.follower.connect. Returns its exit code
/// (follower::ExitCode as a follower, leader::ExitCode as a master).
int run_candidate(const SuccessionOptions& options);

}  // namespace piconet::leader
