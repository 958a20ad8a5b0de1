#include "leader/succession_run.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <boost/asio/io_context.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/signal_set.hpp>
#include <csignal>
#include <map>
#include <memory>
#include <set>
#include <utility>

#include "common/leadership/handover.hpp"
#include "common/leadership/leadership_run.hpp"
#include "common/trace_stream.hpp"
#include "follower/leader_link.hpp"
#include "leader/master_period.hpp"
#include "net/auth.hpp"
#include "net/endpoint.hpp"
#include "net/hub.hpp"

namespace piconet::leader {

namespace {

namespace ont = acl::ontology;

net::HubOptions hub_options_of(const Scenario& scenario, const NetworkOptions& options) {
  net::HubOptions hub;
  hub.max_followers = static_cast<std::size_t>(scenario.transport.max_followers);
  if (!options.keys.empty()) {
    auto auth = std::make_shared<net::SessionAuth>();
    auth->role = net::SessionAuth::Role::kLeader;
    auth->keys = options.keys;
    hub.auth = std::move(auth);
  }
  return hub;
}

std::filesystem::path period_dir(const std::filesystem::path& root, long first) {
  if (root.empty()) return {};
  return root / ("master_from_" + std::to_string(first));
}

class SuccessionRun {
 public:
  explicit SuccessionRun(const SuccessionOptions& options)
      : options_(options), current_(options.scenario), signals_(io_, SIGINT, SIGTERM) {}

  int run_leader() {
    bind(options_.listen);
    if (!options_.network.out.empty()) {
      // scripts/piconet reads the run's endpoint here, as for any leader.
      check_writable_directory(options_.network.out);
      write_file_atomically(options_.network.out / "endpoint.txt", bound_ + "\n");
    }
    auto period = std::make_unique<MasterPeriod>();
    period->run = options_.scenario;
    period->digest = options_.digest;
    master(std::make_unique<Scenario>(options_.scenario), std::move(period));
    return run();
  }

  int run_candidate() {
    bind(options_.listen);
    spdlog::info("{}: a candidate of the line of succession; listens on {} once it is master",
                 options_.follower.name, bound_);
    follow(options_.follower.connect, std::nullopt, 0);
    return run();
  }

 private:
  int run() {
    signals_.async_wait([this](const boost::system::error_code& ec, int signo) {
      if (ec) return;
      if (leader_run_ && !leader_run_->finished()) {
        leader_run_->interrupt(signo);
      } else if (follower_run_ && !follower_run_->finished()) {
        follower_run_->interrupt(signo);
      }
    });
    io_.run();
    return exit_code_;
  }

  /// The listener this robot masters on (bound now: robots that connect
  /// before it accepts wait in its backlog).
  void bind(const std::string& uri) {
    hub_ = std::make_unique<net::Hub>(io_.get_executor(), net::Endpoint::parse(uri),
                                      hub_options_of(options_.scenario, options_.network));
    bound_ = hub_->local_endpoint().to_string();
  }

  bool in_line(const std::string& robot) const {
    const auto& line = options_.scenario.leadership->succession;
    return std::any_of(line.begin(), line.end(),
                       [&](const SuccessorSpec& s) { return s.robot == robot; });
  }

  void master(std::unique_ptr<Scenario> formation, std::unique_ptr<MasterPeriod> period) {
    formation_ = std::move(formation);
    period_ = std::move(period);
    NetworkOptions o = options_.network;
    o.out = period_dir(options_.masters_out, period_->first);
    o.period = period_.get();
    leader_run_ =
        std::make_unique<LeaderRun>(io_.get_executor(), *formation_, o, *hub_, bound_, [this] {
          hub_->stop();
          boost::asio::post(io_, [this] { after_master(); });
        });
    hub_->start(
        {.on_connect = [this](const net::Peer& p) { leader_run_->on_connect(p); },
         .on_frame = [this](const net::Peer& p,
                            std::string body) { leader_run_->on_frame(p, std::move(body)); },
         .on_disconnect = [this](
                              const net::Peer& p,
                              const net::SessionEnd& why) { leader_run_->on_disconnect(p, why); }});
    spdlog::info("{}: master from step {} ({} followers)", formation_->leader.name, period_->first,
                 formation_->followers.size());
    leader_run_->start();
  }

  void after_master() {
    const int code = leader_run_->exit_code();
    const std::optional<HandoverOutcome> handover = leader_run_->handover();
    const std::string self = formation_->leader.name;
    leader_run_.reset();
    hub_.reset();
    if (!handover || code != kExitOk) return done(code);
    // The formation after the handover, as every candidate computes it.
    if (const std::string bad = told(handover->message, self); !bad.empty()) {
      spdlog::error("{}: {}", self, bad);
      return done(kExitRunFailed);
    }
    if (!handover->old_master_follows) {
      spdlog::info("{}: out of the formation from step {}; it stands still", self,
                   handover->message.k);
      return done(code);
    }
    const auto& robots = handover->message.robots;
    const auto me = std::find_if(robots.begin(), robots.end(),
                                 [&](const ont::RobotReport& r) { return r.name == self; });
    if (in_line(self)) {
      try {
        bind(bound_);  // where it listened: it can take the role back
      } catch (const std::exception& e) {
        spdlog::warn("{}: can not listen on {} again ({}): it follows without :listen", self,
                     bound_, e.what());
        hub_.reset();
      }
    }
    follow(handover->message.endpoint, me->pose, handover->message.k);
  }

