// The leader's units (roster, lockstep and realtime clocks, the run) driven
// with a fake network and in-process followers: no sockets, no processes.
#include "leader/leader_run.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <set>

#include <boost/asio/io_context.hpp>
#include <chrono>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "common/scenario_json.hpp"
#include "common/simulate.hpp"
#include "fake_piconet.hpp"

namespace piconet::leader {
namespace {

using testing::FakeFollower;
using testing::FakeNetwork;
using ::testing::HasSubstr;
namespace ont = acl::ontology;

/// A three-level formation: f1 follows the leader, f2 follows f1, f3 (SSC)
/// follows f1 and f2.
nlohmann::json three_levels(double duration = 1.0) {
  return nlohmann::json::parse(R"({
    "name": "three_levels", "duration": 1.0, "dt": 0.01,
    "transport": {"join_timeout": 5},
    "leader": {"initial_pose": {"x": 0, "y": 0, "theta": 0}, "trajectory": {"type": "eight"},
               "controller": {"type": "dynamic_feedback"}},
    "followers": [
      {"name": "f3", "initial_pose": {"x": -5, "y": 0.5, "theta": 0},
       "controller": {"type": "ssc", "leader_1": "f1", "leader_2": "f2",
                      "target": {"l_1d": 2.5, "l_2d": 2.5, "d": 1, "phi_1d": "-3*pi/4"}}},
      {"name": "f1", "initial_pose": {"x": -2.5, "y": 2.5, "theta": 0},
       "controller": {"type": "sbc", "leader": "leader",
                      "target": {"l_d": 2.5, "phi_d": "2*pi/3", "d": 1}},
       "limits": {"omega_max": 0.5}},
      {"name": "f2", "initial_pose": {"x": -2.5, "y": -2.5, "theta": 0.3},
       "controller": {"type": "sbc", "leader": "f1",
                      "target": {"l_d": 2.5, "phi_d": "-2*pi/3", "d": 1}}}
    ]})")
      .patch(nlohmann::json::parse(R"([{"op": "replace", "path": "/duration", "value": )" +
                                   std::to_string(duration) + "}]"));
}

class LeaderRunTest : public ::testing::Test {
 protected:
  // The rows are kept to compare them with simulate()'s (a process keeps the
  // newest only: NewestRowsOnlyKeepTheSameRunInBoundedMemory).
  LeaderRunTest() { options_.rows = RowRetention::kAll; }
  void make(const nlohmann::json& j, std::size_t limit = 7) {
    scenario_ = scenario_from_json(j);
    network_ = std::make_unique<FakeNetwork>(io_, limit);
    run_ = std::make_unique<LeaderRun>(io_.get_executor(), scenario_, options_, *network_,
                                       "fake://leader", [this] { shut_down_ = true; });
    network_->attach(*run_);
    for (const auto& f : scenario_.followers) {
      followers_.push_back(std::make_unique<FakeFollower>(*network_, f.name));
    }
    run_->start();
  }
  FakeFollower& follower(const std::string& name) {
    for (auto& f : followers_) {
      if (f->assignment ? f->assignment->follower.name == name : false) return *f;
    }
    for (std::size_t i = 0; i < scenario_.followers.size(); ++i) {
      if (scenario_.followers[i].name == name) return *followers_[i];
    }
    throw std::logic_error("no follower " + name);
  }
  void join_all() {
    for (auto& f : followers_) f->join();
  }
  /// Runs until the run has ended and shut its network down (or `limit`).
  bool run_to_end(std::chrono::milliseconds limit = std::chrono::seconds(20)) {
    const auto until = std::chrono::steady_clock::now() + limit;
    while (!shut_down_ && std::chrono::steady_clock::now() < until) {
      io_.run_for(std::chrono::milliseconds(10));
      io_.restart();
    }
    return shut_down_;
  }
  void run_for(std::chrono::milliseconds d) {
    io_.run_for(d);
    io_.restart();
  }
  /// Runs until the leader has recorded step k (or 10 s).
  void run_until_step(long k) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (std::chrono::steady_clock::now() < until) {
      const auto& rows = run_->recorder().run(0).rows;
      if (!rows.empty() && rows.back().k >= k) return;
      run_for(std::chrono::milliseconds(2));
    }
  }
  static nlohmann::json without_network(nlohmann::json summary) {
    summary.erase("network");
    return summary;
  }

  boost::asio::io_context io_;
  NetworkOptions options_;
  Scenario scenario_;
  std::unique_ptr<FakeNetwork> network_;
  std::unique_ptr<LeaderRun> run_;
  std::vector<std::unique_ptr<FakeFollower>> followers_;
  bool shut_down_ = false;
};

TEST_F(LeaderRunTest, LockstepThroughAThreeLevelFormationEqualsSimulate) {
  make(three_levels());
  join_all();
  ASSERT_TRUE(run_to_end());
  EXPECT_EQ(run_->exit_code(), kExitOk);
  const SimulationResult sim = simulate(scenario_);
  const Recorder& rec = run_->recorder();
  ASSERT_EQ(rec.robot_count(), sim.robots.size());
  for (std::size_t r = 0; r < sim.robots.size(); ++r) {
    SCOPED_TRACE(sim.robots[r].name);
    EXPECT_EQ(rec.run(r).rows, sim.robots[r].rows);  // bit for bit
  }
  // Each follower's own rows (its law fed the states relayed to it) are
  // simulate()'s too: f2 got f1's state of the same step, f3 both.
  for (std::size_t i = 0; i < scenario_.followers.size(); ++i) {
    auto expected = sim.robots[1 + i].rows;
    for (auto& row : expected) row.position_error.reset();
    EXPECT_EQ(followers_[i]->rows, expected) << scenario_.followers[i].name;
  }
  EXPECT_EQ(without_network(run_->summary()), summary_to_json(sim.summary));
  EXPECT_EQ(run_->summary()["network"]["levels"], 3);
  EXPECT_EQ(run_->summary()["network"]["completed_steps"], 101);
  // Every follower got its agree, 101 steps and the final cancel.
  for (const auto& f : followers_) {
    EXPECT_EQ(f->contents<ont::Step>().size(), 101u);
    ASSERT_EQ(f->contents<ont::Cancellation>().size(), 1u);
    EXPECT_EQ(f->contents<ont::Cancellation>()[0].reason, ont::CancelReason::kRunComplete);
  }
}

