#pragma once
// `leader` without --local: the piconet master over a real network. Builds
// the hub on the scenario's (or --listen's) endpoint, wires it and SIGINT /
// SIGTERM to a LeaderRun (leader/leader_run.hpp) and runs it all on one
// io_context thread.

#include "common/scenario.hpp"
#include "leader/leader_run.hpp"
#include "net/endpoint.hpp"

namespace piconet::leader {

/// A TCP endpoint on the loopback interface (127.0.0.0/8, ::1, localhost):
/// the only place a leader without a key listens unless told otherwise.
bool is_loopback(const net::Endpoint& endpoint);

/// Runs the scenario as the piconet master and returns the exit code
/// (ExitCode). Throws net::NetError / net::EndpointError when it cannot
/// listen.
int run_network(const Scenario& scenario, const NetworkOptions& options);

}  // namespace piconet::leader
