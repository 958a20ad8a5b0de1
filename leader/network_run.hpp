#pragma once
// `leader` without --local: the piconet master over a real network. Builds
// the hub on the scenario's (or --listen's) endpoint, wires it and SIGINT /
// SIGTERM to a LeaderRun (leader/leader_run.hpp) and runs it all on one
// io_context thread.

#include "common/scenario.hpp"
#include "leader/leader_run.hpp"

namespace piconet::leader {

/// Runs the scenario as the piconet master and returns the exit code
/// (ExitCode). Throws net::NetError / net::EndpointError when it cannot
/// listen.
int run_network(const Scenario& scenario, const NetworkOptions& options);

}  // namespace piconet::leader