TEST_F(LeaderRunTest, NewestRowsOnlyKeepTheSameRunInBoundedMemory) {
  // What a leader process keeps: one row per robot, whatever the run's
  // length; the rows it streams and its summary are the same.
  options_.rows = RowRetention::kNewest;
  make(three_levels());
  join_all();
  ASSERT_TRUE(run_to_end());
  EXPECT_EQ(run_->exit_code(), kExitOk);
  const SimulationResult sim = simulate(scenario_);
  const Recorder& rec = run_->recorder();
  for (std::size_t r = 0; r < sim.robots.size(); ++r) {
    SCOPED_TRACE(sim.robots[r].name);
    ASSERT_EQ(rec.run(r).rows.size(), 1u);
    EXPECT_EQ(rec.run(r).rows.back(), sim.robots[r].rows.back());
    EXPECT_EQ(rec.recorded(r), sim.robots[r].rows.size());
    EXPECT_LE(rec.run(r).rows.capacity(), 2u);  // nothing reserved for the run
  }
  EXPECT_EQ(rec.leader_rows(), 101u);
  EXPECT_EQ(without_network(run_->summary()), summary_to_json(sim.summary));
}

/// three_levels() under a link model: f2 extrapolates, f3 holds.
nlohmann::json three_levels_linked(const nlohmann::json& link) {
  nlohmann::json j = three_levels(1.5);
  j["link"] = link;
  j["stale_after"] = 0.03;
  j["followers"][2]["stale_policy"] = "extrapolate";  // f2
  j["followers"][0]["stale_policy"] = "hold";         // f3
  return j;
}

class LinkedLeaderRunTest : public LeaderRunTest,
                            public ::testing::WithParamInterface<const char*> {};

TEST_P(LinkedLeaderRunTest, LockstepUnderALinkModelEqualsSimulate) {
  const nlohmann::json link =
      std::string(GetParam()) == "faults"
          ? nlohmann::json{{"model", "faults"}, {"seed", 5},
                           {"loss_down", 0.2},  {"loss_up", 0.2},
                           {"delay", 0.004},    {"jitter", 0.015},
                           {"bandwidth", 2e5},  {"disconnects", {{{"from", 0.5}, {"to", 0.8}}}}}
          : nlohmann::json{{"model", "bluetooth-br"}, {"seed", 2}, {"packet_error_rate", 0.1}};
  make(three_levels_linked(link));
  join_all();
  ASSERT_TRUE(run_to_end());
  EXPECT_EQ(run_->exit_code(), kExitOk);
  const SimulationResult sim = simulate(scenario_);
  const Recorder& rec = run_->recorder();
  ASSERT_EQ(rec.robot_count(), sim.robots.size());
  for (std::size_t r = 0; r < sim.robots.size(); ++r) {
    SCOPED_TRACE(sim.robots[r].name);
    EXPECT_EQ(rec.run(r).rows, sim.robots[r].rows);  // bit for bit, link columns too
  }
  EXPECT_EQ(without_network(run_->summary()), summary_to_json(sim.summary));
  ASSERT_TRUE(run_->summary().contains("links"));
  // Each follower acted on what the step told it: old states, stale actions.
  std::set<std::string> actions;
  for (const auto& f : followers_) {
    for (const auto& step : f->contents<ont::Step>()) {
      ASSERT_TRUE(step.link);
      actions.insert(std::string(ont::to_string(step.link->action)));
      for (const auto held : step.link->held) EXPECT_LE(held, step.k);
    }
  }
  EXPECT_TRUE(actions.contains("waiting"));
  EXPECT_TRUE(actions.contains("fresh"));
  EXPECT_GT(actions.size(), 2u);
}

INSTANTIATE_TEST_SUITE_P(Models, LinkedLeaderRunTest, ::testing::Values("faults", "bluetooth-br"));

TEST_F(LeaderRunTest, FollowersThatOfferTheBitEfficientFormGetItAfterTheAgree) {
  // acl/PROTOCOL.md section 12.1: f3 and f2 offer it, f1 does not; the run
  // is simulate()'s bit for bit all the same.
  make(three_levels(0.05));
  followers_[0]->offer = acl::Representation::kBitEfficient;
  followers_[2]->offer = acl::Representation::kBitEfficient;
  // A malformed bit-efficient body is answered as a malformed string one.
  FakeFollower garbage(*network_, "garbage");
  const auto garbage_peer = network_->connect(&garbage).id;
  network_->deliver(garbage_peer, std::string("\xfa\x10\x08\x0e", 4));
  run_for(std::chrono::milliseconds(20));
  ASSERT_EQ(garbage.contents<ont::NotUnderstood>().size(), 1u);
  EXPECT_EQ(garbage.contents<ont::NotUnderstood>()[0].reason,
            ont::NotUnderstoodReason::kBadMessage);
  EXPECT_THAT(garbage.contents<ont::NotUnderstood>()[0].text,
              HasSubstr("offset 3: unknown message parameter code 0x0E"));
  network_->hang_up(garbage_peer);
  join_all();
  ASSERT_TRUE(run_to_end());
  EXPECT_EQ(run_->exit_code(), kExitOk);
  const SimulationResult sim = simulate(scenario_);
  for (std::size_t r = 0; r < sim.robots.size(); ++r) {
    EXPECT_EQ(run_->recorder().run(r).rows, sim.robots[r].rows) << sim.robots[r].name;
  }
  for (std::size_t i = 0; i < followers_.size(); ++i) {
    const auto& f = *followers_[i];
    SCOPED_TRACE(scenario_.followers[i].name);
    ASSERT_EQ(f.bit_efficient.size(), f.received.size());
    ASSERT_GE(f.received.size(), 3u);
    EXPECT_FALSE(f.bit_efficient.front());  // the agree: string form
    EXPECT_TRUE(std::holds_alternative<ont::Assignment>(f.received.front().content));
    const bool offered = f.offer.has_value();
    EXPECT_EQ(f.representation,
              offered ? acl::Representation::kBitEfficient : acl::Representation::kString);
    for (std::size_t n = 1; n < f.received.size(); ++n) {
      EXPECT_EQ(f.bit_efficient[n], offered) << n;  // steps and the cancel
    }
    EXPECT_EQ(f.contents<ont::Step>().size(), 6u);
    EXPECT_EQ(f.contents<ont::Cancellation>().size(), 1u);
  }
}

