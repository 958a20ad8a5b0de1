#include "follower/follower_run.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <boost/asio/io_context.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/steady_timer.hpp>
#include <csignal>
#include <exception>
#include <fstream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "acl/codec.hpp"
#include "acl/ontology.hpp"
#include "common/robot_model.hpp"
#include "common/trace.hpp"
#include "common/unicycle.hpp"
#include "net/endpoint.hpp"
#include "net/session.hpp"
#include "net/socket.hpp"
#include "net/timestamp.hpp"

namespace piconet::follower {
namespace {

namespace asio = boost::asio;
namespace ont = acl::ontology;
using Clock = std::chrono::steady_clock;

using net::steady_duration;
using net::wall_clock_seconds;

/// N of "hciN". Throws std::invalid_argument naming the option.
int adapter_number(const std::string& adapter) {
  const std::string digits = adapter.size() > 3 ? adapter.substr(3) : "";
  if (adapter.rfind("hci", 0) != 0 || digits.empty() || digits.size() > 3 ||
      digits.find_first_not_of("0123456789") != std::string::npos) {
    throw std::invalid_argument("--adapter " + adapter + ": must be a local adapter hciN");
  }
  return std::stoi(digits);
}

class Follower {
 public:
  Follower(asio::io_context& io, Options options)
      : io_(io),
        options_(std::move(options)),
        signals_(io, SIGINT, SIGTERM),
        silence_timer_(io),
        stale_timer_(io) {
    self_.name = options_.name;
    leader_.name = "leader";
  }

  void start() {
    signals_.async_wait([this](const boost::system::error_code& ec, int signo) {
      if (!ec) on_signal(signo);
    });
    do_connect();
  }

  int exit_code() const { return exit_code_; }

 private:
  // ------------------------------------------------------------ connecting
  void do_connect() {
    const net::Endpoint remote = net::Endpoint::parse(options_.connect);
    net::ConnectOptions connect_options;
    connect_options.timeout = options_.connect_timeout;
    if (!options_.adapter.empty()) {
      if (!remote.is_rfcomm()) {
        throw std::invalid_argument("--adapter " + options_.adapter +
                                    ": only for rfcomm:// endpoints, not " + options_.connect);
      }
      // Bind to the adapter on channel 0: the kernel picks the local channel.
      net::RfcommEndpoint local;
      local.kind = net::RfcommEndpoint::Kind::kAdapter;
      local.adapter = adapter_number(options_.adapter);
      local.channel = 0;
      connect_options.local = net::Endpoint(local);
    }
    spdlog::info("{}: connecting to {}", options_.name, remote.to_string());
    net::async_connect(io_.get_executor(), remote, connect_options,
                       [this](net::ConnectResult result) { on_connect(std::move(result)); });
  }

  void on_connect(net::ConnectResult result) {
    if (finished_) return;
    if (result.ec) {
      finish(kExitConnect, "cannot reach the leader: " + result.error);
      return;
    }
    net::tune_socket(result.socket);
    session_ = net::Session::create(std::move(result.socket));
    session_->start([this](std::string body) { on_frame(std::move(body)); },
                    [this](const net::SessionEnd& why) { on_end(why); });
    spdlog::info("{}: connected to {}; asking to join", options_.name, session_->peer());
    conversation_ = "formation-" + options_.name;
    send(ont::Join{options_.name, ont::kProtocolVersion}, ont::join_reply_with(options_.name), "");
    last_heard_ = Clock::now();
    arm_silence_timer();
  }

  // ------------------------------------------------------------- receiving
  void on_frame(std::string body) {
    if (finished_) return;
    last_heard_ = Clock::now();
    // The hot path: a step in the canonical form. The general path below
    // gives the same for it, and answers everything else.
    if (auto fast = ont::decode_canonical(body)) {
      if (auto* step = std::get_if<ont::Step>(&fast->content)) {
        on_content(*fast, *step);
        return;
      }
    }
    acl::Message message;
    try {
      message = acl::parse_message(body);
    } catch (const acl::ParseError& e) {
      spdlog::warn("{}: a frame from the leader is not a message: {}", options_.name, e.what());
      send(ont::NotUnderstood{ont::NotUnderstoodReason::kBadMessage, e.what()}, "", "");
      return;
    }
    ont::Received received;
    try {
      received = ont::decode_message(message);
    } catch (const ont::OntologyError& e) {
      spdlog::warn("{}: not understood from the leader: {}", options_.name, e.what());
      send(ont::NotUnderstood{not_understood_reason(e.kind()), e.what()}, "",
           message.reply_with ? message.reply_with->text : "");
      return;
    }
    std::visit([&](auto& content) { on_content(received, content); }, received.content);
  }

