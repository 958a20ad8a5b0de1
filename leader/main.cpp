// leader: the piconet master. `leader --scenario FILE --out DIR --local` runs
// the whole formation in this process and writes its run directory.
#include <cstdio>
#include <exception>
#include <iostream>
#include <string>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "common/scenario_json.hpp"
#include "leader/local_run.hpp"

int main(int argc, char** argv) {
  CLI::App app{"piconet leader: runs a formation scenario (paper section 7 and others)"};
  std::string scenario_file;
  std::string out_dir;
  bool local = false;
  std::string log_level = "info";
  app.add_option("--scenario", scenario_file, "scenario JSON file (schema: scenarios/README.md)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--out", out_dir, "run directory for traces and summary.json")
      ->default_str("runs/<scenario name>");
  app.add_flag("--local", local, "simulate every robot in this process (no network)");
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, critical or off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}))
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  spdlog::set_level(spdlog::level::from_str(log_level));

  piconet::Scenario scenario;
  try {
    scenario = piconet::load_scenario(scenario_file);
  } catch (const piconet::ScenarioError& e) {
    std::fprintf(stderr, "leader: bad scenario %s: %s\n", scenario_file.c_str(), e.what());
    return 2;
  }
  if (out_dir.empty()) out_dir = "runs/" + scenario.name;
  try {
    if (!local) {
      spdlog::error("the networked mode is not available in this build; use --local");
      return 1;
    }
    piconet::leader::run_local(scenario, out_dir, std::cout);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
  return 0;
}