TEST_F(LeaderRunTest, TheStepToADeeperLevelRelaysTheReportOfTheSameStep) {
  make(three_levels(0.1));
  join_all();
  ASSERT_TRUE(run_to_end());
  const auto f3_steps = follower("f3").contents<ont::Step>();
  ASSERT_EQ(f3_steps.size(), 11u);
  const SimulationResult sim = simulate(scenario_);
  for (const auto& step : f3_steps) {
    ASSERT_EQ(step.robots.size(), 2u);
    EXPECT_EQ(step.robots[0].name, "f1");
    EXPECT_EQ(step.robots[1].name, "f2");
    EXPECT_EQ(step.robots[0].pose, sim.robots[2].rows[static_cast<std::size_t>(step.k)].pose);
    EXPECT_EQ(step.robots[1].twist, sim.robots[3].rows[static_cast<std::size_t>(step.k)].twist);
  }
}

TEST_F(LeaderRunTest, RefusesUnknownAndDuplicateRobotsAndAnswersWhatComesBeforeAJoin) {
  make(three_levels(0.05));
  FakeFollower stranger(*network_, "nobody");
  stranger.join();
  FakeFollower early(*network_, "early");
  const auto early_peer = network_->connect(&early).id;
  network_->deliver(early_peer, "(inform :sender (agent-identifier :name x))");
  FakeFollower garbage(*network_, "garbage");
  const auto garbage_peer = network_->connect(&garbage).id;
  network_->deliver(garbage_peer, "not a message");
  run_for(std::chrono::milliseconds(50));
  ASSERT_EQ(stranger.contents<ont::Refusal>().size(), 1u);
  EXPECT_EQ(stranger.contents<ont::Refusal>()[0].reason, ont::RefuseReason::kUnknownRobot);
  EXPECT_FALSE(network_->is_open(stranger.peer()));
  ASSERT_EQ(garbage.contents<ont::NotUnderstood>().size(), 1u);
  EXPECT_EQ(garbage.contents<ont::NotUnderstood>()[0].reason,
            ont::NotUnderstoodReason::kBadMessage);
  EXPECT_THAT(garbage.contents<ont::NotUnderstood>()[0].text, HasSubstr("offset"));
  EXPECT_FALSE(network_->is_open(garbage_peer));  // closed after its first bad frame

  followers_[1]->join();  // f1
  FakeFollower impostor(*network_, "f1");
  run_for(std::chrono::milliseconds(20));
  impostor.join();
  run_for(std::chrono::milliseconds(20));
  ASSERT_EQ(impostor.contents<ont::Refusal>().size(), 1u);
  EXPECT_EQ(impostor.contents<ont::Refusal>()[0].reason, ont::RefuseReason::kDuplicateRobot);
  EXPECT_EQ(follower("f1").contents<ont::Assignment>().size(), 1u);
  followers_[0]->join();
  followers_[2]->join();
  network_->hang_up(early_peer);
  network_->hang_up(garbage_peer);
  ASSERT_TRUE(run_to_end());
  EXPECT_EQ(run_->exit_code(), kExitOk);
}

TEST_F(LeaderRunTest, AHandoverFromAFollowerIsUnexpectedAndTheRunGoesOn) {
  // Only the master sends an inform (handover ...) (acl/PROTOCOL.md section
  // 15); from a follower it is a content a follower must not send, answered
  // as the others are.
  make(three_levels(0.05));
  join_all();
  ont::Envelope e;
  e.sender.name = "f1";
  e.receivers = {acl::AgentIdentifier{"leader", {}, {}, {}}};
  e.conversation_id = "formation-f1";
  e.reply_with = "claim-1";
  follower("f1").send_raw(ont::encode(e, ont::Handover{1,
                                                       "f1",
                                                       "tcp://127.0.0.1:1",
                                                       ont::HandoverReason::kScheduled,
                                                       {},
                                                       {ont::RobotReport{"f1", Pose{}, Twist{}}}}));
  ASSERT_TRUE(run_to_end());
  EXPECT_EQ(run_->exit_code(), kExitOk);
  const auto nu = follower("f1").contents<ont::NotUnderstood>();
  ASSERT_EQ(nu.size(), 1u);
  EXPECT_EQ(nu[0].reason, ont::NotUnderstoodReason::kUnexpected);
  EXPECT_EQ(nu[0].text, "inform has no place in a running formation");
}

TEST_F(LeaderRunTest, AFullPiconetRefusesAndTheJoinTimeoutNamesWhoIsMissing) {
  auto j = three_levels(0.05);
  j["transport"]["join_timeout"] = 0.1;
  make(j, 2);
  join_all();
  ASSERT_TRUE(run_to_end());
  std::size_t refused = 0;
  for (const auto& f : followers_) {
    for (const auto& r : f->contents<ont::Refusal>()) {
      EXPECT_EQ(r.reason, ont::RefuseReason::kPiconetFull);
      EXPECT_THAT(r.text, HasSubstr("maximum of 2"));
      ++refused;
    }
  }
  EXPECT_EQ(refused, 1u);
  EXPECT_EQ(run_->exit_code(), kExitRunFailed);
  EXPECT_THAT(run_->summary()["network"]["error"].get<std::string>(),
              HasSubstr("2 of 3 followers have joined; missing: f2"));
}