  void follow(const std::string& connect, std::optional<Pose> pose, std::int64_t first) {
    follower::Options f = options_.follower;
    f.connect = connect;
    f.join_pose = pose;
    f.first_step = first;
    if (hub_) f.listen = bound_;
    if (follower_periods_ > 0 && !f.out.empty()) f.out = f.out / ("from_" + std::to_string(first));
    ++follower_periods_;
    follower::Takeover takeover;
    takeover.told = [this](const ont::Handover& h, const std::string& master) {
      return told(h, master);
    };
    if (hub_) {
      takeover.digest = options_.digest;
      takeover.take_over = [this](const ont::Handover& h) { take_over(h); };
    }
    link_ = std::make_unique<follower::SessionLink>(
        io_.get_executor(),
        follower::SessionLinkOptions{f.name, f.connect, f.adapter, f.connect_timeout, f.link,
                                     f.encoding, f.keys});
    follower_run_ = std::make_unique<follower::FollowerRun>(
        io_.get_executor(), f, *link_,
        [this] {
          if (taking_over_) return;
          const int code = follower_run_->exit_code();
          boost::asio::post(io_, [this, code] { done(code); });
        },
        std::move(takeover));
    follower_run_->start();
  }

  /// A handover this robot is told of (or made): the formation after it,
  /// computed as simulate() computes it. Returns why it can not be followed.
  std::string told(const ont::Handover& h, const std::string& master) {
    if (master != current_.leader.name) {
      return "handover: from " + master + ", but the formation in force is led by " +
             current_.leader.name;
    }
    std::map<std::string, Pose> poses;
    for (const auto& r : h.robots) poses[r.name] = r.pose;
    std::set<std::string> formation{current_.leader.name};
    for (const auto& f : current_.followers) formation.insert(f.name);
    for (const auto& name : formation) {
      if (!poses.contains(name)) return "handover.robots: no state of " + name;
    }
    for (const auto& [name, pose] : out_) {
      if (!poses.contains(name)) return "handover.robots: no state of " + name;
    }
    for (const auto& name : h.out) {
      if (!poses.contains(name)) return "handover.out: " + name + " has no state in :robots";
    }
    const auto& line = options_.scenario.leadership->succession;
    const auto j = std::find_if(line.begin(), line.end(),
                                [&](const SuccessorSpec& s) { return s.robot == h.to; });
    if (j == line.end()) return "handover.to: " + h.to + " is not in the line of succession";
    if (!formation.contains(h.to)) return "handover.to: " + h.to + " is not in the formation";
    leadership::Handover next;
    next.successor = static_cast<std::size_t>(j - line.begin());
    next.old_master_follows = std::find(h.out.begin(), h.out.end(), master) == h.out.end();
    next.out.insert(h.out.begin(), h.out.end());
    next.k = static_cast<long>(h.k);
    Scenario formed;
    try {
      formed = leadership::handover_formation(options_.scenario, current_, next, poses);
    } catch (const std::exception& e) {
      return std::string("handover: ") + e.what();
    }
    schedule_ =
        leadership::resume_schedule(options_.scenario, static_cast<long>(h.k),
                                    h.why == ont::HandoverReason::kScheduled, master, formation);
    out_.clear();
    for (const auto& name : h.out) out_[name] = poses.at(name);
    started_by_ = leadership::HandoverRecord{options_.scenario.time(static_cast<long>(h.k)),
                                             static_cast<long>(h.k),
                                             master,
                                             h.to,
                                             std::string(ont::to_string(h.why)),
                                             {},
                                             {}};
    current_ = std::move(formed);
    return "";
  }

  /// Named by a handover: master of the next period, from the formation
  /// told() computed (from inside the follower's frame handler: the master
  /// starts from the executor).
  void take_over(const ont::Handover& h) {
    taking_over_ = true;
    auto period = std::make_unique<MasterPeriod>();
    period->run = options_.scenario;
    period->digest = options_.digest;
    period->first = static_cast<long>(h.k);
    period->after_handover = true;
    period->schedule = schedule_;
    period->out = out_;
    period->started_by = started_by_;
    auto formation = std::make_unique<Scenario>(current_);
    boost::asio::post(io_, [this, f = std::move(formation), p = std::move(period)]() mutable {
      taking_over_ = false;
      master(std::move(f), std::move(p));
    });
  }

  void done(int code) {
    if (done_) return;
    done_ = true;
    exit_code_ = code;
    signals_.cancel();
    if (hub_) hub_->stop();
  }

  boost::asio::io_context io_;
  SuccessionOptions options_;
  Scenario current_;                 ///< the formation in force, as told
  std::map<std::string, Pose> out_;  ///< robots out of it, where they stand
  leadership::ScheduleIndex schedule_;
  std::optional<leadership::HandoverRecord> started_by_;
  std::unique_ptr<net::Hub> hub_;
  std::string bound_;
  std::unique_ptr<Scenario> formation_;  ///< the period's, while master
  std::unique_ptr<MasterPeriod> period_;
  std::unique_ptr<LeaderRun> leader_run_;
  std::unique_ptr<follower::SessionLink> link_;
  std::unique_ptr<follower::FollowerRun> follower_run_;
  boost::asio::signal_set signals_;
  int follower_periods_ = 0;
  bool taking_over_ = false;
  bool done_ = false;
  int exit_code_ = 0;
};

}  // namespace

int run_leader_with_succession(const SuccessionOptions& options) {
  SuccessionRun run(options);
  return run.run_leader();
}

int run_candidate(const SuccessionOptions& options) {
  SuccessionRun run(options);
  return run.run_candidate();
}

}  // namespace piconet::leader
