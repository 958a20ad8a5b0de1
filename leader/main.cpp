// leader: the piconet master.
//
//   leader --scenario FILE [--listen URI] [--adapter hciN] [--out DIR] [--log-level L]
//          [--progress] [--key FILE | --insecure-listen]
//       listens (prints "listening URI" on stdout and writes OUT/endpoint.txt),
//       lets the scenario's followers join and runs the formation over the
//       network (leader/network_run.hpp);
//   leader --scenario FILE --out DIR --local [--summary-only]
//       runs the whole formation in this process (leader/local_run.hpp);
//       --summary-only writes summary.json without the trace files.
//   --trace-format csv|binary  trace_<robot>.csv (the default) or
//       trace_<robot>.npy (NumPy .npy records: common/trace_stream.hpp).
//   leader --scenario FILE --out DIR --merge-periods
//       a run whose leadership moves, run by a piconet of processes: puts its
//       masters' periods (DIR/**/master_from_<k>/) together into DIR's traces
//       and summary.json (leader/leadership_merge.hpp).
//   --view PORT  serves the live view on http://127.0.0.1:PORT/ (0: the OS
//       chooses; the address is printed as "view URL" on stdout). A network
//       run is shown as it runs; a --local run is replayed after it is
//       computed, at --view-speed simulated seconds per second.
#include <chrono>
#include <cstdio>
#include <exception>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <fstream>
#include "common/scenario_json.hpp"

#include <nlohmann/json.hpp>