TEST_F(LeaderRunTest, ALockstepReplyToTheWrongStepIsRefusedAndTheStepTimesOut) {
  options_.reply_timeout = 0.2;
  make(three_levels(0.1));
  follower("f2").tamper = [](ont::StepReply& reply, ont::Envelope&) {
    if (reply.k == 3) reply.k = 2;  // a late answer, as if to the step before
  };
  join_all();
  ASSERT_TRUE(run_to_end());
  EXPECT_EQ(run_->exit_code(), kExitRunFailed);
  const auto nu = follower("f2").contents<ont::NotUnderstood>();
  ASSERT_EQ(nu.size(), 1u);
  EXPECT_EQ(nu[0].reason, ont::NotUnderstoodReason::kUnexpected);
  EXPECT_EQ(nu[0].text, "state.k: got 2, expected 3");
  EXPECT_THAT(run_->summary()["network"]["error"].get<std::string>(),
              HasSubstr("no reply to step 3 within 0.2 s from f2"));
  EXPECT_EQ(run_->recorder().leader_rows(), 3u);  // steps 0..2, every robot
  for (std::size_t r = 0; r < run_->recorder().robot_count(); ++r) {
    EXPECT_EQ(run_->recorder().run(r).rows.size(), 3u);
  }
}

TEST_F(LeaderRunTest, ALockstepReplyMustMatchTheStepInEveryField) {
  struct Case {
    std::function<void(ont::StepReply&, ont::Envelope&)> tamper;
    std::string text;
  };
  const std::vector<Case> cases = {
      {[](ont::StepReply& r, ont::Envelope&) { r.t += 1e-15; },
       "state.t: got 0.010000000000001, expected 0.01"},
      {[](ont::StepReply&, ont::Envelope& e) { e.in_reply_to = "step-0"; },
       ":in-reply-to: got step-0, expected step-1"},
      {[](ont::StepReply& r, ont::Envelope&) { r.status = ont::FollowerStatus::kBraking; },
       "state.status: got braking, expected tracking"},
      {[](ont::StepReply& r, ont::Envelope&) { r.robot.name = "f3"; },
       "state.robot.name: got f3, expected f1"},
      {[](ont::StepReply&, ont::Envelope& e) { e.conversation_id = "formation-f3"; },
       ":conversation-id: got formation-f3, expected formation-f1"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.text);
    followers_.clear();
    shut_down_ = false;
    options_.reply_timeout = 0.1;
    make(three_levels(0.05));
    follower("f1").tamper = [&c](ont::StepReply& r, ont::Envelope& e) {
      if (r.k == 1) c.tamper(r, e);
    };
    join_all();
    ASSERT_TRUE(run_to_end());
    EXPECT_EQ(run_->exit_code(), kExitRunFailed);
    const auto nu = follower("f1").contents<ont::NotUnderstood>();
    ASSERT_EQ(nu.size(), 1u);
    EXPECT_EQ(nu[0].text, c.text);
    EXPECT_EQ(run_->recorder().leader_rows(), 1u);
  }
}

TEST_F(LeaderRunTest, AFollowerLostInLockstepEndsTheRunWithCompleteTraces) {
  make(three_levels(0.5));
  follower("f2").hang_up_at = 10;
  join_all();
  ASSERT_TRUE(run_to_end());
  EXPECT_EQ(run_->exit_code(), kExitRunFailed);
  EXPECT_THAT(run_->summary()["network"]["error"].get<std::string>(),
              HasSubstr("follower f2 lost at step 10"));
  EXPECT_EQ(run_->summary()["network"]["lost"], nlohmann::json::array({"f2"}));
  for (std::size_t r = 0; r < run_->recorder().robot_count(); ++r) {
    EXPECT_EQ(run_->recorder().run(r).rows.size(), 10u);
  }
  for (const char* name : {"f1", "f3"}) {
    const auto cancels = follower(name).contents<ont::Cancellation>();
    ASSERT_EQ(cancels.size(), 1u) << name;
    EXPECT_EQ(cancels[0].reason, ont::CancelReason::kPeerLost);
  }
}

TEST_F(LeaderRunTest, RealtimeCarriesOnWithoutALostFollower) {
  auto j = three_levels(0.2);
  j["clock"] = {{"mode", "realtime"}, {"rate_hz", 500}, {"stale_after", 0.1}};
  make(j);
  follower("f3").hang_up_at = 5;
  join_all();
  ASSERT_TRUE(run_to_end());
  EXPECT_EQ(run_->exit_code(), kExitOk);
  const auto& s = run_->summary();
  EXPECT_EQ(s["clock"], "realtime");
  EXPECT_EQ(s["network"]["lost"], nlohmann::json::array({"f3"}));
  EXPECT_EQ(s["realtime"]["ticks"], 21);
  EXPECT_EQ(run_->recorder().leader_rows(), 21u);
  EXPECT_LE(run_->recorder().run(1).rows.size(), 5u);  // f3: nothing from step 5 on
  EXPECT_GT(s["realtime"]["round_trip"]["count"].get<long>(), 0);
  // Where the round trip goes: one lateness and one work time per computed
  // tick, and each follower's own round trips adding up to all of them.
  EXPECT_EQ(s["realtime"]["tick_lateness"]["count"], 21);
  EXPECT_EQ(s["realtime"]["tick_work"]["count"], 21);
  EXPECT_GE(s["realtime"]["tick_work"]["p50"].get<double>(), 0.0);
  long by_follower = 0;
  for (const char* name : {"f1", "f2", "f3"}) {
    by_follower += s["realtime"]["round_trip_by_follower"][name]["count"].get<long>();
  }
  EXPECT_EQ(by_follower, s["realtime"]["round_trip"]["count"].get<long>());
  EXPECT_LE(s["realtime"]["round_trip_by_follower"]["f3"]["count"].get<long>(), 5);
  EXPECT_EQ(follower("f1").contents<ont::Cancellation>().size(), 1u);
}

TEST_F(LeaderRunTest, RealtimeRefusesAStateForAStepNeverSent) {
  auto j = three_levels(0.1);
  j["clock"] = {{"mode", "realtime"}, {"rate_hz", 500}, {"stale_after", 0.1}};
  make(j);
  follower("f1").tamper = [](ont::StepReply& r, ont::Envelope& e) {
    if (r.k == 2) {
      r.k = 1000;
      e.in_reply_to = "step-1000";
    }
  };
  join_all();
  ASSERT_TRUE(run_to_end());
  EXPECT_EQ(run_->exit_code(), kExitOk);
  const auto nu = follower("f1").contents<ont::NotUnderstood>();
  ASSERT_EQ(nu.size(), 1u);
  EXPECT_THAT(nu[0].text, HasSubstr("state.k: got 1000, expected a step sent"));
}

