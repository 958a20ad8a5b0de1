// The follower's units: the step against simulate(), the checks of the
// agree and of each step, realtime's held input and braking, and the run
// driven through a fake link to the leader.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <boost/asio/io_context.hpp>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>

#include "common/scenario_json.hpp"
#include "common/simulate.hpp"
#include "common/unicycle.hpp"
#include "follower/follower_run.hpp"
#include "follower/follower_step.hpp"
#include "follower_test_support.hpp"

namespace piconet::follower {
namespace {

namespace ont = acl::ontology;
using ::testing::HasSubstr;

Scenario two_robots(const std::string& clock = "lockstep") {
  auto j = nlohmann::json::parse(R"({
    "name": "pair", "duration": 0.5, "dt": 0.01,
    "leader": {"initial_pose": {"x": 0, "y": 0, "theta": 0}, "trajectory": {"type": "eight"},
               "controller": {"type": "dynamic_feedback"}},
    "followers": [
      {"name": "f1", "initial_pose": {"x": -2.5, "y": 2.5, "theta": 0.2},
       "controller": {"type": "sbc", "leader": "leader",
                      "target": {"l_d": 2.5, "phi_d": "2*pi/3", "d": 1}},
       "limits": {"omega_max": 0.4}}]})");
  j["clock"] = {{"mode", clock}, {"rate_hz", 200}, {"stale_after", 0.03}};
  return scenario_from_json(j);
}

using test::assignment_of;

/// The step the leader sends at k: the leader's state from simulate().
ont::Step step_of(const SimulationResult& sim, std::int64_t k) {
  const TraceRow& row = sim.robots[0].rows[static_cast<std::size_t>(k)];
  ont::Step step;
  step.k = k;
  step.t = row.t;
  step.robots = {{"leader", row.pose, row.twist}};
  return step;
}

TEST(FollowerStep, LockstepRowsAndRepliesAreSimulatesBitForBit) {
  const Scenario s = two_robots();
  const SimulationResult sim = simulate(s);
  FollowerStep step("f1", assignment_of(s));
  for (std::int64_t k = 0; k <= s.steps(); ++k) {
    const ont::StepReply reply = step.lockstep(step_of(sim, k));
    const TraceRow& expected = sim.robots[1].rows[static_cast<std::size_t>(k)];
    EXPECT_EQ(reply.k, k);
    EXPECT_EQ(reply.t, expected.t);
    EXPECT_EQ(reply.status, ont::FollowerStatus::kTracking);
    EXPECT_EQ(reply.robot.name, "f1");
    EXPECT_EQ(reply.robot.pose, expected.pose);
    EXPECT_EQ(reply.robot.twist, expected.twist);
    EXPECT_EQ(reply.commanded.has_value(), expected.at_limit());
  }
  auto rows = sim.robots[1].rows;
  for (auto& r : rows) r.position_error.reset();
  EXPECT_EQ(step.rows(), rows);
}

TEST(FollowerStep, LockstepRefusesAStepOutOfOrderOrWithoutItsLeader) {
  const Scenario s = two_robots();
  const SimulationResult sim = simulate(s);
  FollowerStep step("f1", assignment_of(s));
  step.lockstep(step_of(sim, 0));
  try {
    step.lockstep(step_of(sim, 2));
    FAIL() << "expected StepError";
  } catch (const StepError& e) {
    EXPECT_STREQ(e.what(), "the leader sent step 2 where step 1 was due");
  }
  ont::Step other = step_of(sim, 1);
  other.robots[0].name = "f9";
  try {
    step.lockstep(other);
    FAIL() << "expected StepError";
  } catch (const StepError& e) {
    EXPECT_STREQ(e.what(), "step 1 lacks the state of leader");
  }
}

TEST(FollowerStep, AnAgreeIsCheckedAsStrictlyAsAScenarioFile) {
  const Scenario s = two_robots();
  ont::Assignment a = assignment_of(s);
  std::get<SbcLaw>(a.follower.law).gains.k_1 = -2;
  EXPECT_THROW(
      {
        try {
          FollowerStep("f1", a);
        } catch (const ScenarioError& e) {
          EXPECT_STREQ(e.what(), "agree.controller.gains.k_1 = -2: must be > 0");
          throw;
        }
      },
      ScenarioError);
  a = assignment_of(s);
  std::get<SbcLaw>(a.follower.law).target.d = 0;
  EXPECT_THROW(FollowerStep("f1", a), ScenarioError);
  a = assignment_of(s);
  EXPECT_THROW(
      {
        try {
          FollowerStep("f2", a);
        } catch (const std::invalid_argument& e) {
          EXPECT_STREQ(e.what(), "agree.robot: got f1, expected f2");
          throw;
        }
      },
      std::invalid_argument);
}

/// The message of what `f` throws as E.
template <class E, class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  return "(nothing thrown)";
}

