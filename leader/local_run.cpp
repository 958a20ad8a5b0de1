#include "leader/local_run.hpp"

#include <chrono>

#include <spdlog/spdlog.h>

#include "common/simulate.hpp"
#include "common/trace.hpp"

namespace piconet::leader {

SimulationResult run_local(const Scenario& scenario, const std::filesystem::path& out_dir,
                           std::ostream& table, LocalOutput output) {
  spdlog::info("scenario {}: {} robots, {} steps of dt = {} s", scenario.name,
               1 + scenario.followers.size(), scenario.steps(), scenario.dt);
  const auto start = std::chrono::steady_clock::now();
  const SimulationResult result = simulate(scenario);
  const auto simulated = std::chrono::steady_clock::now();
  // The summary is computed from the rows either way; only the files differ.
  const auto traces = output == LocalOutput::kTraces ? result.traces() : std::vector<RobotTrace>{};
  write_run_directory(out_dir, traces, result.summary);
  const auto written = std::chrono::steady_clock::now();
  using std::chrono::duration;
  spdlog::info("simulated in {:.3f} s, wrote {} in {:.3f} s",
               duration<double>(simulated - start).count(), out_dir.string(),
               duration<double>(written - simulated).count());
  for (const auto& c : result.summary.collisions) {
    spdlog::debug("collision {} - {} from t = {} to {} s: l = {} < {} at t = {} s", c.robot_a,
                  c.robot_b, c.from, c.to, c.l, c.limit, c.t);
  }
  if (!result.summary.collisions.empty()) {
    spdlog::warn("{} episodes broke the collision condition l > 2d (listed in summary.json)",
                 result.summary.collisions.size());
  }
  table << "scenario " << scenario.name << " (" << result.summary.steps
        << " steps, dt = " << format_number(scenario.dt) << " s)\n"
        << error_table(result.summary);
  return result;
}

}  // namespace piconet::leader