TEST_F(LeaderRunTest, RealtimeDropsAReplyPastTheWindowOfStepsKeptAsLateNotWrong) {
  // f1 answers steps 2..299 with its reply to step 1 again (ignored as
  // repeated), then at step 300 sends its reply to step 2: a step it was
  // sent, which has left the leader's window of 256 steps. An overloaded
  // link delivers such replies; the leader drops and counts it, and neither
  // refuses it nor loses f1. (401 steps of 10 ms at 500 Hz: 0.8 s.)
  auto j = three_levels(4.0);
  j["clock"] = {{"mode", "realtime"}, {"rate_hz", 500}, {"stale_after", 0.1}};
  make(j);
  follower("f1").tamper = [](ont::StepReply& r, ont::Envelope& e) {
    std::int64_t k = r.k;
    if (r.k >= 2 && r.k < 300) k = 1;
    if (r.k == 300) k = 2;
    if (k != r.k) {
      r.k = k;
      r.t = static_cast<double>(k) * 0.01;
      e.in_reply_to = ont::step_reply_with(k);
    }
  };
  join_all();
  ASSERT_TRUE(run_to_end());
  EXPECT_EQ(run_->exit_code(), kExitOk);
  EXPECT_TRUE(follower("f1").contents<ont::NotUnderstood>().empty());
  const auto& realtime = run_->summary()["realtime"];
  EXPECT_EQ(realtime["replies_past_window"], 1);
  EXPECT_GE(realtime["late_replies"], 298);
  EXPECT_TRUE(run_->summary()["network"]["lost"].empty());
}

TEST_F(LeaderRunTest, AConnectionThatDoesNotJoinIsClosedAfterTheHandshakeTimeout) {
  options_.handshake_timeout = 0.02;
  make(three_levels(0.05));
  FakeFollower mute(*network_, "mute");
  const auto peer = network_->connect(&mute).id;
  run_for(std::chrono::milliseconds(100));
  EXPECT_TRUE(network_->was_closed(peer));
}

/// Every step f2 was sent holds f1 within the bounds: a bad value is never relayed.
void expect_relayed_within_bounds(const FakeFollower& f) {
  for (const auto& step : f.contents<ont::Step>()) {
    for (const auto& r : step.robots) {
      EXPECT_LE(std::fabs(r.pose.x), 1e6) << "step " << step.k;
      EXPECT_LE(std::fabs(r.pose.theta), 100.0) << "step " << step.k;
      EXPECT_LE(std::fabs(r.twist.v), 1e4) << "step " << step.k;
    }
  }
}

TEST_F(LeaderRunTest, AStateWithAValueOutOfBoundsDropsItsFollowerAndIsNeverRelayed) {
  struct Case {
    std::function<void(ont::StepReply&)> tamper;
    std::string text;
  };
  const std::vector<Case> cases = {
      {[](ont::StepReply& r) { r.robot.pose.x = 1.7e308; },
       "state.robot.x = 1.7e+308: must be finite and within +-1e+06 m"},
      {[](ont::StepReply& r) { r.robot.pose.theta = 1e300; },
       "state.robot.theta = 1e+300: must be finite and within +-100 rad"},
      {[](ont::StepReply& r) { r.robot.twist.v = -2e5; },
       "state.robot.v = -2e+05: must be finite and within +-10000 m/s"},
      {[](ont::StepReply& r) {
         r.commanded = Twist{0.1, 1e6};
       },
       "state.commanded.omega = 1e+06: must be finite and within +-1e+05 rad/s"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.text);
    followers_.clear();
    shut_down_ = false;
    make(three_levels(0.05));
    follower("f1").tamper = [&c](ont::StepReply& r, ont::Envelope&) {
      if (r.k == 2) c.tamper(r);
    };
    join_all();
    ASSERT_TRUE(run_to_end());
    EXPECT_EQ(run_->exit_code(), kExitRunFailed);
    const auto nu = follower("f1").contents<ont::NotUnderstood>();
    ASSERT_EQ(nu.size(), 1u);
    EXPECT_EQ(nu[0].reason, ont::NotUnderstoodReason::kBadContent);
    EXPECT_EQ(nu[0].text, c.text);
    const auto& network = run_->summary()["network"];
    ASSERT_EQ(network["dropped"].size(), 1u);
    EXPECT_EQ(network["dropped"][0]["robot"], "f1");
    EXPECT_EQ(network["dropped"][0]["reason"], "bad value: " + c.text);
    EXPECT_EQ(network["lost"], nlohmann::json::array({"f1"}));
    EXPECT_EQ(run_->recorder().leader_rows(), 2u);  // steps 0 and 1
    expect_relayed_within_bounds(follower("f2"));
    expect_relayed_within_bounds(follower("f3"));
  }
}

TEST_F(LeaderRunTest, RealtimeDropsAFollowerForABadValueAndReleasesItsFollowers) {
  auto j = three_levels(0.2);
  j["clock"] = {{"mode", "realtime"}, {"rate_hz", 500}, {"stale_after", 0.1}};
  make(j);
  follower("f1").tamper = [](ont::StepReply& r, ont::Envelope&) {
    if (r.k >= 5) r.robot.pose.x = 1.7e308;
  };
  join_all();
  ASSERT_TRUE(run_to_end());
  EXPECT_EQ(run_->exit_code(), kExitRunFailed);  // the run completed, with a robot dropped
  const auto& s = run_->summary();
  EXPECT_EQ(s["realtime"]["ticks"], 21);
  EXPECT_THAT(s["network"]["error"].get<std::string>(),
              HasSubstr("run complete, but follower f1 was dropped (bad value: state.robot.x"));
  EXPECT_EQ(s["network"]["dropped"][0]["robot"], "f1");
  EXPECT_EQ(s["network"]["released"].size(), 2u);
  expect_relayed_within_bounds(follower("f2"));
  expect_relayed_within_bounds(follower("f3"));
}