TEST(FollowerStep, AnAgreesTimingIsBoundedAndConsistent) {
  const Scenario s = two_robots("realtime");
  struct Case {
    std::function<void(ont::Assignment&)> change;
    std::string text;
  };
  const std::vector<Case> cases = {
      {[](ont::Assignment& a) { a.steps = std::int64_t{1} << 62; },
       "agree.steps = 4611686018427387904: must be within 0..100000000"},
      {[](ont::Assignment& a) {
         a.steps = 100'000'000;
         a.duration = 1e6;
       },
       ""},
      {[](ont::Assignment& a) { a.steps = 49; },
       "agree.steps = 49: must be round(duration / dt) = 50"},
      {[](ont::Assignment& a) { a.duration = 1e-3; },
       "agree.duration = 0.001: must be finite and >= dt"},
      {[](ont::Assignment& a) { a.clock.rate_hz = 0; },
       "agree.clock.rate-hz = 0: must be > 0 and at most 10000"},
      {[](ont::Assignment& a) { a.clock.stale_after = 1e9; },
       "agree.clock.stale-after = 1e+09: must be > 0 and at most 3600"},
      {[](ont::Assignment& a) { a.follower.initial_pose.y = -2e6; },
       "agree.initial_pose.y = -2e+06: must be within +-1e+06"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.text);
    ont::Assignment a = assignment_of(s);
    c.change(a);
    if (c.text.empty()) {
      EXPECT_NO_THROW(FollowerStep("f1", a));  // a 1e8-step run reserves nothing
    } else {
      EXPECT_EQ(error_of<std::exception>([&] { FollowerStep("f1", a); }), c.text);
    }
  }
}

TEST(FollowerStep, AStepWithAValueOutOfBoundsIsNotActedOn) {
  const Scenario lockstep = two_robots();
  const SimulationResult sim = simulate(lockstep);
  FollowerStep step("f1", assignment_of(lockstep));
  ASSERT_NO_THROW(step.lockstep(step_of(sim, 0)));
  ont::Step bad = step_of(sim, 1);
  bad.robots[0].pose.x = 1e300;
  EXPECT_EQ(error_of<StepError>([&] { step.lockstep(bad); }),
            "the leader sent a value out of bounds: step.robots[0].x = 1e+300: must be finite "
            "and within +-1e+06 m");
  bad = step_of(sim, 1);
  bad.t = 0.0100000001;
  EXPECT_THAT(error_of<StepError>([&] { step.lockstep(bad); }),
              HasSubstr("step.t = 0.0100000001: must be k * dt = 0.01 bit for bit"));
  EXPECT_EQ(step.rows().size(), 1u);
  EXPECT_EQ(step.next_k(), 1);

  // Realtime: k beyond the run, and a jump longer than the catch-up cap,
  // refused at once (no loop of 10^15 integrations).
  const Scenario realtime = two_robots("realtime");
  ont::Assignment a = assignment_of(realtime);
  a.duration = 5000;
  a.steps = 500'000;
  FollowerStep rt("f1", a);
  ASSERT_TRUE(rt.realtime(step_of(sim, 0)));
  bad = step_of(sim, 1);
  bad.k = 1'000'000'000'000'000;
  bad.t = static_cast<double>(bad.k) * a.dt;
  const auto started = std::chrono::steady_clock::now();
  EXPECT_EQ(error_of<StepError>([&] { rt.realtime(bad); }),
            "the leader sent a value out of bounds: step.k = 1000000000000000: must be within "
            "0..500000");
  bad.k = 1 + FollowerStep::kMaxCatchUp + 1;
  bad.t = static_cast<double>(bad.k) * a.dt;
  EXPECT_EQ(error_of<StepError>([&] { rt.realtime(bad); }),
            "the leader sent step.k = 100002: a jump of 100001 steps from step 1 with the input "
            "held; at most 100000");
  EXPECT_LT(std::chrono::steady_clock::now() - started, std::chrono::milliseconds(100));
  // At rest (braked), any jump is one step of integration.
  const ont::StepReply braked = rt.brake();
  bad.k = 400'000;
  bad.t = static_cast<double>(bad.k) * a.dt;
  const auto reply = rt.realtime(bad);
  ASSERT_TRUE(reply);
  EXPECT_EQ(reply->robot.pose, braked.robot.pose);
}

