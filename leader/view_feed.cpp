#include "leader/view_feed.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>

namespace piconet::leader {

view::ViewRobot view_robot(const std::string& name, const TraceRow& row, std::string link) {
  view::ViewRobot r;
  r.name = name;
  r.pose = row.pose;
  r.twist = row.twist;
  r.ref = row.ref;
  r.position_error = row.position_error;
  r.formation_error = row.formation_error;
  r.link = std::move(link);
  return r;
}

namespace {

view::ViewSnapshot snapshot_at(const SimulationResult& result, std::size_t i, const char* phase) {
  view::ViewSnapshot s;
  s.phase = phase;
  for (const auto& robot : result.robots) {
    const TraceRow& row = robot.rows[std::min(i, robot.rows.size() - 1)];
    s.k = row.k;
    s.t = row.t;
    s.robots.push_back(view_robot(robot.name, row, "running"));
  }
  return s;
}

}  // namespace

void replay(const SimulationResult& result, view::LiveView& view, double speed) {
  if (result.robots.empty() || result.robots.front().rows.empty()) return;
  const auto& rows = result.robots.front().rows;
  const double dt = rows.size() > 1 ? rows[1].t - rows[0].t : 1.0;
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  const auto frame = std::chrono::microseconds(1'000'000 / view::LiveView::kRateHz);
  for (auto next = start;; next += frame) {
    std::this_thread::sleep_until(next);
    const double t = speed * std::chrono::duration<double>(Clock::now() - start).count();
    const auto i = static_cast<std::size_t>(std::floor(t / dt));
    if (i >= rows.size() - 1) break;
    view.publish(snapshot_at(result, i, "replay"));
  }
  view.publish(snapshot_at(result, rows.size() - 1, "done"));
}

}  // namespace piconet::leader
