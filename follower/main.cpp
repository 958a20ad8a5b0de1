// follower: a piconet slave. Joins the leader at --connect, learns its
// formation parameters from the leader's agree, and runs its own kinematics.
//
//   follower --name NAME --connect URI [--out DIR] [--adapter hciN]
//            [--encoding string|bit-efficient] [--log-level L] [--key FILE]
//            [--trace-format csv|binary]
//            [--scenario FILE [--listen URI] [--master-out DIR] [--insecure-listen]]
//
// With --scenario the robot is a candidate of the scenario's line of
// succession (acl/PROTOCOL.md section 15): it listens on --listen from the
// start and, when a handover names it, runs the rest of the formation as its
// master (leader/succession_run.hpp), writing that period in
// MASTER-OUT/master_from_<k>/.
//
//   follower --spawner
//
// forks a follower for each request on its standard input, all of them
// sharing its address layout (follower/spawner.hpp; scripts/piconet starts
// the followers of this host so).
#include <algorithm>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>
#include <fstream>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "common/scenario_json.hpp"
#include "follower/follower_run.hpp"
#include "follower/spawner.hpp"
#include "leader/network_run.hpp"
#include "leader/succession_run.hpp"
#include "net/auth.hpp"
#include "net/endpoint.hpp"

namespace {

int follower_main(int argc, char** argv) {
  CLI::App app{
      "follower: one robot of a piconet formation. Joins the leader, computes its SBC or SSC "
      "input from the states the leader relays, integrates its kinematics and answers each step."};
  app.footer(
      "follower --spawner (alone): fork a follower for each request on the standard input, "
      "all sharing this process's address layout (scripts/piconet starts the followers of this "
      "host so; README, 'Followers forked from one spawner').");
  piconet::follower::Options options;
  std::string log_level = "info";
  double connect_timeout = 10.0;
  double leader_timeout = 90.0;
  app.add_option("--name", options.name, "the robot's name in the scenario")->required();
  app.add_option("--connect", options.connect,
                 "the leader's endpoint: tcp://HOST:PORT or rfcomm://BDADDR/CHANNEL")
      ->required();
  app.add_option("--out", options.out, "directory for this robot's trace_NAME.csv (default: none)");
  std::string trace_format = "csv";
  app.add_option("--trace-format", trace_format,
                 "with --out: csv (trace_NAME.csv, the default) or binary (trace_NAME.npy, NumPy "
                 ".npy records of the same columns)")
      ->check(CLI::IsMember({"csv", "binary"}))
      ->capture_default_str();
  app.add_option("--adapter", options.adapter,
                 "rfcomm only: the local Bluetooth adapter to connect from (hciN)");
  std::string key_file;
  app.add_option("--key", key_file,
                 "key file (hex, see README 'Authentication'): authenticate the leader and "
                 "every frame; its line for --name, else its piconet key");
  app.add_option("--connect-timeout", connect_timeout, "seconds to wait for the connection")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--leader-timeout", leader_timeout,
                 "seconds of silence from the leader before giving up (realtime: also how long "
                 "it tries to connect again after its connection ended)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  std::string encoding = "string";
  app.add_option("--encoding", encoding,
                 "the representation to ask the leader for at join: string (FIPA SC00070, the "
                 "default) or bit-efficient (FIPA SC00069; the string form if the leader does not "
                 "know it)")
      ->check(CLI::IsMember({"string", "bit-efficient"}))
      ->capture_default_str();
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, critical or off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}))
      ->capture_default_str();
  std::string scenario_file;
  CLI::Option* scenario_option =
      app.add_option("--scenario", scenario_file,
                     "a candidate of the scenario's line of succession (its leadership): this "
                     "robot can take over as master (the same file as the leader's)")
          ->check(CLI::ExistingFile);
  std::string listen = "tcp://127.0.0.1:0";
  app.add_option("--listen", listen,
                 "with --scenario: where to listen once it is master (bound at the start; port "
                 "0: the system picks one, told to the master in the subscribe)")
      ->needs(scenario_option)
      ->capture_default_str();
  std::string master_out;
  app.add_option("--master-out", master_out,
                 "with --scenario: directory of the periods it masters, master_from_<k>/ "
                 "(default: --out)")
      ->needs(scenario_option);
  bool insecure_listen = false;
  app.add_flag("--insecure-listen", insecure_listen,
               "with --scenario and without --key: listen on a non-loopback endpoint anyway")
      ->needs(scenario_option);
  CLI11_PARSE(app, argc, argv);

  auto logger = spdlog::stderr_color_mt("follower");
  spdlog::set_default_logger(logger);
  spdlog::set_level(spdlog::level::from_str(log_level));
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e %^%l%$ %v");
  options.encoding = *piconet::acl::representation_from_option(encoding);
  options.trace_format = *piconet::parse_trace_format(trace_format);
  options.connect_timeout = std::chrono::milliseconds(static_cast<long>(connect_timeout * 1e3));
  options.leader_timeout = std::chrono::milliseconds(static_cast<long>(leader_timeout * 1e3));

  if (!key_file.empty()) {
    try {
      options.keys = piconet::net::load_key_file(key_file);
    } catch (const piconet::net::AuthError& e) {
      spdlog::error("{}: --key {}", options.name, e.what());
      return piconet::follower::kExitError;
    }
    if (!options.keys.find(options.name)) {
      spdlog::error("{}: --key {}: no key for '{}' and no piconet key", options.name, key_file,
                    options.name);
      return piconet::follower::kExitError;
    }
  }
  if (!scenario_file.empty()) {
    piconet::leader::SuccessionOptions succession;
    try {
      succession.scenario = piconet::load_scenario(scenario_file);
      std::ifstream file(scenario_file);
      succession.digest = piconet::net::scenario_digest(nlohmann::json::parse(file));
    } catch (const std::exception& e) {
      spdlog::error("{}: bad scenario {}: {}", options.name, scenario_file, e.what());
      return piconet::follower::kExitError;
    }
    const piconet::Scenario& s = succession.scenario;
    std::string bad;
    if (!s.leadership) {
      bad = "it has no leadership: a candidate is started for a run whose leadership moves";
    } else if (const std::string refusal = piconet::leader::realtime_leadership_refusal(s);
               !refusal.empty()) {
      bad = refusal;
    } else if (std::none_of(
                   s.leadership->succession.begin(), s.leadership->succession.end(),
                   [&](const piconet::SuccessorSpec& e) { return e.robot == options.name; })) {
      bad = "leadership.succession: '" + options.name + "' is not in the line of succession";
    }
    if (!bad.empty()) {
      spdlog::error("{}: --scenario {}: {}", options.name, scenario_file, bad);
      return piconet::follower::kExitError;
    }
    try {
      if (options.keys.empty() && !insecure_listen &&
          !piconet::leader::is_loopback(piconet::net::Endpoint::parse(listen))) {
        spdlog::error(
            "{}: --listen {}: without a key a candidate listens on loopback only (anyone who "
            "can reach it could join as any robot once it is master): give --key FILE, or "
            "--insecure-listen",
            options.name, listen);
        return piconet::follower::kExitError;
      }
    } catch (const piconet::net::EndpointError& e) {
      spdlog::error("{}: --listen {}", options.name, e.what());
      return piconet::follower::kExitError;
    }
    succession.follower = options;
    succession.listen = listen;
    succession.masters_out = master_out.empty() ? options.out : std::filesystem::path(master_out);
    succession.network.keys = options.keys;
    succession.network.trace_format = options.trace_format;
    succession.network.insecure_listen = insecure_listen;
    try {
      return piconet::leader::run_candidate(succession);
    } catch (const piconet::net::EndpointError& e) {
      spdlog::error("{}: --listen {}", options.name, e.what());
      return piconet::follower::kExitError;
    } catch (const std::exception& e) {
      spdlog::error("{}: {}", options.name, e.what());
      return piconet::follower::kExitError;
    }
  }
  try {
    return piconet::follower::run(options);
  } catch (const piconet::net::EndpointError& e) {
    spdlog::error("--connect {}", e.what());
    return piconet::follower::kExitError;
  } catch (const std::exception& e) {
    spdlog::error("{}: {}", options.name, e.what());
    return piconet::follower::kExitError;
  }
}

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::string_view(argv[i]) == "--spawner") {
      if (argc != 2) {
        std::fprintf(stderr,
                     "follower: --spawner takes no other argument (each request on its "
                     "standard input names a follower's arguments)\n");
        return piconet::follower::kExitError;
      }
      return piconet::follower::run_spawner(0, 1, argv[0], follower_main);
    }
  }
  return follower_main(argc, argv);
}
