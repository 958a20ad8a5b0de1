#pragma once
// What the leader hands the live view (view/live_view.hpp): robots from trace
// rows, and the replay of a finished `--local` run.

#include <string>

#include "common/simulate.hpp"
#include "common/trace.hpp"
#include "view/live_view.hpp"

namespace piconet::leader {

/// The view's robot from its trace row of one step (pose, reference point,
/// errors) and its link state ("running", "waiting", "connected", "lost").
view::ViewRobot view_robot(const std::string& name, const TraceRow& row, std::string link);

/// `leader --local --view`: plays the simulated run to the view, `speed`
/// simulated seconds per wall second (the loop that made it is over, so this
/// costs it nothing), then publishes the last step as "done".
void replay(const SimulationResult& result, view::LiveView& view, double speed);

}  // namespace piconet::leader