TEST(FollowerStep, ANonFiniteInputOfTheLawBrakesAndNamesTheCause) {
  const Scenario s = two_robots();
  const SimulationResult sim = simulate(s);
  ont::Assignment a = assignment_of(s);
  a.follower.limits = {};
  std::get<SbcLaw>(a.follower.law).gains.k_1 = 1e308;  // valid (> 0), but overflows
  FollowerStep step("f1", a);
  const std::string text = error_of<LawError>([&] { step.lockstep(step_of(sim, 0)); });
  EXPECT_THAT(text, HasSubstr("step 0: the sbc law's input."));
  EXPECT_THAT(text, HasSubstr("must be finite"));
  EXPECT_THAT(text, HasSubstr("; braking to (0, 0)"));
  EXPECT_TRUE(step.rows().empty());
  EXPECT_EQ(step.brake().robot.twist, Twist{});
}

TEST(FollowerStep, RealtimeHoldsItsInputOverMissedStepsAndDropsOldOnes) {
  const Scenario s = two_robots("realtime");
  const SimulationResult sim = simulate(s);
  FollowerStep step("f1", assignment_of(s));
  const ont::StepReply first = *step.realtime(step_of(sim, 0));
  const ont::StepReply later = *step.realtime(step_of(sim, 3));
  Pose expected = first.robot.pose;
  for (int j = 0; j < 3; ++j) expected = integrate(expected, first.robot.twist, s.dt);
  EXPECT_EQ(later.robot.pose, expected);
  EXPECT_FALSE(step.realtime(step_of(sim, 2)).has_value());
  // Braking: (0, 0) from the pose reached, and held until the next command.
  const ont::StepReply braking = step.brake();
  EXPECT_EQ(braking.status, ont::FollowerStatus::kBraking);
  EXPECT_EQ(braking.k, 3);
  EXPECT_EQ(braking.t, 3 * s.dt);
  EXPECT_EQ(braking.robot.twist, Twist{});
  const Pose stopped = braking.robot.pose;
  EXPECT_EQ(stopped, integrate(later.robot.pose, later.robot.twist, s.dt));
  const ont::StepReply resumed = *step.realtime(step_of(sim, 7));
  EXPECT_EQ(resumed.robot.pose, stopped);  // steps 4..6 passed at (0, 0)
}

/// A link that records what the follower sends; the test plays the leader.
class FakeLink final : public LeaderLink {
 public:
  void start(Events events) override { events_ = std::move(events); }
  void reconnect() override { ++reconnects; }
  void redirect(const std::string& connect) override { redirected = connect; }
  void send(const ont::Content& content, const std::string& reply_with,
            const std::string& in_reply_to) override {
    sent.push_back({content, reply_with, in_reply_to});
  }
  void send_and_close(const ont::Content& content) override {
    sent.push_back({content, "", ""});
    closed = true;
  }
  void set_leader(const acl::AgentIdentifier& l) override { leader = l.name; }
  void stop() override { closed = true; }

  void deliver(ont::Content content, const std::string& reply_with = "",
               const std::string& sender = "boss") {
    ont::Received r;
    r.envelope.sender.name = sender;
    r.envelope.reply_with = reply_with;
    r.content = std::move(content);
    events_.received(std::move(r));
  }
  struct Sent {
    ont::Content content;
    std::string reply_with, in_reply_to;
  };
  Events events_;
  std::vector<Sent> sent;
  std::string leader;
  bool closed = false;
  int reconnects = 0;
  std::string redirected;
};