#include "leader/leadership_merge.hpp"
#include "leader/local_run.hpp"
#include "leader/network_run.hpp"
#include "leader/succession_run.hpp"
#include "leader/terminal_progress.hpp"
#include "leader/view_feed.hpp"
#include "net/auth.hpp"
#include "net/endpoint.hpp"
#include "view/live_view.hpp"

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
  CLI::Option* local_flag =
      app.add_flag("--local", local, "simulate every robot in this process (no network)");
  bool summary_only = false;
  app.add_flag("--summary-only", summary_only,
               "with --local: write summary.json alone, no trace files (for studies that run "
               "many scenarios; the summary is the same as with traces)")
      ->needs(local_flag);
  std::string trace_format = "csv";
  app.add_option("--trace-format", trace_format,
                 "csv (trace_<robot>.csv, the default) or binary (trace_<robot>.npy: NumPy .npy "
                 "records of the same columns, the run's doubles bit for bit; scripts/plot and "
                 "numpy.load read it)")
      ->check(CLI::IsMember({"csv", "binary"}))
      ->capture_default_str();
  app.add_option("--listen", listen,
                 "endpoint to listen on, overriding the scenario's transport.listen: "
                 "tcp://HOST:PORT (port 0: the OS chooses), rfcomm://hciN/CHANNEL or "
                 "rfcomm://any/CHANNEL");
  std::string adapter;
  app.add_option("--adapter", adapter,
                 "rfcomm only: listen on this local Bluetooth adapter (hciN) only, on the "
                 "channel of --listen or of the scenario's transport.listen");
  std::string key_file;
  app.add_option("--key", key_file,
                 "key file (hex, see README 'Authentication'): authenticate every frame; "
                 "overrides the scenario's transport.key_file");
  app.add_flag("--insecure-listen", network.insecure_listen,
               "without a key, listen on a non-loopback endpoint anyway (anyone who can reach "
               "it can join); the default is to refuse");
  app.add_flag("--progress", network.progress,
               "print machine-readable progress lines on stdout four times a second (for "
               "scripts/piconet); without it, a leader whose stderr is a terminal draws a "
               "progress line there once the run has lasted 2 s");
  app.add_option("--handshake-timeout", network.handshake_timeout,
                 "seconds a connection may take to join before it is closed")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--reply-timeout", network.reply_timeout,
                 "lockstep: seconds to wait for a step's replies before the run fails; "
                 "realtime: seconds of silence after which a follower is dropped as lost")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  std::optional<int> view_port;
  double view_speed = 1.0;
  double view_hold = 0.0;
  app.add_option("--view", view_port,
                 "serve the live view on http://127.0.0.1:PORT/ (0: the OS chooses; printed "
                 "as 'view URL' on stdout)")
      ->check(CLI::Range(0, 65535));
  app.add_option("--view-speed", view_speed,
                 "--local --view: replay speed [simulated s per wall s]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--view-hold", view_hold,
                 "with --view: keep serving the view this long after the run ends [s]")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, critical or off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}))
      ->capture_default_str();
  bool merge_periods = false;
  app.add_flag("--merge-periods", merge_periods,
               "a run whose leadership moves: put the periods its masters wrote under --out "
               "(master_from_<k>/) together into --out's traces (in the periods' format, csv or "
               "binary) and summary.json")
      ->excludes(local_flag);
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
  if (merge_periods) {
    try {
      const nlohmann::json summary = piconet::leader::merge_leadership_run(scenario, out_dir);
      std::printf("merged %zu periods into %s\n", summary["network"]["periods"].size(),
                  out_dir.c_str());
      return 0;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "leader: --merge-periods: %s\n", e.what());
      return 1;
    }
  }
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
    std::unique_ptr<piconet::view::LiveView> view;
    if (view_port) {
      const char* clock = local                                                        ? "local"
                          : scenario.clock.mode == piconet::ClockSpec::Mode::kRealtime ? "realtime"
                                                                                       : "lockstep";
      view = std::make_unique<piconet::view::LiveView>(piconet::view::scene_of(scenario, clock),
                                                       static_cast<std::uint16_t>(*view_port));
      std::printf("view %s\n", view->url().c_str());
      std::fflush(stdout);
      spdlog::info("leader: live view on {}", view->url());
    }
    const auto hold = [&] {
      if (view && view_hold > 0)
        std::this_thread::sleep_for(std::chrono::duration<double>(view_hold));
    };
    if (!local && scenario.leadership) {
      if (const std::string bad = piconet::leader::realtime_leadership_refusal(scenario);
          !bad.empty()) {
        std::fprintf(stderr, "leader: bad scenario %s: %s\n", scenario_file.c_str(), bad.c_str());
        return 2;
      }
    }
    if (!local) {
      try {
        if (!key_file.empty()) {
          network.keys = piconet::net::load_key_file(key_file);
        } else if (!scenario.transport.key_file.empty()) {
          network.keys = piconet::net::load_key_file(scenario.transport.key_file);
        }
      } catch (const piconet::net::AuthError& e) {
        if (!key_file.empty()) {
          std::fprintf(stderr, "leader: --key %s\n", e.what());
        } else {
          std::fprintf(stderr, "leader: bad scenario %s: transport.key_file = \"%s\": %s\n",
                       scenario_file.c_str(), scenario.transport.key_file.c_str(), e.what());
        }
        return 2;
      }
      network.insecure_listen = network.insecure_listen || scenario.transport.insecure_listen;
      const std::string uri = listen.empty() ? scenario.transport.listen : listen;
      try {
        if (network.keys.empty() && !network.insecure_listen &&
            !piconet::leader::is_loopback(piconet::net::Endpoint::parse(uri))) {
          std::fprintf(stderr,
                       "leader: listen %s: without a key the leader listens on loopback only "
                       "(anyone who can reach %s could join as any robot): give --key FILE "
                       "(or the scenario's transport.key_file), or --insecure-listen (or "
                       "transport.insecure_listen) to listen there anyway\n",
                       uri.c_str(), uri.c_str());
          return 2;
        }
      } catch (const piconet::net::EndpointError& e) {
        std::fprintf(stderr, "leader: listen %s: %s\n", uri.c_str(), e.what());
        return 2;
      }
      if (!listen.empty()) network.listen = listen;
      network.out = out_dir;
      network.trace_format = *piconet::parse_trace_format(trace_format);
      network.view = view.get();
      network.terminal_progress = !network.progress && piconet::leader::is_terminal(stderr);
      if (scenario.leadership) {
        // The master's role moves (leader/succession_run.hpp): this process
        // is the master of the first period and may follow the next.
        const auto& spec = *scenario.leadership;
        if (!network.keys.empty() && !network.keys.find(scenario.leader.name) &&
            !spec.changes.empty() &&
            spec.old_master == piconet::LeadershipSpec::OldMaster::kFollow) {
          std::fprintf(stderr,
                       "leader: the key file has no key for '%s' and no piconet key: after its "
                       "handover (leadership.changes, old_master: follow) the leader joins its "
                       "successor as a follower and must authenticate as '%s'; give it a line\n",
                       scenario.leader.name.c_str(), scenario.leader.name.c_str());
          return 2;
        }
        piconet::leader::SuccessionOptions succession;
        succession.scenario = scenario;
        std::ifstream file(scenario_file);
        succession.digest = piconet::net::scenario_digest(nlohmann::json::parse(file));
        succession.network = network;
        succession.masters_out = out_dir;
        succession.listen = uri;
        succession.follower.name = scenario.leader.name;
        succession.follower.keys = network.keys;
        succession.follower.trace_format = network.trace_format;
        succession.follower.out =
            std::filesystem::path(out_dir) / "followers" / scenario.leader.name;
        const int code = piconet::leader::run_leader_with_succession(succession);
        hold();
        return code;
      }
      const int code = piconet::leader::run_network(scenario, network);
      hold();
      return code;
    }
    const auto result =
        piconet::leader::run_local(scenario, out_dir, std::cout,
                                   summary_only ? piconet::leader::LocalOutput::kSummaryOnly
                                                : piconet::leader::LocalOutput::kTraces,
                                   *piconet::parse_trace_format(trace_format));
    if (view) piconet::leader::replay(result, *view, view_speed);
    hold();
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
  return 0;
}