  static ont::NotUnderstoodReason not_understood_reason(ont::OntologyError::Kind kind) {
    switch (kind) {
      case ont::OntologyError::Kind::kOntology:
        return ont::NotUnderstoodReason::kBadOntology;
      case ont::OntologyError::Kind::kProtocol:
        return ont::NotUnderstoodReason::kBadProtocol;
      case ont::OntologyError::Kind::kPerformative:
        return ont::NotUnderstoodReason::kUnexpected;
      default:
        return ont::NotUnderstoodReason::kBadContent;
    }
  }

  void on_content(const ont::Received& received, ont::Assignment& assignment) {
    if (model_) {
      unexpected(received, "a second agree");
      return;
    }
    if (assignment.follower.name != options_.name) {
      finish(kExitLeaderLost, "the leader's agree is for '" + assignment.follower.name +
                                  "', not for '" + options_.name + "'");
      return;
    }
    leader_ = received.envelope.sender;
    assignment_ = assignment;
    realtime_ = assignment.clock.mode == ClockSpec::Mode::kRealtime;
    model_.emplace(assignment.follower, assignment.dt);
    rows_.reserve(static_cast<std::size_t>(std::max<std::int64_t>(assignment.steps, 0)) + 1);
    spdlog::info("{}: joined: {} law following {}, dt {} s, {} steps, {} clock", options_.name,
                 controller_name(assignment.follower), fmt_leaders(assignment.follower),
                 assignment.dt, assignment.steps, realtime_ ? "realtime" : "lockstep");
  }

  void on_content(const ont::Received& received, ont::Refusal& refusal) {
    (void)received;
    finish(kExitRefused, "the leader refused to let '" + options_.name +
                             "' join: " + std::string(ont::to_string(refusal.reason)) +
                             (refusal.text.empty() ? "" : ": " + refusal.text));
  }

  void on_content(const ont::Received& received, ont::Step& step) {
    if (!model_) {
      unexpected(received, "a step before the agree");
      return;
    }
    received_at_ = Clock::now();
    if (braking_) {
      braking_ = false;
      spdlog::info("{}: commands again at step {}; tracking", options_.name, step.k);
    }
    if (realtime_) {
      // Act on the newest command: frames that arrived in one read are
      // delivered one after the other; only the last one is acted on.
      pending_ = std::make_pair(received.envelope.reply_with, std::move(step));
      if (!act_posted_) {
        act_posted_ = true;
        asio::post(io_, [this] {
          act_posted_ = false;
          if (finished_ || !pending_) return;
          auto [reply_with, newest] = std::move(*pending_);
          pending_.reset();
          act_realtime(reply_with, newest);
        });
      }
      arm_stale_timer();
    } else {
      act_lockstep(received.envelope.reply_with, step);
    }
  }

  void on_content(const ont::Received& received, ont::Cancellation& cancellation) {
    (void)received;
    const std::string why = std::string(ont::to_string(cancellation.reason)) +
                            (cancellation.text.empty() ? "" : ": " + cancellation.text);
    if (cancellation.reason == ont::CancelReason::kRunComplete) {
      spdlog::info("{}: the leader ended the run ({}) after {} steps", options_.name, why,
                   rows_.size());
    } else {
      spdlog::warn("{}: the leader ended the run early ({}) after {} steps", options_.name, why,
                   rows_.size());
    }
    finish(kExitOk, "");
  }

  void on_content(const ont::Received& received, ont::NotUnderstood& nu) {
    (void)received;
    finish(kExitLeaderLost, "the leader did not understand us: " +
                                std::string(ont::to_string(nu.reason)) + ": " + nu.text);
  }

  template <typename Other>
  void on_content(const ont::Received& received, Other&) {
    unexpected(received, "this content");
  }

