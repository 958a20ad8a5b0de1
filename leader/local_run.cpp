#include "leader/local_run.hpp"

#include <time.h>

#include <chrono>

#include <spdlog/spdlog.h>

#include "common/simulate.hpp"
#include "common/trace.hpp"

namespace piconet::leader {
namespace {

double thread_cpu_seconds() {
  timespec ts{};
  ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

}  // namespace

SimulationResult run_local(const Scenario& scenario, const std::filesystem::path& out_dir,
                           std::ostream& table, LocalOutput output, TraceFormat format) {
  spdlog::info("scenario {}: {} robots, {} steps of dt = {} s", scenario.name,
               1 + scenario.followers.size(), scenario.steps(), scenario.dt);
  // Wall and CPU time of each phase: the CPU time is this thread's, what the
  // phase cost whatever else runs on the machine.
  const auto start = std::chrono::steady_clock::now();
  const double start_cpu = thread_cpu_seconds();
  const SimulationResult result = simulate(scenario);
  const auto simulated = std::chrono::steady_clock::now();
  const double simulated_cpu = thread_cpu_seconds();
  // The summary is computed from the rows either way; only the files differ.
  const auto traces = output == LocalOutput::kTraces ? result.traces() : std::vector<RobotTrace>{};
  write_run_directory(out_dir, traces, result.summary, format);
  const auto written = std::chrono::steady_clock::now();
  const double written_cpu = thread_cpu_seconds();
  using std::chrono::duration;
  spdlog::info(
      "simulated in {:.3f} s ({:.3f} s CPU), wrote {} in {:.3f} s ({:.3f} s CPU{})",
      duration<double>(simulated - start).count(), simulated_cpu - start_cpu, out_dir.string(),
      duration<double>(written - simulated).count(), written_cpu - simulated_cpu,
      output == LocalOutput::kTraces && format == TraceFormat::kBinary ? ", binary traces" : "");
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