TEST_F(LeaderRunTest, RealtimeReleasesTheFollowersOfALostRobotInsteadOfFeedingItsLastState) {
  auto j = three_levels(0.2);
  j["clock"] = {{"mode", "realtime"}, {"rate_hz", 500}, {"stale_after", 0.1}};
  j["transport"]["rejoin_within"] = 0;  // no place kept: released at once
  make(j);
  follower("f1").hang_up_at = 10;
  join_all();
  ASSERT_TRUE(run_to_end());
  EXPECT_EQ(run_->exit_code(), kExitOk);
  const auto& s = run_->summary();
  EXPECT_EQ(s["network"]["lost"], nlohmann::json::array({"f1"}));
  const auto& released = s["network"]["released"];
  ASSERT_EQ(released.size(), 2u);
  // f2 follows f1; f3 follows f1 and f2.
  EXPECT_EQ(released[0]["robot"], "f3");  // scenario order: f3, f1, f2
  EXPECT_EQ(released[1]["robot"], "f2");
  EXPECT_THAT(released[1]["reason"].get<std::string>(), HasSubstr("f1, which f2 follows, is lost"));
  for (const char* name : {"f2", "f3"}) {
    SCOPED_TRACE(name);
    const auto cancels = follower(name).contents<ont::Cancellation>();
    ASSERT_EQ(cancels.size(), 1u);
    EXPECT_EQ(cancels[0].reason, ont::CancelReason::kPeerLost);
    EXPECT_THAT(cancels[0].text, HasSubstr("f1, which " + std::string(name) + " follows, is lost"));
    // No step after f1's loss: the last one it was sent is at most a tick
    // after f1 hung up at step 10, and none of them holds f1 at rest.
    const auto steps = follower(name).contents<ont::Step>();
    ASSERT_FALSE(steps.empty());
    EXPECT_LE(steps.back().k, 11);
  }
  EXPECT_EQ(run_->recorder().leader_rows(), 21u);
}

/// Inserts ` :X-pad #N"...` (a user parameter the leader ignores, a
/// byte-length string of N bytes) before the message's last ')', so that the
/// body is `bytes` long.
void pad_to(std::string& body, std::size_t bytes) {
  const std::size_t overhead = std::string(" :X-pad #\"").size();
  std::size_t n = bytes - body.size() - overhead;
  n -= std::to_string(n).size();
  body.insert(body.size() - 1, " :X-pad #" + std::to_string(n) + "\"" + std::string(n, 'x'));
}

TEST_F(LeaderRunTest, AReplyOverTheReplyBudgetIsRefusedUnreadAndDropsItsFollower) {
  make(three_levels(0.05));
  // From step 2 on, f1's replies are padded to 64 KiB: valid states (the
  // padding is a user parameter the leader ignores), some 100 times what a
  // state needs.
  follower("f1").rewrite = [](std::int64_t k, std::string& body) {
    if (k >= 2) pad_to(body, 65536);
  };
  join_all();
  ASSERT_TRUE(run_to_end());
  EXPECT_EQ(run_->exit_code(), kExitRunFailed);
  const auto nu = follower("f1").contents<ont::NotUnderstood>();
  ASSERT_EQ(nu.size(), 1u);
  EXPECT_EQ(nu[0].reason, ont::NotUnderstoodReason::kUnexpected);
  EXPECT_THAT(nu[0].text, HasSubstr("reply budget: a frame of 65540 bytes after step-2 with "));
  EXPECT_THAT(nu[0].text, HasSubstr("twice the largest state f1 can send"));
  const auto& network = run_->summary()["network"];
  ASSERT_EQ(network["dropped"].size(), 1u);
  EXPECT_EQ(network["dropped"][0]["robot"], "f1");
  EXPECT_EQ(network["dropped"][0]["reason"], "over budget: " + nu[0].text);
  EXPECT_EQ(network["lost"], nlohmann::json::array({"f1"}));
  EXPECT_THAT(network["error"].get<std::string>(), HasSubstr("follower f1 lost at step 2"));
  // Every robot's trace is complete up to step 1, and equal to simulate()'s.
  const SimulationResult sim = simulate(scenario_);
  const Recorder& rec = run_->recorder();
  for (std::size_t r = 0; r < sim.robots.size(); ++r) {
    SCOPED_TRACE(sim.robots[r].name);
    ASSERT_EQ(rec.run(r).rows.size(), 2u);
    EXPECT_EQ(rec.run(r).rows[0], sim.robots[r].rows[0]);
    EXPECT_EQ(rec.run(r).rows[1], sim.robots[r].rows[1]);
  }
}

TEST_F(LeaderRunTest, RepliesWithinTheReplyBudgetAreTakenAndTheRunEqualsSimulate) {
  // Every state carries as many bytes again as a state of PROTOCOL.md's
  // example (an unknown parameter of a later version, say): within the
  // budget, which is twice the largest state.
  make(three_levels(0.2));
  std::size_t largest = 0;
  for (auto& f : followers_) {
    f->rewrite = [&largest](std::int64_t, std::string& body) {
      if (acl::is_bit_efficient(body)) return;  // binary: left as it is
      pad_to(body, body.size() + 434);
      largest = std::max(largest, body.size());
    };
  }
  // f1 answers in the bit-efficient form, whose budget is its own.
  follower("f1").offer = acl::Representation::kBitEfficient;
  join_all();
  ASSERT_TRUE(run_to_end());
  EXPECT_EQ(run_->exit_code(), kExitOk);
  EXPECT_EQ(run_->summary()["network"]["dropped"].size(), 0u);
  const SimulationResult sim = simulate(scenario_);
  for (std::size_t r = 0; r < sim.robots.size(); ++r) {
    EXPECT_EQ(run_->recorder().run(r).rows, sim.robots[r].rows) << sim.robots[r].name;
  }
  EXPECT_GT(largest, 800u);
}