  void unexpected(const ont::Received& received, const std::string& what) {
    spdlog::warn("{}: {} from {} has no place here; answering not-understood", options_.name, what,
                 received.envelope.sender.name);
    send(ont::NotUnderstood{ont::NotUnderstoodReason::kUnexpected, what + " has no place here"}, "",
         received.envelope.reply_with);
  }

  void on_end(const net::SessionEnd& why) {
    if (finished_) return;
    finish(kExitLeaderLost, "the leader vanished: " + why.what);
  }

  // -------------------------------------------------------------- stepping
  /// Lockstep: every step in order, none skipped.
  void act_lockstep(const std::string& reply_with, const ont::Step& step) {
    if (step.k != next_k_) {
      finish(kExitLeaderLost, "the leader sent step " + std::to_string(step.k) + " where step " +
                                  std::to_string(next_k_) + " was due");
      return;
    }
    act(reply_with, step);
  }

  /// Realtime: the newest step; the robot moved with its held input over
  /// the steps it did not hear about.
  void act_realtime(const std::string& reply_with, const ont::Step& step) {
    if (step.k < next_k_) return;  // older than what we acted on
    if (step.k > model_->step()) {
      // The steps in between passed with the input held (or braked).
      const Twist held = braking_input_ ? Twist{} : last_input_;
      Pose pose = model_->pose();
      for (long j = model_->step(); j < step.k; ++j) pose = integrate(pose, held, assignment_->dt);
      model_->restart(step.k, pose);
    }
    braking_input_ = false;
    act(reply_with, step);
  }

  void act(const std::string& reply_with, const ont::Step& step) {
    std::vector<formation::RobotState> leaders;
    for (const std::string& name : leaders_of(assignment_->follower)) {
      const auto it = std::find_if(step.robots.begin(), step.robots.end(),
                                   [&](const ont::RobotReport& r) { return r.name == name; });
      if (it == step.robots.end()) {
        finish(kExitLeaderLost, "step " + std::to_string(step.k) + " lacks the state of " + name);
        return;
      }
      leaders.push_back({it->pose, it->twist});
    }
    const Pose pose = model_->pose();
    const Twist input = model_->compute(static_cast<long>(step.k), leaders);
    last_input_ = input;
    // The row as simulate() writes it, but for the position error: that
    // needs where the robots ahead would be on the mission reference, which
    // only the leader knows (its trace has it).
    std::vector<Pose> poses;
    for (const auto& l : leaders) poses.push_back(l.pose);
    TraceRow row = model_->row(poses);
    row.position_error.reset();
    rows_.push_back(row);
    if (step.k < assignment_->steps) model_->advance();
    ont::StepReply reply;
    reply.k = step.k;
    reply.t = step.t;
    reply.status = ont::FollowerStatus::kTracking;
    reply.robot = ont::RobotReport{options_.name, pose, input};
    if (model_->commanded() != input) reply.commanded = model_->commanded();
    reply.sent = wall_clock_seconds();
    send(reply, "", reply_with);
    next_k_ = step.k + 1;
  }

  void arm_stale_timer() {
    stale_timer_.expires_after(steady_duration(assignment_->clock.stale_after));
    stale_timer_.async_wait([this](const boost::system::error_code& ec) {
      if (ec || finished_ || braking_) return;
      braking_ = true;
      braking_input_ = true;
      spdlog::warn("{}: no command for {} s after step {}: braking to (0, 0)", options_.name,
                   assignment_->clock.stale_after, next_k_ - 1);
      ont::StepReply reply;
      reply.k = next_k_ > 0 ? next_k_ - 1 : 0;
      reply.t = static_cast<double>(reply.k) * assignment_->dt;
      reply.status = ont::FollowerStatus::kBraking;
      reply.robot = ont::RobotReport{options_.name, model_->pose(), Twist{}};
      reply.sent = wall_clock_seconds();
      send(reply, "", "");
    });
  }