class FollowerRunTest : public ::testing::Test {
 protected:
  void SetUp() override {
    options_.name = "f1";
    // CTest runs each test as its own process, several at once: each gets its own folder.
    options_.out = std::filesystem::path(::testing::TempDir()) /
                   ("follower_run_test_" + std::to_string(::getpid()) + "_" +
                    ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(options_.out);
  }
  void TearDown() override { std::filesystem::remove_all(options_.out); }
  FakeLink link_;
  Options options_;
  boost::asio::io_context io_;
};

TEST_F(FollowerRunTest, JoinsAnswersEveryStepAndEndsOnCancelWithItsTrace) {
  const Scenario s = two_robots();
  const SimulationResult sim = simulate(s);
  FollowerRun run(io_.get_executor(), options_, link_);
  run.start();
  link_.events_.connected();
  ASSERT_EQ(link_.sent.size(), 1u);
  EXPECT_EQ(std::get<ont::Join>(link_.sent[0].content).robot, "f1");
  EXPECT_EQ(link_.sent[0].reply_with, "join-f1");
  link_.deliver(assignment_of(s));
  EXPECT_EQ(link_.leader, "boss");
  for (std::int64_t k = 0; k <= s.steps(); ++k) {
    link_.deliver(step_of(sim, k), ont::step_reply_with(k));
  }
  ASSERT_EQ(link_.sent.size(), 2u + static_cast<std::size_t>(s.steps()));
  const auto& last = link_.sent.back();
  EXPECT_EQ(last.in_reply_to, ont::step_reply_with(s.steps()));
  EXPECT_EQ(std::get<ont::StepReply>(last.content).robot.pose, sim.robots[1].rows.back().pose);
  link_.deliver(ont::Cancellation{ont::CancelReason::kRunComplete, "run complete"});
  EXPECT_TRUE(run.finished());
  EXPECT_EQ(run.exit_code(), kExitOk);
  // Its trace is simulate()'s rows of f1 but for the position error (which
  // needs the mission reference only the leader has); streamed, the rows are
  // not kept in memory.
  auto rows = sim.robots[1].rows;
  for (auto& row : rows) row.position_error.reset();
  std::ifstream trace(options_.out / "trace_f1.csv");
  std::stringstream expected;
  write_trace(expected, rows);
  std::stringstream got;
  got << trace.rdbuf();
  EXPECT_EQ(got.str(), expected.str());
  EXPECT_EQ(run.step()->rows_recorded(), static_cast<std::size_t>(s.steps()) + 1);
  EXPECT_TRUE(run.step()->rows().empty());
}

TEST_F(FollowerRunTest, ABadAgreeIsNotFollowed) {
  const Scenario s = two_robots();
  ont::Assignment a = assignment_of(s);
  std::get<SbcLaw>(a.follower.law).target.d = 0;
  FollowerRun run(io_.get_executor(), options_, link_);
  run.start();
  link_.events_.connected();
  link_.deliver(a);
  EXPECT_TRUE(run.finished());
  EXPECT_EQ(run.exit_code(), kExitLeaderLost);
  EXPECT_TRUE(link_.closed);
  const auto& cancel = std::get<ont::Cancellation>(link_.sent.back().content);
  EXPECT_EQ(cancel.reason, ont::CancelReason::kError);
  EXPECT_THAT(cancel.text, HasSubstr("agree.controller.target.d = 0: must be > 0"));
  EXPECT_FALSE(std::filesystem::exists(options_.out / "trace_f1.csv"));
}

TEST_F(FollowerRunTest, ARefusalAStepBeforeTheAgreeAndAStepOutOfOrder) {
  const Scenario s = two_robots();
  const SimulationResult sim = simulate(s);
  {
    FakeLink link;
    FollowerRun run(io_.get_executor(), options_, link);
    run.start();
    link.events_.connected();
    link.deliver(step_of(sim, 0), "step-0");
    const auto& nu = std::get<ont::NotUnderstood>(link.sent.back().content);
    EXPECT_EQ(nu.reason, ont::NotUnderstoodReason::kUnexpected);
    EXPECT_EQ(link.sent.back().in_reply_to, "step-0");
    EXPECT_FALSE(run.finished());
    link.deliver(ont::Refusal{ont::RefuseReason::kPiconetFull, "full"});
    EXPECT_EQ(run.exit_code(), kExitRefused);
  }
  {
    FakeLink link;
    FollowerRun run(io_.get_executor(), options_, link);
    run.start();
    link.events_.connected();
    link.deliver(assignment_of(s));
    link.deliver(step_of(sim, 0), "step-0");
    link.deliver(step_of(sim, 5), "step-5");
    EXPECT_TRUE(run.finished());
    EXPECT_EQ(run.exit_code(), kExitLeaderLost);
    EXPECT_EQ(run.step()->rows_recorded(), 1u);
    EXPECT_TRUE(std::filesystem::exists(options_.out / "trace_f1.csv"));
  }
}

TEST_F(FollowerRunTest, RealtimeBrakesWhenCommandsStopAndSaysSo) {
  const Scenario s = two_robots("realtime");
  const SimulationResult sim = simulate(s);
  FollowerRun run(io_.get_executor(), options_, link_);
  run.start();
  link_.events_.connected();
  link_.deliver(assignment_of(s));
  link_.deliver(step_of(sim, 0), "step-0");
  link_.deliver(step_of(sim, 1), "step-1");  // in one read: only the newest is acted on
  io_.run_for(std::chrono::milliseconds(200));
  std::vector<ont::StepReply> replies;
  for (const auto& s : link_.sent) {
    if (const auto* r = std::get_if<ont::StepReply>(&s.content)) replies.push_back(*r);
  }
  ASSERT_EQ(replies.size(), 2u);
  EXPECT_EQ(replies[0].k, 1);
  EXPECT_EQ(replies[1].status, ont::FollowerStatus::kBraking);
  EXPECT_EQ(replies[1].k, 1);
  run.interrupt(SIGTERM);
  EXPECT_EQ(run.exit_code(), kExitInterrupted);
  const auto& cancel = std::get<ont::Cancellation>(link_.sent.back().content);
  EXPECT_EQ(cancel.reason, ont::CancelReason::kShutdown);
  EXPECT_EQ(cancel.text, "SIGTERM received");
}

TEST_F(FollowerRunTest, AStepOutOfBoundsEndsTheRunWithExit4ACancelAndACompleteTrace) {
  const Scenario s = two_robots("realtime");
  const SimulationResult sim = simulate(s);
  FollowerRun run(io_.get_executor(), options_, link_);
  run.start();
  link_.events_.connected();
  link_.deliver(assignment_of(s));
  link_.deliver(step_of(sim, 0), "step-0");
  io_.run_for(std::chrono::milliseconds(5));
  io_.restart();
  ont::Step bad = step_of(sim, 1);
  bad.robots[0].twist.v = 1.7e308;
  link_.deliver(bad, "step-1");
  io_.run_for(std::chrono::milliseconds(5));
  EXPECT_TRUE(run.finished());
  EXPECT_EQ(run.exit_code(), kExitLeaderLost);
  const auto& cancel = std::get<ont::Cancellation>(link_.sent.back().content);
  EXPECT_EQ(cancel.reason, ont::CancelReason::kError);
  EXPECT_THAT(cancel.text, HasSubstr("step.robots[0].v = 1.7e+308: must be finite"));
  // The trace holds the one step acted on, a whole line after the header.
  std::ifstream trace(options_.out / "trace_f1.csv");
  std::vector<std::string> lines;
  for (std::string line; std::getline(trace, line);) lines.push_back(line);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0], trace_header());
  EXPECT_EQ(lines[1].rfind("0,0,", 0), 0u) << lines[1];
  EXPECT_EQ(run.step()->rows_recorded(), 1u);
}