TEST_F(LeaderRunTest, ManySmallFramesInOneStepAreOverTheBudgetToo) {
  // Not one padded frame but a stream of small bad ones in one step (each
  // would be answered not-understood): the budget cuts them off.
  make(three_levels(0.05));
  follower("f2").rewrite = [this](std::int64_t k, std::string&) {
    if (k != 1) return;
    for (int n = 0; n < 2000; ++n) follower("f2").send_raw("x");
  };
  join_all();
  ASSERT_TRUE(run_to_end());
  EXPECT_EQ(run_->exit_code(), kExitRunFailed);
  const auto nu = follower("f2").contents<ont::NotUnderstood>();
  ASSERT_FALSE(nu.empty());
  EXPECT_LT(nu.size(), 2000u);  // answered until the budget ran out, then dropped
  EXPECT_THAT(nu.back().text, HasSubstr("reply budget: a frame of 5 bytes after step-1"));
  EXPECT_EQ(run_->summary()["network"]["dropped"][0]["robot"], "f2");
}

TEST_F(LeaderRunTest, ASubscribeForAnotherRobotThanTheAuthenticatedHellosIsRefused) {
  make(three_levels(0.05));
  // With a key, the hub reports the robot whose key sealed the peer's
  // frames (the name of its hello): a holder of f2's key asks to join as f1.
  FakeFollower impostor(*network_, "f1");
  impostor.authenticated_as = "f2";
  impostor.join();
  run_for(std::chrono::milliseconds(100));
  const auto refusals = impostor.contents<ont::Refusal>();
  ASSERT_EQ(refusals.size(), 1u);
  EXPECT_EQ(refusals[0].reason, ont::RefuseReason::kBadParameters);
  EXPECT_EQ(refusals[0].text, "authenticated as 'f2' (its hello), joins as 'f1'");
  EXPECT_TRUE(impostor.contents<ont::Assignment>().empty());
  EXPECT_FALSE(network_->is_open(impostor.peer()));
  // f1's place is still free: the real f1, authenticated as f1, joins, and
  // so does the formation; the run equals simulate().
  for (std::size_t i = 0; i < followers_.size(); ++i) {
    followers_[i]->authenticated_as = scenario_.followers[i].name;
  }
  join_all();
  ASSERT_TRUE(run_to_end());
  EXPECT_EQ(run_->exit_code(), kExitOk);
  const SimulationResult sim = simulate(scenario_);
  for (std::size_t r = 0; r < sim.robots.size(); ++r) {
    EXPECT_EQ(run_->recorder().run(r).rows, sim.robots[r].rows) << sim.robots[r].name;
  }
}

TEST_F(LeaderRunTest, RealtimeDropsAFollowerOverItsReplyBudgetAndCarriesOn) {
  auto j = three_levels(0.2);
  j["clock"] = {{"mode", "realtime"}, {"rate_hz", 500}, {"stale_after", 0.1}};
  make(j);
  // At 500 Hz a second's worth is held (500 steps of twice the largest
  // state): 64 KiB states from step 5 on drain it within a few steps.
  follower("f2").rewrite = [](std::int64_t k, std::string& body) {
    if (k >= 5) pad_to(body, 65536);
  };
  join_all();
  ASSERT_TRUE(run_to_end());
  EXPECT_EQ(run_->exit_code(), kExitRunFailed);  // complete, with a robot dropped
  const auto& s = run_->summary();
  EXPECT_EQ(s["realtime"]["ticks"], 21);
  ASSERT_EQ(s["network"]["dropped"].size(), 1u);
  EXPECT_EQ(s["network"]["dropped"][0]["robot"], "f2");
  EXPECT_THAT(s["network"]["dropped"][0]["reason"].get<std::string>(),
              HasSubstr("over budget: reply budget: a frame of 65540 bytes after step-"));
  // f3 follows f2: released, not fed f2's last state.
  ASSERT_EQ(s["network"]["released"].size(), 1u);
  EXPECT_EQ(s["network"]["released"][0]["robot"], "f3");
}

/// Realtime with rejoining: 100 steps of 0.01 s at 200 Hz (0.5 s of wall
/// clock); f1 (followed by f2, and by f3 with f2) hangs up at step 10.
nlohmann::json rejoining(double rejoin_within) {
  auto j = three_levels(1.0);
  j["clock"] = {{"mode", "realtime"}, {"rate_hz", 200}, {"stale_after", 0.05}};
  j["transport"]["rejoin_within"] = rejoin_within;
  return j;
}

