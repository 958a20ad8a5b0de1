// leader: the piconet master.
//
//   leader --scenario FILE [--listen URI] [--adapter hciN] [--out DIR] [--log-level L]
//          [--progress]
//       listens (prints "listening URI" on stdout and writes OUT/endpoint.txt),
//       lets the scenario's followers join and runs the formation over the
//       network (leader/network_run.hpp);
//   leader --scenario FILE --out DIR --local
//       runs the whole formation in this process (leader/local_run.hpp).
#include <cstdio>
#include <exception>
#include <iostream>
#include <string>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "common/scenario_json.hpp"
#include "leader/local_run.hpp"
#include "leader/network_run.hpp"
#include "net/endpoint.hpp"

int main(int argc, char** argv) {
  CLI::App app{"piconet leader: runs a formation scenario (paper section 7 and others)"};
  std::string scenario_file;
  std::string out_dir;
  bool local = false;
  std::string log_level = "info";
  piconet::leader::NetworkOptions network;
  std::string listen;
  app.add_option("--scenario", scenario_file, "scenario JSON file (schema: scenarios/README.md)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--out", out_dir, "run directory for traces and summary.json")
      ->default_str("runs/<scenario name>");
  app.add_flag("--local", local, "simulate every robot in this process (no network)");
  app.add_option("--listen", listen,
                 "endpoint to listen on, overriding the scenario's transport.listen: "
                 "tcp://HOST:PORT (port 0: the OS chooses), rfcomm://hciN/CHANNEL or "
                 "rfcomm://any/CHANNEL");
  std::string adapter;
  app.add_option("--adapter", adapter,
                 "rfcomm only: listen on this local Bluetooth adapter (hciN) only, on the "
                 "channel of --listen or of the scenario's transport.listen");
  app.add_flag("--progress", network.progress,
               "print a progress line on stdout four times a second (for scripts/piconet)");
  app.add_option("--handshake-timeout", network.handshake_timeout,
                 "seconds a connection may take to join before it is closed")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--reply-timeout", network.reply_timeout,
                 "lockstep: seconds to wait for a step's replies before the run fails; "
                 "realtime: seconds of silence after which a follower is dropped as lost")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, critical or off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}))
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  // Log lines go to stderr: stdout carries the bound address and progress.
  spdlog::set_default_logger(spdlog::stderr_color_mt("leader"));
  spdlog::set_level(spdlog::level::from_str(log_level));
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e %^%l%$ %v");

  piconet::Scenario scenario;
  try {
    scenario = piconet::load_scenario(scenario_file);
  } catch (const piconet::ScenarioError& e) {
    std::fprintf(stderr, "leader: bad scenario %s: %s\n", scenario_file.c_str(), e.what());
    return 2;
  }
  if (out_dir.empty()) out_dir = "runs/" + scenario.name;
  if (!adapter.empty()) {
    // rfcomm://any/1 (or rfcomm://hci0/1) with --adapter hci2 becomes rfcomm://hci2/1.
    const std::string base = listen.empty() ? scenario.transport.listen : listen;
    try {
      const auto endpoint = piconet::net::Endpoint::parse(base);
      if (!endpoint.is_rfcomm()) {
        std::fprintf(stderr, "leader: --adapter %s: only for rfcomm:// endpoints, not %s\n",
                     adapter.c_str(), base.c_str());
        return 2;
      }
      listen = piconet::net::Endpoint::parse("rfcomm://" + adapter + "/" +
                                             std::to_string(endpoint.rfcomm().channel))
                   .to_string();
    } catch (const piconet::net::EndpointError& e) {
      std::fprintf(stderr, "leader: --adapter %s: %s\n", adapter.c_str(), e.what());
      return 2;
    }
  }
  try {
    if (!local) {
      if (!listen.empty()) network.listen = listen;
      network.out = out_dir;
      return piconet::leader::run_network(scenario, network);
    }
    piconet::leader::run_local(scenario, out_dir, std::cout);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
  return 0;
}