TEST_F(FollowerRunTest, RealtimeALawThatOverflowsBrakesSaysSoAndLeaves) {
  const Scenario s = two_robots("realtime");
  const SimulationResult sim = simulate(s);
  ont::Assignment a = assignment_of(s);
  a.follower.limits = {};
  std::get<SbcLaw>(a.follower.law).gains.k_1 = 1e308;
  FollowerRun run(io_.get_executor(), options_, link_);
  run.start();
  link_.events_.connected();
  link_.deliver(a);
  link_.deliver(step_of(sim, 0), "step-0");
  io_.run_for(std::chrono::milliseconds(5));
  EXPECT_TRUE(run.finished());
  EXPECT_EQ(run.exit_code(), kExitLeaderLost);
  ASSERT_GE(link_.sent.size(), 3u);
  const auto& braking = std::get<ont::StepReply>(link_.sent[link_.sent.size() - 2].content);
  EXPECT_EQ(braking.status, ont::FollowerStatus::kBraking);
  EXPECT_EQ(braking.robot.twist, Twist{});
  const auto& cancel = std::get<ont::Cancellation>(link_.sent.back().content);
  EXPECT_THAT(cancel.text, HasSubstr("the sbc law's input."));
}

TEST(FollowerStep, RealtimeStepsSayWhatToDoWhileARobotItFollowsIsAway) {
  // PROTOCOL.md section 5, "Rejoining": the leader's :link, as in lockstep.
  const Scenario s = two_robots("realtime");
  const SimulationResult sim = simulate(s);
  FollowerStep step("f1", assignment_of(s));
  const ont::StepReply first = *step.realtime(step_of(sim, 0));
  ont::Step hold = step_of(sim, 1);
  hold.link = ont::StepLink{StaleAction::kHold, {0}};
  EXPECT_EQ(step.realtime(hold)->robot.twist, first.robot.twist);
  ont::Step brake = step_of(sim, 2);
  brake.link = ont::StepLink{StaleAction::kBrake, {0}};
  EXPECT_EQ(step.realtime(brake)->robot.twist, Twist{});
  EXPECT_EQ(step.rows().back().twist, Twist{});
  EXPECT_FALSE(step.realtime(step_of(sim, 3))->robot.twist == Twist{});  // fresh: the law again
}

