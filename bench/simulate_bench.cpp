// Speed of the in-process simulation (common/simulate.hpp), which the link
// studies run thousands of times: the seven-follower, three-level formation of
// scenarios/integration/deep_formation.json (SBC, SSC, input limits) run for
// 60 s at dt = 10 ms, under each link model of the integration tests' deep_links
// runs. Counters: robot-steps/s (every robot's step, the leader's included,
// rows k = 0..N) and, where traces are written, the CSV bytes.
//
//   build/release/bench/simulate_bench [--benchmark_min_time=1]
//
// Simulate/MODEL: simulate() alone (rows and summary kept in memory, no file).
// SimulateAndWrite/MODEL: simulate() and write_run_directory() (a trace_*.csv
// per robot and summary.json, in a temporary directory removed afterwards).
// WriteTraces/MODEL: write_run_directory() alone, of one simulated run.
// SimulateAndWriteBinary/MODEL, WriteTracesBinary/MODEL: the same with binary
// traces (--trace-format binary: trace_*.npy, common/trace_stream.hpp).
//
// The CPU of computing against writing each format, side by side in one run:
//   simulate_bench --benchmark_filter='(Simulate|WriteTraces|WriteTracesBinary)/model:0'
#include <benchmark/benchmark.h>

#include <unistd.h>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "common/scenario_json.hpp"
#include "common/simulate.hpp"
#include "common/trace.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr double kDuration = 60.0;  ///< simulated seconds per run

enum Model : std::int64_t { kIdeal, kFaults, kBluetooth };

const char* model_name(std::int64_t model) {
  switch (model) {
    case kIdeal:
      return "ideal";
    case kFaults:
      return "faults";
    default:
      return "bluetooth-br";
  }
}

/// deep_links.json (deep_formation.json's robots, stale policies) with the
/// link of the integration tests' run of `model`.
piconet::Scenario scenario(std::int64_t model) {
  std::ifstream in(fs::path(PICONET_SCENARIO_DIR) / "integration" / "deep_links.json");
  json s = json::parse(in);
  s["duration"] = kDuration;
  if (model == kIdeal) s["link"] = {{"model", "ideal"}};
  if (model == kBluetooth) {
    s["link"] = {{"model", "bluetooth-br"}, {"seed", 3}, {"packet_error_rate", 0.05}};
  }
  s["name"] = std::string("bench_") + model_name(model);
  return piconet::scenario_from_json(s);
}

double robot_steps(const piconet::Scenario& s) {
  return static_cast<double>(1 + s.followers.size()) * static_cast<double>(s.steps() + 1);
}

/// A fresh directory under the system's temporary one, removed with the object.
struct TemporaryDirectory {
  fs::path path =
      fs::temp_directory_path() / ("piconet_simulate_bench_" + std::to_string(::getpid()));
  TemporaryDirectory() { fs::create_directories(path); }
  ~TemporaryDirectory() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

std::uintmax_t directory_bytes(const fs::path& dir) {
  std::uintmax_t bytes = 0;
  for (const auto& e : fs::directory_iterator(dir)) bytes += e.file_size();
  return bytes;
}

void rate(benchmark::State& state, double per_iteration) {
  state.counters["robot-steps/s"] = benchmark::Counter(
      per_iteration * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void Simulate(benchmark::State& state) {
  const piconet::Scenario s = scenario(state.range(0));
  for (auto _ : state) {
    piconet::SimulationResult r = piconet::simulate(s);
    benchmark::DoNotOptimize(r);
  }
  rate(state, robot_steps(s));
  state.SetLabel(model_name(state.range(0)));
}

void simulate_and_write(benchmark::State& state, piconet::TraceFormat format) {
  const piconet::Scenario s = scenario(state.range(0));
  const TemporaryDirectory dir;
  for (auto _ : state) {
    const piconet::SimulationResult r = piconet::simulate(s);
    piconet::write_run_directory(dir.path, r.traces(), r.summary, format);
  }
  rate(state, robot_steps(s));
  state.counters["bytes"] = static_cast<double>(directory_bytes(dir.path));
  state.SetLabel(model_name(state.range(0)));
}

void SimulateAndWrite(benchmark::State& state) {
  simulate_and_write(state, piconet::TraceFormat::kCsv);
}

void SimulateAndWriteBinary(benchmark::State& state) {
  simulate_and_write(state, piconet::TraceFormat::kBinary);
}

void write_traces(benchmark::State& state, piconet::TraceFormat format) {
  const piconet::Scenario s = scenario(state.range(0));
  const TemporaryDirectory dir;
  const piconet::SimulationResult r = piconet::simulate(s);
  const auto traces = r.traces();
  for (auto _ : state) piconet::write_run_directory(dir.path, traces, r.summary, format);
  rate(state, robot_steps(s));
  state.counters["bytes"] = static_cast<double>(directory_bytes(dir.path));
  state.counters["bytes/s"] = benchmark::Counter(
      static_cast<double>(directory_bytes(dir.path)) * static_cast<double>(state.iterations()),
      benchmark::Counter::kIsRate);
  state.SetLabel(model_name(state.range(0)));
}

void WriteTraces(benchmark::State& state) { write_traces(state, piconet::TraceFormat::kCsv); }

void WriteTracesBinary(benchmark::State& state) {
  write_traces(state, piconet::TraceFormat::kBinary);
}

BENCHMARK(Simulate)
    ->ArgName("model")
    ->DenseRange(kIdeal, kBluetooth)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(SimulateAndWrite)
    ->ArgName("model")
    ->DenseRange(kIdeal, kBluetooth)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(WriteTraces)
    ->ArgName("model")
    ->DenseRange(kIdeal, kBluetooth)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(SimulateAndWriteBinary)
    ->ArgName("model")
    ->DenseRange(kIdeal, kBluetooth)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(WriteTracesBinary)
    ->ArgName("model")
    ->DenseRange(kIdeal, kBluetooth)
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