TEST_F(LeaderRunTest, RealtimeTakesARejoiningFollowerBackFromThePoseItSends) {
  make(rejoining(10.0));
  follower("f1").hang_up_at = 10;
  join_all();
  run_until_step(5);
  // A second live connection with f1's name is refused.
  FakeFollower twin(*network_, "f1");
  twin.join();
  run_until_step(40);
  ASSERT_EQ(twin.contents<ont::Refusal>().size(), 1u);
  EXPECT_EQ(twin.contents<ont::Refusal>()[0].reason, ont::RefuseReason::kDuplicateRobot);
  // A pose out of bounds is refused, naming the field.
  FakeFollower wild(*network_, "f1");
  wild.pose_at_join = Pose{1e7, 0, 0};
  wild.join();
  for (int n = 0; n < 2500 && wild.received.empty(); ++n) run_for(std::chrono::milliseconds(2));
  ASSERT_EQ(wild.contents<ont::Refusal>().size(), 1u);
  EXPECT_EQ(wild.contents<ont::Refusal>()[0].reason, ont::RefuseReason::kBadParameters);
  EXPECT_THAT(wild.contents<ont::Refusal>()[0].text,
              HasSubstr("join.pose.x = 1e+07: must be finite and within +-1e+06 m"));
  // f1 is back, where it says it is.
  FakeFollower back(*network_, "f1");
  const Pose where{-1.25, 2.5, 0.125};
  back.pose_at_join = where;
  back.join();
  ASSERT_TRUE(run_to_end());
  EXPECT_EQ(run_->exit_code(), kExitOk);
  ASSERT_TRUE(back.assignment.has_value());
  EXPECT_EQ(back.assignment->follower.initial_pose, where);
  const auto& network = run_->summary()["network"];
  EXPECT_EQ(network["lost"], nlohmann::json::array());
  EXPECT_EQ(network["released"], nlohmann::json::array());
  ASSERT_EQ(network["rejoins"].size(), 1u);
  const auto& gap = network["rejoins"][0];
  EXPECT_EQ(gap["robot"], "f1");
  EXPECT_THAT(gap["why"].get<std::string>(), HasSubstr("connection ended"));
  const long lost_k = gap["lost_at"]["k"];
  const long back_k = gap["rejoined_at"]["k"];
  EXPECT_GE(lost_k, 10);
  EXPECT_GE(back_k, 40);
  EXPECT_GT(gap["gap"].get<double>(), 0.0);
  EXPECT_EQ(gap["pose_from"], "subscribe");
  EXPECT_EQ(gap["pose"]["x"].get<double>(), where.x);
  // The new f1's first reply starts where it said; it answers to the end.
  ASSERT_FALSE(back.rows.empty());
  EXPECT_EQ(back.rows.front().pose, where);
  EXPECT_GE(back.rows.front().k, back_k);
  // Robot 2 = followers[1] = f1; its reply to the last step may come after the end.
  EXPECT_GE(run_->recorder().run(2).rows.back().k, 90);
  // f2 follows f1: while f1 was away its steps said brake (the default
  // policy) once f1's state was older than stale_after, with the step f1's
  // state is of; the leader's trace of f2 says so too. Fresh again after.
  long braked = 0;
  bool fresh_after = false;
  for (const auto& st : follower("f2").contents<ont::Step>()) {
    if (st.link) {
      EXPECT_EQ(st.link->action, StaleAction::kBrake) << st.k;
      ASSERT_EQ(st.link->held.size(), 1u);
      EXPECT_LT(st.link->held[0], lost_k + 1) << st.k;
      EXPECT_GT(st.t - static_cast<double>(st.link->held[0]) * 0.01, 0.05) << st.k;
      EXPECT_GT(st.k, lost_k);
      EXPECT_LE(st.k, back_k);
      ++braked;
    } else if (st.k > back_k) {
      fresh_after = true;
    }
  }
  EXPECT_GT(braked, 10);
  EXPECT_TRUE(fresh_after);
  long traced_brake = 0;
  for (const auto& row : run_->recorder().run(3).rows) {  // f2
    if (row.stale_action == "brake") {
      ++traced_brake;
      EXPECT_EQ(row.twist, Twist{}) << row.k;
    } else {
      EXPECT_EQ(row.stale_action, "fresh") << row.k;
    }
    ASSERT_TRUE(row.data_age.has_value());
  }
  EXPECT_GT(traced_brake, 0);
}

TEST_F(LeaderRunTest, RealtimeRejoinWithoutAPoseStartsFromTheLeadersLastStateAndHoldsUnderHold) {
  auto j = rejoining(10.0);
  j["followers"][2]["stale_policy"] = "hold";         // f2
  j["followers"][0]["stale_policy"] = "extrapolate";  // f3 (SSC on f1 and f2)
  make(j);
  follower("f1").hang_up_at = 10;
  join_all();
  run_until_step(40);
  const TraceRow last = run_->recorder().run(2).rows.back();  // f1's newest state
  FakeFollower back(*network_, "f1");
  back.join();
  ASSERT_TRUE(run_to_end());
  EXPECT_EQ(run_->exit_code(), kExitOk);
  const auto& gap = run_->summary()["network"]["rejoins"][0];
  EXPECT_EQ(gap["pose_from"], "leader");
  ASSERT_TRUE(back.assignment.has_value());
  EXPECT_EQ(back.assignment->follower.initial_pose, integrate(last.pose, last.twist, 0.01));
  // f2 held its input while f1 was away.
  long held = 0;
  for (const auto& st : follower("f2").contents<ont::Step>()) {
    if (st.link) {
      EXPECT_EQ(st.link->action, StaleAction::kHold);
      ++held;
    }
  }
  EXPECT_GT(held, 0);
  // f3 extrapolates: its steps carry f1's state as f1 reported it last,
  // with the step it is of, and f2's newest.
  long extrapolated = 0;
  for (const auto& st : follower("f3").contents<ont::Step>()) {
    if (!st.link) continue;
    EXPECT_EQ(st.link->action, StaleAction::kExtrapolate);
    ASSERT_EQ(st.link->held.size(), 2u);
    ASSERT_EQ(st.robots.size(), 2u);
    EXPECT_EQ(st.robots[0].name, "f1");
    if (st.k <= gap["rejoined_at"]["k"].get<long>()) {
      EXPECT_EQ(st.link->held[0], last.k) << st.k;
      EXPECT_EQ(st.robots[0].pose, last.pose) << st.k;
    }
    ++extrapolated;
  }
  EXPECT_GT(extrapolated, 0);
  const auto& rows = run_->recorder().run(3).rows;
  for (std::size_t n = 1; n < rows.size(); ++n) {
    if (rows[n].stale_action == "hold" && rows[n - 1].k + 1 == rows[n].k) {
      EXPECT_EQ(rows[n].twist, rows[n - 1].twist) << rows[n].k;
    }
  }
}

TEST_F(LeaderRunTest, RealtimeARobotNotBackInTimeIsLostAndItsFollowersAreReleased) {
  make(rejoining(0.1));
  follower("f1").hang_up_at = 10;
  join_all();
  ASSERT_TRUE(run_to_end());
  EXPECT_EQ(run_->exit_code(), kExitOk);
  const auto& network = run_->summary()["network"];
  EXPECT_EQ(network["lost"], nlohmann::json::array({"f1"}));
  EXPECT_EQ(network["released"].size(), 2u);
  ASSERT_EQ(network["rejoins"].size(), 1u);
  EXPECT_TRUE(network["rejoins"][0]["rejoined_at"].is_null());
  EXPECT_EQ(network["rejoin_within"], 0.1);
  for (const char* name : {"f2", "f3"}) {
    const auto cancels = follower(name).contents<ont::Cancellation>();
    ASSERT_EQ(cancels.size(), 1u) << name;
    EXPECT_EQ(cancels[0].reason, ont::CancelReason::kPeerLost);
  }
}

}  // namespace
}  // namespace piconet::leader