TEST_F(FollowerRunTest, RealtimeConnectsAgainWhenItsLinkDropsAndJoinsAtItsPose) {
  const Scenario s = two_robots("realtime");
  const SimulationResult sim = simulate(s);
  FollowerRun run(io_.get_executor(), options_, link_);
  run.start();
  link_.events_.connected();
  link_.deliver(assignment_of(s));
  link_.deliver(step_of(sim, 0), "step-0");
  io_.run_for(std::chrono::milliseconds(5));
  io_.restart();
  link_.events_.ended("the leader vanished: end of file", false);
  EXPECT_FALSE(run.finished());
  // It brakes after stale_after (0.03 s) and connects again after 100 ms.
  io_.run_for(std::chrono::milliseconds(200));
  io_.restart();
  EXPECT_EQ(link_.reconnects, 1);
  // Unreachable: it waits twice as long and tries again.
  link_.events_.unreachable("cannot reach the leader: connection refused");
  io_.run_for(std::chrono::milliseconds(100));
  io_.restart();
  EXPECT_EQ(link_.reconnects, 1);
  io_.run_for(std::chrono::milliseconds(200));
  io_.restart();
  EXPECT_EQ(link_.reconnects, 2);
  EXPECT_FALSE(run.finished());
  link_.events_.connected();
  const auto& join = std::get<ont::Join>(link_.sent.back().content);
  EXPECT_EQ(join.robot, "f1");
  ASSERT_TRUE(join.pose.has_value());
  EXPECT_EQ(*join.pose, run.step()->pose());
  const Pose stopped = *join.pose;
  // The leader has not seen the old connection end yet: refused, it tries again.
  link_.deliver(ont::Refusal{ont::RefuseReason::kDuplicateRobot, "'f1' has joined already"});
  EXPECT_FALSE(run.finished());
  io_.run_for(std::chrono::milliseconds(500));
  io_.restart();
  EXPECT_EQ(link_.reconnects, 3);
  link_.events_.connected();
  ont::Assignment again = assignment_of(s);
  again.follower.initial_pose = stopped;
  link_.deliver(again);
  EXPECT_EQ(run.rejoins(), 1);
  link_.deliver(step_of(sim, 30), "step-30");
  io_.run_for(std::chrono::milliseconds(5));
  const auto& reply = std::get<ont::StepReply>(link_.sent.back().content);
  EXPECT_EQ(reply.k, 30);
  EXPECT_EQ(reply.robot.pose, stopped);  // at rest since it braked
  EXPECT_EQ(run.step()->next_k(), 31);
  EXPECT_FALSE(run.finished());
}

