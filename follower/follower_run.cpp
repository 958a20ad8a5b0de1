#include "follower/follower_run.hpp"

#include <spdlog/spdlog.h>

#include <boost/asio/io_context.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/signal_set.hpp>
#include <csignal>
#include <exception>
#include <fstream>
#include <stdexcept>

#include "common/scenario.hpp"
#include "common/trace.hpp"
#include "net/process_cpu.hpp"
#include "net/timestamp.hpp"

namespace piconet::follower {

namespace ont = acl::ontology;
using Clock = std::chrono::steady_clock;

FollowerRun::FollowerRun(const boost::asio::any_io_executor& executor, Options options,
                         LeaderLink& link, std::function<void()> on_finished)
    : executor_(executor),
      options_(std::move(options)),
      link_(link),
      on_finished_(std::move(on_finished)),
      silence_timer_(executor),
      stale_timer_(executor),
      flush_timer_(executor),
      retry_timer_(executor) {}

void FollowerRun::start() {
  if (!options_.out.empty()) check_writable_directory(options_.out);
  link_.start({
      .connected =
          [this] {
            if (finished_) return;
            ont::Join join{options_.name, ont::kProtocolVersion, std::nullopt, std::nullopt};
            if (rejoining_) {
              // A robot that knows where it is says so (PROTOCOL.md section 5).
              join.pose = step_->pose();
              spdlog::info("{}: asking to join again at its pose", options_.name);
            } else {
              spdlog::info("{}: asking to join", options_.name);
              last_heard_ = Clock::now();
              arm_silence_timer();
            }
            link_.send(join, ont::join_reply_with(options_.name), "");
          },
      .unreachable =
          [this](const std::string& why) {
            if (rejoining_) return retry(why);
            finish(kExitConnect, why);
          },
      .received = [this](ont::Received r) { on_received(std::move(r)); },
      .ended = [this](const std::string& why, bool refused) { on_link_ended(why, refused); },
  });
}

void FollowerRun::on_link_ended(const std::string& why, bool refused) {
  if (finished_) return;
  // Lockstep cannot make a step good; a frame that failed authentication is
  // not a leader to go back to; before the agree there is nothing to resume.
  if (refused || !step_ || !step_->realtime()) return finish(kExitLeaderLost, why);
  if (!rejoining_) {
    rejoining_ = true;
    backoff_ = kFirstRetry;
    spdlog::warn("{}: {}; driving on under its own model and connecting again for up to {} s",
                 options_.name, why,
                 format_number(std::chrono::duration<double>(options_.leader_timeout).count()));
  }
  retry(why);
}

void FollowerRun::retry(const std::string& why) {
  if (finished_) return;
  spdlog::debug("{}: {}; next attempt in {} ms", options_.name, why, backoff_.count());
  retry_timer_.expires_after(backoff_);
  backoff_ = std::min(backoff_ * 2, kMaxRetry);
  retry_timer_.async_wait([this](const boost::system::error_code& ec) {
    if (!ec && !finished_) link_.reconnect();
  });
}

void FollowerRun::on_received(ont::Received received) {
  if (finished_) return;
  if (rejoining_ && std::holds_alternative<ont::Refusal>(received.content) &&
      std::get<ont::Refusal>(received.content).reason == ont::RefuseReason::kDuplicateRobot) {
    // The leader has not yet seen the old connection end: try again.
    const auto& refusal = std::get<ont::Refusal>(received.content);
    return retry("refused again: " + refusal.text);
  }
  if (rejoining_ && !std::holds_alternative<ont::Assignment>(received.content) &&
      !std::holds_alternative<ont::Refusal>(received.content)) {
    return;  // nothing counts before the new agree
  }
  last_heard_ = Clock::now();
  if (auto* step = std::get_if<ont::Step>(&received.content)) {
    on_step(received, std::move(*step));
  } else if (const auto* a = std::get_if<ont::Assignment>(&received.content)) {
    on_assignment(received, *a);
  } else if (const auto* refusal = std::get_if<ont::Refusal>(&received.content)) {
    finish(kExitRefused, "the leader refused to let '" + options_.name +
                             "' join: " + std::string(ont::to_string(refusal->reason)) +
                             (refusal->text.empty() ? "" : ": " + refusal->text));
  } else if (const auto* c = std::get_if<ont::Cancellation>(&received.content)) {
    const std::string why =
        std::string(ont::to_string(c->reason)) + (c->text.empty() ? "" : ": " + c->text);
    const std::size_t rows = step_ ? step_->rows_recorded() : 0;
    if (c->reason == ont::CancelReason::kRunComplete) {
      // scripts/bench adds this CPU (from the agree to the cancel) to the leader's.
      spdlog::info("{}: the leader ended the run ({}) after {} steps, CPU {:.6f} s", options_.name,
                   why, rows, net::process_cpu_seconds() - cpu_at_agree_);
    } else {
      spdlog::warn("{}: the leader ended the run early ({}) after {} steps", options_.name, why,
                   rows);
    }
    finish(kExitOk, "");
  } else if (const auto* nu = std::get_if<ont::NotUnderstood>(&received.content)) {
    finish(kExitLeaderLost, "the leader did not understand us: " +
                                std::string(ont::to_string(nu->reason)) + ": " + nu->text);
  } else {
    unexpected(received, "this content");
  }
}

void FollowerRun::on_assignment(const ont::Received& received, const ont::Assignment& a) {
  if (step_ && rejoining_) {
    // The new agree: the same run (its rules, dt, steps, clock); the robot
    // goes on from its own pose, which it sent.
    const ont::Assignment& old = step_->assignment();
    std::string bad;
    try {
      FollowerStep check(options_.name, a);
    } catch (const std::exception& e) {
      bad = e.what();
    }
    if (bad.empty() && (a.dt != old.dt || a.steps != old.steps || a.clock.mode != old.clock.mode)) {
      bad = "agree.dt/steps/clock: not the run it joined first";
    }
    if (!bad.empty()) {
      finish(kExitLeaderLost, "the leader's new agree is not acceptable: " + bad,
             ont::Cancellation{ont::CancelReason::kError, bad});
      return;
    }
    rejoining_ = false;
    ++rejoins_;
    link_.set_leader(received.envelope.sender);
    spdlog::warn("{}: joined again at step {} (rejoin {})", options_.name, step_->next_k(),
                 rejoins_);
    return;
  }
  if (step_) {
    unexpected(received, "a second agree");
    return;
  }
  try {
    step_.emplace(options_.name, a);
  } catch (const std::exception& e) {
    // A leader whose parameters break the rules of a scenario file is not
    // followed (PROTOCOL.md section 4): the follower leaves, saying why.
    finish(kExitLeaderLost, std::string("the leader's agree is not acceptable: ") + e.what(),
           ont::Cancellation{ont::CancelReason::kError, e.what()});
    return;
  }
  if (!options_.out.empty()) {
    try {
      trace_ = std::make_unique<TraceStream>(
          trace_file(options_.out, options_.name, options_.trace_format), false,
          options_.trace_format);
    } catch (const std::exception& e) {
      finish(kExitError, e.what(), ont::Cancellation{ont::CancelReason::kError, e.what()});
      return;
    }
    do_flush();
  }
  link_.set_leader(received.envelope.sender);
  cpu_at_agree_ = net::process_cpu_seconds();
  spdlog::info("{}: joined: {} law following {}, dt {} s, {} steps, {} clock", options_.name,
               controller_name(a.follower), leaders_of(a.follower).front(), a.dt, a.steps,
               step_->realtime() ? "realtime" : "lockstep");
}

void FollowerRun::on_step(const ont::Received& received, ont::Step step) {
  if (!step_) {
    unexpected(received, "a step before the agree");
    return;
  }
  if (braking_) {
    braking_ = false;
    spdlog::info("{}: commands again at step {}; tracking", options_.name, step.k);
  }
  if (!step_->realtime()) {
    try {
      link_.send(step_->lockstep(step), "", received.envelope.reply_with);
      stream_rows();
    } catch (const StepError& e) {
      cannot_act(e);
    }
    return;
  }
  pending_ = std::make_pair(received.envelope.reply_with, std::move(step));
  if (!act_posted_) {
    act_posted_ = true;
    boost::asio::post(executor_, [this] { act_realtime(); });
  }
  arm_stale_timer();
}

void FollowerRun::act_realtime() {
  act_posted_ = false;
  if (finished_ || !pending_) return;
  auto [reply_with, newest] = std::move(*pending_);
  pending_.reset();
  try {
    if (auto reply = step_->realtime(newest)) link_.send(*reply, "", reply_with);
    stream_rows();
  } catch (const StepError& e) {
    cannot_act(e);
  }
}

void FollowerRun::cannot_act(const StepError& e) {
  // The law gave what the robot cannot apply: it has braked; in realtime it
  // says so as after stale-after (PROTOCOL.md section 5).
  if (dynamic_cast<const LawError*>(&e) && step_->realtime()) link_.send(step_->brake(), "", "");
  // The step is not acted on; the follower leaves, saying why.
  finish(kExitLeaderLost, e.what(), ont::Cancellation{ont::CancelReason::kError, e.what()});
}

void FollowerRun::unexpected(const ont::Received& received, const std::string& what) {
  spdlog::warn("{}: {} from {} has no place here; answering not-understood", options_.name, what,
               received.envelope.sender.name);
  link_.send(ont::NotUnderstood{ont::NotUnderstoodReason::kUnexpected, what + " has no place here"},
             "", received.envelope.reply_with);
}

void FollowerRun::arm_stale_timer() {
  stale_timer_.expires_after(net::steady_duration(step_->assignment().clock.stale_after));
  stale_timer_.async_wait([this](const boost::system::error_code& ec) {
    if (ec || finished_ || braking_) return;
    braking_ = true;
    const ont::StepReply reply = step_->brake();
    spdlog::warn("{}: no command for {} s after step {}: braking to (0, 0)", options_.name,
                 step_->assignment().clock.stale_after, reply.k);
    link_.send(reply, "", "");
  });
}

/// One timer for the whole run, not re-armed per frame (that costs a
/// timerfd_settime and an aborted wait per step): when it fires, it waits
/// again until the deadline counted from the newest frame.
void FollowerRun::arm_silence_timer() {
  silence_timer_.expires_at(last_heard_ + options_.leader_timeout);
  silence_timer_.async_wait([this](const boost::system::error_code& ec) {
    if (ec || finished_) return;
    if (Clock::now() < last_heard_ + options_.leader_timeout) return arm_silence_timer();
    finish(kExitLeaderLost,
           "the leader has been silent for " +
               format_number(std::chrono::duration<double>(options_.leader_timeout).count()) +
               " s; giving up");
  });
}

void FollowerRun::interrupt(int signo) {
  if (finished_) return;
  const char* name = signo == SIGINT ? "SIGINT" : "SIGTERM";
  spdlog::warn("{}: {} received: leaving the formation", options_.name, name);
  finish(kExitInterrupted, "",
         ont::Cancellation{ont::CancelReason::kShutdown, std::string(name) + " received"});
}

void FollowerRun::finish(int code, const std::string& why, std::optional<ont::Cancellation> leave) {
  if (finished_) return;
  finished_ = true;
  exit_code_ = code;
  silence_timer_.cancel();
  stale_timer_.cancel();
  flush_timer_.cancel();
  retry_timer_.cancel();
  close_trace();
  // The reason is the last line the follower writes.
  if (!why.empty()) spdlog::error("{}: {}", options_.name, why);
  // A cancel goes out before the link closes (only once the follower is in
  // the formation: before its agree it has nothing to leave).
  if (leave && (step_ || code == kExitLeaderLost)) {
    link_.send_and_close(*leave);
  } else {
    link_.stop();
  }
  if (on_finished_) on_finished_();
}

void FollowerRun::stream_rows() {
  if (!step_) return;
  if (trace_) {
    for (const TraceRow& row : step_->rows()) trace_->append(row);
    streamed_ += step_->rows().size();
  }
  step_->forget_rows();  // streamed (or no trace asked for): not kept
}

void FollowerRun::do_flush() {
  if (trace_) {
    try {
      trace_->flush();
    } catch (const std::exception& e) {
      finish(kExitError, e.what(), ont::Cancellation{ont::CancelReason::kError, e.what()});
      return;
    }
  }
  flush_timer_.expires_after(std::chrono::milliseconds(500));
  flush_timer_.async_wait([this](const boost::system::error_code& ec) {
    if (!ec && !finished_) do_flush();
  });
}

void FollowerRun::close_trace() {
  if (!trace_) return;
  try {
    stream_rows();
    auto trace = std::move(trace_);
    trace->close();
    spdlog::info("{}: wrote {} rows to {}", options_.name, streamed_, trace->path().string());
  } catch (const std::exception& e) {
    spdlog::error("{}: {}", options_.name, e.what());
    if (exit_code_ == kExitOk) exit_code_ = kExitError;
  }
}

int run(const Options& options) {
  boost::asio::io_context io;
  SessionLink link(io.get_executor(),
                   {options.name, options.connect, options.adapter, options.connect_timeout,
                    options.link, options.encoding, options.keys});
  boost::asio::signal_set signals(io, SIGINT, SIGTERM);
  FollowerRun follower(io.get_executor(), options, link, [&] { signals.cancel(); });
  signals.async_wait([&](const boost::system::error_code& ec, int signo) {
    if (!ec) follower.interrupt(signo);
  });
  follower.start();
  io.run();
  return follower.exit_code();
}

}  // namespace piconet::follower