  /// One timer for the whole run, not re-armed per frame (that costs a
  /// timerfd_settime and an aborted wait per step): when it fires, it waits
  /// again until the deadline counted from the newest frame.
  void arm_silence_timer() {
    silence_timer_.expires_at(last_heard_ + options_.leader_timeout);
    silence_timer_.async_wait([this](const boost::system::error_code& ec) {
      if (ec || finished_) return;
      if (Clock::now() < last_heard_ + options_.leader_timeout) return arm_silence_timer();
      finish(kExitLeaderLost,
             "the leader has been silent for " +
                 std::to_string(std::chrono::duration<double>(options_.leader_timeout).count()) +
                 " s; giving up");
    });
  }

  // --------------------------------------------------------------- sending
  void send(const ont::Content& content, const std::string& reply_with,
            const std::string& in_reply_to) {
    if (!session_ || !session_->is_open()) return;
    ont::Envelope envelope;
    envelope.sender = self_;
    envelope.receivers = {leader_};
    envelope.conversation_id = conversation_;
    envelope.reply_with = reply_with;
    envelope.in_reply_to = in_reply_to;
    session_->send(ont::encode(envelope, content));
  }

  // ---------------------------------------------------------------- ending
  void on_signal(int signo) {
    if (finished_) return;
    const char* name = signo == SIGINT ? "SIGINT" : "SIGTERM";
    spdlog::warn("{}: {} received: leaving the formation", options_.name, name);
    if (session_ && session_->is_open() && model_) {
      ont::Envelope envelope;
      envelope.sender = self_;
      envelope.receivers = {leader_};
      envelope.conversation_id = conversation_;
      session_->close_after_send(acl::encode_message(ont::make_message(
          envelope,
          ont::Cancellation{ont::CancelReason::kShutdown, std::string(name) + " received"})));
      leaving_ = true;
    }
    finish(kExitInterrupted, "");
  }

  void finish(int code, const std::string& why) {
    if (finished_) return;
    finished_ = true;
    exit_code_ = code;
    silence_timer_.cancel();
    stale_timer_.cancel();
    signals_.cancel();
    write_trace_file();
    // The reason is the last line the follower writes.
    if (!why.empty()) spdlog::error("{}: {}", options_.name, why);
    if (session_ && !leaving_) session_->stop();
    // A cancel queued by close_after_send goes out, then the session closes
    // and the io_context runs out of work.
  }

  void write_trace_file() {
    if (options_.out.empty() || !model_) return;  // no trace before the agree
    try {
      std::filesystem::create_directories(options_.out);
      const auto path = options_.out / ("trace_" + options_.name + ".csv");
      std::ofstream file(path, std::ios::binary);
      write_trace(file, rows_);
      file.close();
      if (!file) throw std::runtime_error("cannot write " + path.string());
      spdlog::info("{}: wrote {} rows to {}", options_.name, rows_.size(), path.string());
    } catch (const std::exception& e) {
      spdlog::error("{}: {}", options_.name, e.what());
      if (exit_code_ == kExitOk) exit_code_ = kExitError;
    }
  }

  static std::string fmt_leaders(const FollowerSpec& spec) {
    std::string out;
    for (const auto& name : leaders_of(spec)) out += (out.empty() ? "" : " and ") + name;
    return out;
  }

  asio::io_context& io_;
  Options options_;
  asio::signal_set signals_;
  asio::steady_timer silence_timer_;
  Clock::time_point last_heard_;  ///< newest frame from the leader (silence timer)
  asio::steady_timer stale_timer_;
  std::shared_ptr<net::Session> session_;
  acl::AgentIdentifier self_, leader_;
  std::string conversation_;
  std::optional<ont::Assignment> assignment_;
  std::optional<FollowerModel> model_;
  std::vector<TraceRow> rows_;
  std::int64_t next_k_ = 0;
  bool realtime_ = false;
  bool braking_ = false;        // said so and stopped
  bool braking_input_ = false;  // the held input is (0, 0) until the next command
  Twist last_input_;
  Clock::time_point received_at_;
  std::optional<std::pair<std::string, ont::Step>> pending_;
  bool act_posted_ = false;
  bool finished_ = false;
  bool leaving_ = false;
  int exit_code_ = kExitOk;
};

}  // namespace

int run(const Options& options) {
  asio::io_context io;
  Follower follower(io, options);
  follower.start();
  io.run();
  return follower.exit_code();
}

}  // namespace piconet::follower