TEST_F(FollowerRunTest, ALinkThatDropsEndsALockstepRunAndARefusedFrameEndsARealtimeOne) {
  const Scenario lockstep = two_robots();
  {
    FakeLink link;
    FollowerRun run(io_.get_executor(), options_, link);
    run.start();
    link.events_.connected();
    link.deliver(assignment_of(lockstep));
    link.events_.ended("the leader vanished: end of file", false);
    EXPECT_TRUE(run.finished());
    EXPECT_EQ(run.exit_code(), kExitLeaderLost);
    EXPECT_EQ(link.reconnects, 0);
  }
  {
    FakeLink link;
    FollowerRun run(io_.get_executor(), options_, link);
    run.start();
    link.events_.connected();
    link.deliver(assignment_of(two_robots("realtime")));
    link.events_.ended("refused what came from the leader: not authenticated", true);
    EXPECT_TRUE(run.finished());
    EXPECT_EQ(run.exit_code(), kExitLeaderLost);
  }
}

TEST_F(FollowerRunTest, RealtimeGivesUpConnectingAgainAfterTheLeaderTimeout) {
  options_.leader_timeout = std::chrono::milliseconds(300);
  FollowerRun run(io_.get_executor(), options_, link_);
  run.start();
  link_.events_.connected();
  link_.deliver(assignment_of(two_robots("realtime")));
  link_.events_.ended("the leader vanished: end of file", false);
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (!run.finished() && std::chrono::steady_clock::now() < until) {
    io_.run_for(std::chrono::milliseconds(20));
    io_.restart();
  }
  EXPECT_TRUE(run.finished());
  EXPECT_EQ(run.exit_code(), kExitLeaderLost);
  EXPECT_GE(link_.reconnects, 1);
}

/// A run whose leadership moves: the agree's succession names "c" (at
/// tcp://127.0.0.1:5601) after f1; "boss" is the master.
ont::Assignment succession_agree(const Scenario& s) {
  ont::Assignment a = assignment_of(s);
  a.succession = ont::Succession{
      std::string(64, 'a'), 0.5, 10.0, {"c", "f1"}, {{"c", "tcp://127.0.0.1:5601"}}};
  return a;
}

/// A handover to "c" before step k, with f1's pose `at`.
ont::Handover handover_to_c(std::int64_t k, const Pose& at) {
  ont::Handover h;
  h.k = k;
  h.to = "c";
  h.endpoint = "tcp://127.0.0.1:5601";
  h.robots = {{"boss", Pose{}, Twist{}}, {"f1", at, Twist{}}};
  return h;
}

TEST_F(FollowerRunTest, AHandoverIsCheckedFieldByFieldBeforeItIsFollowed) {
  const Scenario s = two_robots();
  const SimulationResult sim = simulate(s);
  struct Case {
    std::function<void(ont::Handover&)> change;
    std::string named;
  };
  const std::vector<Case> cases = {
      {[](ont::Handover& h) { h.k = 7; }, "handover.k: got 7, expected 5 (the next step)"},
      {[](ont::Handover& h) { h.to = "x"; }, "handover.to: x is not in the line of succession"},
      {[](ont::Handover& h) { h.to = "boss"; }, "is not in the line of succession"},
      {[](ont::Handover& h) { h.to = "f1"; },
       "f1 is this robot, which was not started as a "
       "candidate"},
      {[](ont::Handover& h) { h.endpoint = "tcp://10.9.9.9:1"; },
       "handover.endpoint: tcp://10.9.9.9:1, but the agree gave c's as tcp://127.0.0.1:5601"},
      {[](ont::Handover& h) { h.robots[1].pose.x += 1e-9; }, "handover.robots[1]: f1 at"},
      {[](ont::Handover& h) { h.robots.pop_back(); }, "handover.robots: no state of f1"},
  };
  for (const auto& c : cases) {
    FakeLink link;
    FollowerRun run(io_.get_executor(), options_, link);
    run.start();
    link.events_.connected();
    link.deliver(succession_agree(s));
    for (std::int64_t k = 0; k < 5; ++k) link.deliver(step_of(sim, k), ont::step_reply_with(k));
    ont::Handover h = handover_to_c(5, run.step()->pose());
    c.change(h);
    link.deliver(h);
    EXPECT_TRUE(run.finished()) << c.named;
    EXPECT_EQ(run.exit_code(), kExitLeaderLost) << c.named;
    const auto& cancel = std::get<ont::Cancellation>(link.sent.back().content);
    EXPECT_THAT(cancel.text, HasSubstr(c.named));
    EXPECT_TRUE(link.redirected.empty());
  }
  // Without a succession in the agree there is no handover to follow.
  FakeLink link;
  FollowerRun run(io_.get_executor(), options_, link);
  run.start();
  link.events_.connected();
  link.deliver(assignment_of(s));
  link.deliver(handover_to_c(0, s.followers[0].initial_pose));
  EXPECT_EQ(run.exit_code(), kExitLeaderLost);
  EXPECT_THAT(std::get<ont::Cancellation>(link.sent.back().content).text,
              HasSubstr("this run has no leadership"));
}

