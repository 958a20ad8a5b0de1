#include "leader/succession_run.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <boost/asio/io_context.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/signal_set.hpp>
#include <chrono>
#include <cmath>
#include <csignal>
#include <map>
#include <memory>
#include <set>
#include <utility>

#include "acl/bit_efficient.hpp"
#include "acl/bounds.hpp"
#include "common/leadership/handover.hpp"
#include "common/leadership/leadership_run.hpp"
#include "common/link/lockstep_links.hpp"
#include "common/trace_stream.hpp"
#include "follower/leader_link.hpp"
#include "leader/master_period.hpp"
#include "net/auth.hpp"
#include "net/endpoint.hpp"
#include "net/hub.hpp"
#include "net/timestamp.hpp"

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
    hub_started_ = false;
  }

  bool in_line(const std::string& robot) const {
    const auto& line = options_.scenario.leadership->succession;
    return std::any_of(line.begin(), line.end(),
                       [&](const SuccessorSpec& s) { return s.robot == robot; });
  }

  /// The hub's events go to the master's run, or while a realtime
  /// candidate gathers its robots, to collect().
  void start_hub() {
    if (hub_started_) return;
    hub_started_ = true;
    hub_->start({.on_connect =
                     [this](const net::Peer& p) {
                       if (leader_run_) leader_run_->on_connect(p);
                     },
                 .on_frame =
                     [this](const net::Peer& p, std::string body) {
                       if (leader_run_) return leader_run_->on_frame(p, std::move(body));
                       collect(p, std::move(body));
                     },
                 .on_disconnect =
                     [this](const net::Peer& p, const net::SessionEnd& why) {
                       if (leader_run_) return leader_run_->on_disconnect(p, why);
                       collected_.erase(p.id);
                     }});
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
    start_hub();
    spdlog::info("{}: master from step {} ({} followers)", formation_->leader.name, period_->first,
                 formation_->followers.size());
    leader_run_->start();
    // A realtime candidate's robots joined while it gathered them: their
    // subscribes go to the run as if they came now.
    auto joins = std::move(collected_);
    collected_.clear();
    for (auto& [id, join] : joins) {
      leader_run_->on_connect(join.peer);
      leader_run_->on_frame(join.peer, std::move(join.body));
    }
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
  std::string told(const ont::Handover& h, const std::string& from) {
    // A realtime master that took over from a silent one says so itself.
    const std::string master = h.to == from ? current_.leader.name : from;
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
    if (options_.scenario.clock.mode == ClockSpec::Mode::kRealtime) {
      boost::asio::post(io_, [this, h] { gather(h); });
      return;
    }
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

  /// A robot that joins a realtime candidate before it leads: its
  /// subscribe, kept until the formation can be made.
  struct Collected {
    net::Peer peer;
    std::string body;
    std::string robot;
    Pose pose;
  };

  /// Realtime: the master fell silent and this robot is next in line. The
  /// robots of the formation join it with their poses; once all have (or
  /// the join timeout passed), the formation after the handover is made
  /// from those poses as every candidate makes it (common/leadership/
  /// handover.hpp), and the master's run starts at the step the mission is
  /// at by then.
  void gather(ont::Handover h) {
    taking_over_ = false;
    const std::string self = options_.follower.name;
    silent_since_ = std::chrono::steady_clock::now() -
                    net::steady_duration(options_.scenario.leadership->lost_after);
    silent_k_ = h.k;
    gathering_ = h;
    expected_.clear();
    for (const auto& f : current_.followers) {
      if (f.name != self && !out_.contains(f.name)) expected_.insert(f.name);
    }
    spdlog::warn("{}: {} is silent; gathering {} robot(s) on {} before it leads", self,
                 current_.leader.name, expected_.size(), bound_);
    start_hub();
    gather_timer_ = std::make_unique<boost::asio::steady_timer>(io_);
    gather_timer_->expires_after(net::steady_duration(options_.scenario.transport.join_timeout));
    gather_timer_->async_wait([this](const boost::system::error_code& ec) {
      if (!ec) gathered();
    });
    if (expected_.empty()) boost::asio::post(io_, [this] { gathered(); });
  }

  /// A frame on the hub while gathering: only a subscribe with a pose from
  /// a robot of the formation (authenticated as it, with a key) is kept.
  void collect(const net::Peer& peer, std::string body) {
    if (!gathering_) {
      hub_->close(peer.id);  // nothing is read before a takeover
      return;
    }
    std::string robot;
    Pose pose;
    try {
      const ont::Received r = ont::decode_message(acl::decode_any(body));
      const auto* join = std::get_if<ont::Join>(&r.content);
      if (!join || !join->pose) throw std::runtime_error("not a subscribe with :pose");
      if (const std::string bad = ont::check_join(*join); !bad.empty()) {
        throw std::runtime_error(bad);
      }
      if (!expected_.contains(join->robot)) {
        throw std::runtime_error(join->robot + " is not a robot of this formation");
      }
      if (!peer.authenticated_as.empty() && peer.authenticated_as != join->robot) {
        throw std::runtime_error("authenticated as " + peer.authenticated_as);
      }
      robot = join->robot;
      pose = *join->pose;
    } catch (const std::exception& e) {
      spdlog::warn("{}: {} while gathering: {}; closing it", options_.follower.name, peer.address,
                   e.what());
      hub_->close(peer.id);
      return;
    }
    for (const auto& [id, c] : collected_) {
      if (c.robot == robot) {
        hub_->close(peer.id);  // one connection per robot
        return;
      }
    }
    collected_[peer.id] = Collected{peer, std::move(body), robot, pose};
    if (collected_.size() == expected_.size()) boost::asio::post(io_, [this] { gathered(); });
  }

  void gathered() {
    if (!gathering_) return;
    const ont::Handover h = *gathering_;
    gathering_.reset();
    if (gather_timer_) gather_timer_->cancel();
    const std::string silent_master = current_.leader.name;
    const long steps = options_.scenario.steps();
    // The mission goes on from the step it is at now, counted from the
    // last step this robot acted on.
    const double silent =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - silent_since_).count();
    const long k = std::min<long>(
        static_cast<long>(silent_k_) + static_cast<long>(std::floor(silent / options_.scenario.dt)),
        steps);
    std::map<std::string, Pose> poses;
    for (const auto& r : h.robots) poses[r.name] = r.pose;
    std::set<std::string> joined;
    for (const auto& [id, c] : collected_) {
      poses[c.robot] = c.pose;
      joined.insert(c.robot);
    }
    // A robot that did not come is out, standing where the formation
    // started it (its newest pose is not known here).
    std::set<std::string> out{silent_master};
    for (const auto& [name, pose] : out_) out.insert(name);
    for (const auto& name : expected_) {
      if (joined.contains(name)) continue;
      out.insert(name);
      spdlog::warn("{}: {} did not join within {} s; it is out of the formation",
                   options_.follower.name, name,
                   format_number(options_.scenario.transport.join_timeout));
    }
    const auto start_of = [&](const std::string& name) {
      if (out_.contains(name)) return out_.at(name);
      if (current_.leader.name == name) return current_.leader.initial_pose;
      for (const auto& f : current_.followers) {
        if (f.name == name) return f.initial_pose;
      }
      return Pose{};
    };
    for (const auto& name : out) {
      if (!poses.contains(name)) poses[name] = start_of(name);
    }
    ont::Handover next;
    next.k = k;
    next.to = options_.follower.name;
    next.endpoint = bound_;
    next.why = ont::HandoverReason::kLost;
    next.out.assign(out.begin(), out.end());
    for (const auto& [name, pose] : poses) next.robots.push_back({name, pose, Twist{}});
    if (const std::string bad = told(next, silent_master); !bad.empty()) {
      spdlog::error("{}: can not lead: {}", options_.follower.name, bad);
      return done(kExitRunFailed);
    }
    started_by_->last_heard = options_.scenario.time(static_cast<long>(silent_k_) - 1);
    spdlog::warn("{}: leads from step {} ({} s after {} fell silent), {} robot(s) joined",
                 options_.follower.name, k, format_number(silent), silent_master, joined.size());
    auto period = std::make_unique<MasterPeriod>();
    period->run = options_.scenario;
    period->digest = options_.digest;
    period->first = k;
    period->after_handover = true;
    period->schedule = schedule_;
    period->out = out_;
    period->started_by = started_by_;
    master(std::make_unique<Scenario>(current_), std::move(period));
    // Every robot learns the formation it now follows: the handover made
    // from the gathered poses (a candidate follows it to lead later).
    leader_run_->inform_all(ont::encode_content(ont::Content{next}));
    // The takeover's record, at once: a master killed in its period leaves
    // no summary.json, and the merge takes the record from here.
    if (const auto dir = period_dir(options_.masters_out, k); !dir.empty()) {
      write_file_atomically(dir / "takeover.json", started_by_->to_json().dump(2) + "\n");
    }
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
  bool hub_started_ = false;
  // A realtime candidate gathering its robots.
  std::optional<ont::Handover> gathering_;
  std::set<std::string> expected_;
  std::map<net::PeerId, Collected> collected_;
  std::unique_ptr<boost::asio::steady_timer> gather_timer_;
  std::chrono::steady_clock::time_point silent_since_;
  std::int64_t silent_k_ = 0;
  bool done_ = false;
  int exit_code_ = 0;
};

}  // namespace

std::string realtime_leadership_refusal(const Scenario& scenario) {
  if (!scenario.leadership || scenario.clock.mode != ClockSpec::Mode::kRealtime) return "";
  const LeadershipSpec& spec = *scenario.leadership;
  const std::string why =
      ": a realtime piconet of processes hands over when its master falls silent (its process "
      "killed); scheduled changes, losses and link models of a leadership run are lockstep's "
      "(leader --local simulates them)";
  if (!spec.changes.empty()) return "leadership.changes" + why;
  if (!spec.losses.empty()) return "leadership.losses" + why;
  if (link::has_link_model(scenario)) return "link" + why;
  for (std::size_t j = 0; j < spec.succession.size(); ++j) {
    if (spec.succession[j].link) {
      return "leadership.succession[" + std::to_string(j) + "].link" + why;
    }
  }
  return "";
}

int run_leader_with_succession(const SuccessionOptions& options) {
  SuccessionRun run(options);
  return run.run_leader();
}

int run_candidate(const SuccessionOptions& options) {
  SuccessionRun run(options);
  return run.run_candidate();
}

}  // namespace piconet::leader
