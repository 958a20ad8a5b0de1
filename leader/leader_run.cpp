#include "leader/leader_run.hpp"

#include <spdlog/spdlog.h>

#include <boost/asio/post.hpp>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <utility>

#include "common/link/lockstep_links.hpp"
#include "common/trace.hpp"
#include "leader/lockstep_clock.hpp"
#include "leader/realtime_clock.hpp"
#include "leader/view_feed.hpp"
#include "net/process_cpu.hpp"
#include "net/timestamp.hpp"

namespace piconet::leader {

namespace ont = acl::ontology;

namespace {

/// The agree's :succession of a master's period (PROTOCOL.md section 15).
std::optional<ont::Succession> succession_of(const MasterPeriod* period) {
  if (!period) return std::nullopt;
  const LeadershipSpec& spec = *period->run.leadership;
  ont::Succession s;
  s.digest = period->digest;
  s.lost_after = spec.lost_after;
  s.deadline = period->run.transport.join_timeout;
  for (const auto& e : spec.succession) s.line.push_back(e.robot);
  s.endpoints = period->endpoints;
  return s;
}

}  // namespace

std::unique_ptr<ClockPolicy> make_clock_policy(const RunContext& context) {
  if (context.scenario.clock.mode == ClockSpec::Mode::kRealtime) {
    return std::make_unique<RealtimeClock>(context);
  }
  return std::make_unique<LockstepClock>(context);
}

LeaderRun::LeaderRun(const boost::asio::any_io_executor& executor, const Scenario& scenario,
                     const NetworkOptions& options, net::PeerNetwork& network, std::string bound,
                     std::function<void()> shut_down)
    : executor_(executor),
      scenario_(scenario),
      options_(options),
      network_(network),
      bound_(std::move(bound)),
      shut_down_(std::move(shut_down)),
      plan_(scenario),
      recorder_(scenario, options.period ? options.period->first : 0, options.rows),
      roster_(executor, scenario, plan_, network,
              RosterOptions{options.handshake_timeout,
                            scenario.clock.mode == ClockSpec::Mode::kRealtime
                                ? scenario.transport.rejoin_within
                                : 0.0,
                            succession_of(options.period),
                            options.period && options.period->after_handover &&
                                scenario.clock.mode == ClockSpec::Mode::kLockstep,
                            options.period != nullptr},
              Roster::Events{
                  .all_joined = [this] { start_run(); },
                  .reply =
                      [this](std::size_t i, const ont::StepReply& reply,
                             const ont::Envelope& envelope) {
                        if (running_ && !finished_) clock_->on_reply(i, reply, envelope);
                      },
                  .lost =
                      [this](std::size_t i, const std::string& why) {
                        if (running_ && !finished_) clock_->on_lost(i, why);
                      },
                  .away =
                      [this](std::size_t i, const std::string& why) {
                        if (running_ && !finished_) clock_->on_away(i, why);
                      },
                  .rejoin = [this](std::size_t i,
                                   const std::optional<Pose>& pose) -> std::optional<Pose> {
                    if (running_ && !finished_) return clock_->on_rejoin(i, pose);
                    return std::nullopt;
                  },
                  .rejoined =
                      [this](std::size_t i) {
                        // The new agree went unmodelled, as the first join did; the
                        // rest of the run goes over the link's model again (its
                        // generator and piconet slot carry on).
                        const auto& links = options_.realtime_links;
                        if (!running_ || finished_ || !links) return;
                        if (const auto peer = roster_.peer(i); peer && !links->bind(*peer, i)) {
                          spdlog::warn(
                              "leader: {}'s new session has no link layer: its link is ideal",
                              roster_.name(i));
                        }
                      },
              }),
      join_timer_(executor),
      progress_timer_(executor),
      linger_timer_(executor),
      view_timer_(executor),
      flush_timer_(executor) {
  clock_ = make_clock_policy(RunContext{executor, scenario, plan_, roster_, recorder_,
                                        [this](int code, ont::CancelReason reason,
                                               const std::string& why) { end(code, reason, why); },
                                        options.reply_timeout, options.period});
}

std::optional<HandoverOutcome> LeaderRun::handover() const { return clock_->handover(); }

void LeaderRun::start() {
  if (!options_.out.empty()) {
    check_writable_directory(options_.out);
    std::vector<std::string> names;
    for (std::size_t r = 0; r < recorder_.robot_count(); ++r)
      names.push_back(recorder_.run(r).name);
    // Realtime traces carry the link columns too: a follower's data_age and
    // what its step said while a robot it follows was away (a realtime run
    // under link models reports its links in summary.json as well).
    trace_files_ = std::make_unique<TraceFiles>(
        options_.out, names,
        link::has_link_model(scenario_) || scenario_.clock.mode == ClockSpec::Mode::kRealtime,
        options_.trace_format, options_.period != nullptr);
    // Lockstep: a step's rows are formatted once the next step is sent
    // (LockstepClock::send_level calls catch_up), off the path from the
    // last reply to the next step.
    trace_files_->hold_rows(scenario_.clock.mode == ClockSpec::Mode::kLockstep);
    recorder_.set_sink(trace_files_.get());
    if (options_.period) {
      for (const auto& [name, pose] : options_.period->out) {
        standing_files_.emplace_back(
            name,
            std::make_unique<TraceStream>(trace_file(options_.out, name, options_.trace_format),
                                          true, options_.trace_format, true));
      }
    }
    do_flush();
  }
  std::printf("listening %s\n", bound_.c_str());
  std::fflush(stdout);
  if (!options_.out.empty()) write_file_atomically(options_.out / "endpoint.txt", bound_ + "\n");
  spdlog::info("leader: '{}': {} followers, {} steps of {} s, {} clock; listening on {}",
               scenario_.name, scenario_.followers.size(), scenario_.steps(), scenario_.dt,
               clock_->clock(), bound_);
  join_timer_.expires_after(net::steady_duration(scenario_.transport.join_timeout));
  join_timer_.async_wait([this](const boost::system::error_code& ec) {
    if (!ec) on_join_timeout();
  });
  if (options_.progress || options_.terminal_progress) do_progress();
  if (options_.view) do_view();
  if (scenario_.followers.empty()) boost::asio::post(executor_, [this] { start_run(); });
}

void LeaderRun::on_frame(const net::Peer& peer, std::string body) {
  if (finished_) return;
  roster_.on_frame(peer, std::move(body));
}

void LeaderRun::on_disconnect(const net::Peer& peer, const net::SessionEnd& why) {
  if (finished_) {
    if (network_.connected() == 0) boost::asio::post(executor_, [this] { shut_down(); });
    return;
  }
  roster_.on_disconnect(peer, why);
}

void LeaderRun::start_run() {
  if (running_ || finished_) return;
  running_ = true;
  run_started_ = std::chrono::steady_clock::now();
  run_cpu_started_ = net::process_cpu_seconds();
  join_timer_.cancel();
  roster_.close_joining();
  if (const auto& links = options_.realtime_links) {
    // The models carry the run's messages from step 0 on (the join
    // conversation was carried ideally), as in a lockstep run.
    links->start();
    for (std::size_t i = 0; i < roster_.size(); ++i) {
      if (const auto peer = roster_.peer(i); peer && !links->bind(*peer, i)) {
        spdlog::warn("leader: {}'s session has no link layer: its link is ideal", roster_.name(i));
      }
    }
  }
  spdlog::info("leader: run started: {} followers in {} levels, {} steps, {} clock",
               scenario_.followers.size(), plan_.max_level, scenario_.steps(), clock_->clock());
  clock_->start();
}

void LeaderRun::on_join_timeout() {
  if (running_ || finished_) return;
  end(kExitRunFailed, ont::CancelReason::kError,
      "join timeout: after " + format_number(scenario_.transport.join_timeout) + " s " +
          std::to_string(roster_.joined()) + " of " + std::to_string(roster_.size()) +
          " followers have joined; missing: " + roster_.missing());
}

void LeaderRun::inform_all(const std::string& content_text) {
  for (std::size_t i = 0; i < roster_.size(); ++i) {
    roster_.send(i, acl::Performative::kInform, content_text, "");
  }
}

void LeaderRun::interrupt(int signo) {
  const char* name = signo == SIGINT ? "SIGINT" : "SIGTERM";
  end(kExitInterrupted, ont::CancelReason::kShutdown,
      std::string(name) + " received at step " + std::to_string(clock_->step()) +
          "; the run ends with every completed step written");
}

void LeaderRun::end(int code, ont::CancelReason reason, std::string why) {
  if (finished_) return;
  finished_ = true;
  if (code == kExitOk) {
    // A run that completed with a follower dropped for a value out of bounds
    // failed: that robot was broken or hostile (PROTOCOL.md section 7).
    for (std::size_t i = 0; i < roster_.size(); ++i) {
      if (roster_.refused_value(i)) {
        code = kExitRunFailed;
        why = "run complete, but follower " + roster_.name(i) + " was dropped (" +
              roster_.dropped(i) + ")";
        break;
      }
    }
  }
  exit_code_ = code;
  if (code == kExitOk) {
    // scripts/bench reads the rate and the CPU from this line: timed from
    // the moment every follower has joined to the last reply.
    const double seconds =
        running_
            ? std::chrono::duration<double>(std::chrono::steady_clock::now() - run_started_).count()
            : 0.0;
    const double cpu = running_ ? net::process_cpu_seconds() - run_cpu_started_ : 0.0;
    spdlog::info("leader: {}: {} steps in {:.6f} s, CPU {:.6f} s", why, recorder_.leader_rows(),
                 seconds, cpu);
  } else {
    spdlog::error("leader: {}", why);
    error_ = why;
  }
  clock_->stop();
  join_timer_.cancel();
  progress_timer_.cancel();
  view_timer_.cancel();
  flush_timer_.cancel();
  if (options_.view) options_.view->publish(view_snapshot(code == kExitOk ? "done" : "failed"));
  if (options_.progress || options_.terminal_progress) print_progress();
  terminal_.done();
  if (options_.realtime_links) options_.realtime_links->stop();  // the cancels go ideally
  roster_.cancel_all(reason, why);
  write_outputs();
  if (network_.connected() == 0) {
    boost::asio::post(executor_, [this] { shut_down(); });
    return;
  }
  // Give the cancels time to go out; a follower that does not close its end
  // is cut off after the linger.
  linger_timer_.expires_after(std::chrono::seconds(2));
  linger_timer_.async_wait([this](const boost::system::error_code& ec) {
    if (!ec) shut_down();
  });
}

void LeaderRun::shut_down() {
  if (shut_) return;
  shut_ = true;
  linger_timer_.cancel();
  shut_down_();
}

void LeaderRun::write_outputs() {
  RunSummary summary = recorder_.summary(std::string(clock_->clock()));
  nlohmann::json network = {{"listen", bound_},
                            {"followers", scenario_.followers.size()},
                            {"levels", plan_.max_level},
                            {"completed_steps", recorder_.leader_rows()}};
  if (!error_.empty()) network["error"] = error_;
  nlohmann::json lost = nlohmann::json::array();
  for (std::size_t i = 0; i < roster_.size(); ++i) {
    // A robot still away at the end is lost too (network.rejoins says so).
    if ((roster_.lost(i) || roster_.away(i)) && roster_.released(i).empty()) {
      lost.push_back(roster_.name(i));
    }
  }
  network["lost"] = lost;
  // Those the leader dropped, with the reason (a value out of bounds: "bad
  // value: FIELD = V: must be ..."; silence: "no reply for 60 s").
  nlohmann::json dropped = nlohmann::json::array();
  for (std::size_t i = 0; i < roster_.size(); ++i) {
    if (!roster_.dropped(i).empty()) {
      dropped.push_back({{"robot", roster_.name(i)}, {"reason", roster_.dropped(i)}});
    }
  }
  network["dropped"] = dropped;
  // Realtime: those released because a robot they follow was lost.
  nlohmann::json released = nlohmann::json::array();
  for (std::size_t i = 0; i < roster_.size(); ++i) {
    if (!roster_.released(i).empty()) {
      released.push_back({{"robot", roster_.name(i)}, {"reason", roster_.released(i)}});
    }
  }
  network["released"] = released;
  summary.extra["network"] = network;
  clock_->summarize(summary.extra);
  if (options_.realtime_links) {
    std::vector<std::string> names;
    for (const auto& f : scenario_.followers) names.push_back(f.name);
    summary.extra["links"] = options_.realtime_links->summary(names);
    for (const auto& [name, l] : summary.extra["links"].items()) {
      for (const char* way : {"down", "up"}) {
        const auto& w = l[way];
        spdlog::info(
            "leader: link {} ({}) {}: {} of {} delivered, {} lost, {} held at the end; added "
            "latency mean {:.3f} ms p99 {:.3f} ms (model {:.3f} ms, {:.3f} ms)",
            name, l["model"].get<std::string>(), way, w["delivered"].get<long>(),
            w["offered"].get<long>(), w["lost"].get<long>(), w["discarded"].get<long>(),
            w["measured_latency"]["mean"].get<double>() * 1e3,
            w["measured_latency"]["p99"].get<double>() * 1e3,
            w["model_latency"]["mean"].get<double>() * 1e3,
            w["model_latency"]["p99"].get<double>() * 1e3);
      }
    }
  }
  summary_ = summary_to_json(summary);
  if (options_.out.empty()) return;
  try {
    recorder_.set_sink(nullptr);
    if (trace_files_) trace_files_->close();
    for (auto& [name, stream] : standing_files_) {
      for (const TraceRow& row : clock_->standing_rows(name)) stream->append(row);
      stream->close();
    }
    if (!write_error_.empty()) throw std::runtime_error(write_error_);
    write_file_atomically(options_.out / "summary.json", summary_.dump(2) + "\n");
    spdlog::info("leader: wrote {} steps of {} robots to {}", recorder_.leader_rows(),
                 recorder_.robot_count(), options_.out.string());
  } catch (const std::exception& e) {
    spdlog::error("leader: {}", e.what());
    if (exit_code_ == kExitOk) exit_code_ = kExitRunFailed;
  }
}

/// The traces reach their files at least twice a second (and at the end).
void LeaderRun::do_flush() {
  if (trace_files_ && write_error_.empty()) {
    try {
      trace_files_->flush();
    } catch (const std::exception& e) {
      write_error_ = e.what();
      spdlog::error("leader: {}", write_error_);
    }
  }
  flush_timer_.expires_after(std::chrono::milliseconds(500));
  flush_timer_.async_wait([this](const boost::system::error_code& ec) {
    if (!ec && !finished_) do_flush();
  });
}

void LeaderRun::do_progress() {
  print_progress();
  progress_timer_.expires_after(std::chrono::milliseconds(250));
  progress_timer_.async_wait([this](const boost::system::error_code& ec) {
    if (!ec && !finished_) do_progress();
  });
}

void LeaderRun::print_progress() {
  std::size_t connected = 0;
  for (std::size_t i = 0; i < roster_.size(); ++i) connected += roster_.active(i) ? 1 : 0;
  const long steps = scenario_.steps();
  const long k = std::min<long>(clock_->step(), steps);  // steps + 1 once the last step is done
  if (options_.terminal_progress) {
    terminal_.update({scenario_.time(k), scenario_.duration, k, steps, connected, roster_.size()});
  }
  if (!options_.progress) return;
  std::printf("progress t=%.3f duration=%s k=%ld steps=%ld connected=%zu expected=%zu\n",
              scenario_.time(k), format_number(scenario_.duration).c_str(), k, steps, connected,
              roster_.size());
  std::fflush(stdout);
}

/// At the view's rate, while it asks: the newest recorded step of every
/// robot (a timer on this executor; the step code is not touched).
void LeaderRun::do_view() {
  if (options_.view->wants()) {
    options_.view->publish(view_snapshot(running_ ? "running" : "waiting"));
  }
  view_timer_.expires_after(std::chrono::microseconds(1'000'000 / view::LiveView::kRateHz));
  view_timer_.async_wait([this](const boost::system::error_code& ec) {
    if (!ec && !finished_) do_view();
  });
}

view::ViewSnapshot LeaderRun::view_snapshot(const char* phase) const {
  view::ViewSnapshot s;
  s.phase = phase;
  const auto& leader_rows = recorder_.run(0).rows;
  if (!leader_rows.empty()) {
    s.k = leader_rows.back().k;
    s.t = leader_rows.back().t;
    s.robots.push_back(view_robot(scenario_.leader.name, leader_rows.back(), "running"));
  } else {
    s.robots.push_back(
        {scenario_.leader.name, scenario_.leader.initial_pose, {}, {}, {}, {}, "running"});
  }
  for (std::size_t i = 0; i < roster_.size(); ++i) {
    const FollowerSpec& spec = scenario_.followers[i];
    const char* link = roster_.lost(i) ? "lost" : roster_.active(i) ? "connected" : "waiting";
    const auto& rows = recorder_.run(1 + i).rows;
    if (!rows.empty()) {
      s.robots.push_back(view_robot(spec.name, rows.back(), link));
    } else {
      s.robots.push_back({spec.name, spec.initial_pose, {}, {}, {}, {}, link});
    }
  }
  return s;
}

}  // namespace piconet::leader