TEST_F(FollowerRunTest, AHandoverTakesItToTheNewMasterAtItsPoseUnderTheNewLaw) {
  const Scenario s = two_robots();
  const SimulationResult sim = simulate(s);
  FollowerRun run(io_.get_executor(), options_, link_);
  run.start();
  link_.events_.connected();
  link_.deliver(succession_agree(s));
  for (std::int64_t k = 0; k < 5; ++k) link_.deliver(step_of(sim, k), ont::step_reply_with(k));
  const Pose at = run.step()->pose();
  link_.deliver(handover_to_c(5, at));
  link_.deliver(ont::Cancellation{ont::CancelReason::kHandover, "c leads from step 5"});
  EXPECT_FALSE(run.finished());
  io_.poll();
  EXPECT_EQ(link_.redirected, "tcp://127.0.0.1:5601");
  EXPECT_EQ(link_.reconnects, 1);
  link_.events_.connected();
  const auto& join = std::get<ont::Join>(link_.sent.back().content);
  ASSERT_TRUE(join.pose.has_value());
  EXPECT_EQ(*join.pose, at);  // its pose at t_5, bit for bit
  // A step before the new agree is not acted on; an agree from another
  // robot, or from another pose, is not taken.
  {
    FakeLink other;
    FollowerRun second(io_.get_executor(), options_, other);
    second.start();
    other.events_.connected();
    other.deliver(succession_agree(s));
    for (std::int64_t k = 0; k < 5; ++k) other.deliver(step_of(sim, k), ont::step_reply_with(k));
    other.deliver(handover_to_c(5, second.step()->pose()));
    other.deliver(ont::Cancellation{ont::CancelReason::kHandover, ""});
    io_.poll();
    other.events_.connected();
    ont::Assignment moved = succession_agree(s);
    moved.follower.initial_pose = Pose{1, 2, 3};
    other.deliver(moved, "", "c");
    EXPECT_EQ(second.exit_code(), kExitLeaderLost);
    EXPECT_THAT(std::get<ont::Cancellation>(other.sent.back().content).text,
                HasSubstr("agree.initial-pose: got (1, 2, 3)"));
  }
  // The new master's agree: a new target, from its pose; the steps go on from 5.
  ont::Assignment next = succession_agree(s);
  next.follower.initial_pose = at;
  std::get<SbcLaw>(next.follower.law).target.l_d = 3.0;
  link_.deliver(next, "", "c");
  EXPECT_FALSE(run.finished());
  EXPECT_EQ(link_.leader, "c");
  EXPECT_EQ(run.handovers(), 1);
  EXPECT_EQ(run.step()->next_k(), 5);
  link_.deliver(step_of(sim, 5), ont::step_reply_with(5), "c");
  const auto& reply = std::get<ont::StepReply>(link_.sent.back().content);
  EXPECT_EQ(reply.k, 5);
  EXPECT_EQ(reply.robot.pose, at);
  // Its law is the new agree's: l_d = 3 gives another input than the old one.
  EXPECT_NE(reply.robot.twist, sim.robots[1].rows[5].twist);
}

}  // namespace
}  // namespace piconet::follower
