// FollowerStep under a link model (acl/PROTOCOL.md section 11): each action
// of a step's `:link` does what the protocol says, to the bit.
#include <gtest/gtest.h>

#include <string>

#include "common/link/lockstep_links.hpp"
#include "common/scenario_json.hpp"
#include "common/unicycle.hpp"
#include "follower/follower_step.hpp"
#include "follower_test_support.hpp"

namespace piconet::follower {
namespace {

namespace ont = acl::ontology;

Scenario pair(const std::string& clock = "lockstep") {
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

const ont::RobotReport kLeader{"leader", {0.1, 0.02, 0.05}, {1.0, 0.2}};

ont::Step linked(std::int64_t k, StaleAction action, std::int64_t held) {
  ont::Step s;
  s.k = k;
  s.t = static_cast<double>(k) * 0.01;
  if (action != StaleAction::kWaiting) s.robots = {kLeader};
  s.link = ont::StepLink{action, {}};
  if (action != StaleAction::kWaiting) s.link->held = {held};
  return s;
}

TEST(FollowerStepLink, EachActionDoesWhatTheProtocolSays) {
  const Scenario s = pair();
  FollowerStep step("f1", assignment_of(s));
  FollowerModel model(s.followers[0], s.dt);  // the reference, stepped by hand

  // 0: waiting: (0, 0), no law.
  ont::StepReply r = step.lockstep(linked(0, StaleAction::kWaiting, 0));
  EXPECT_EQ(r.robot.pose, s.followers[0].initial_pose);
  EXPECT_EQ(r.robot.twist, Twist{});
  EXPECT_FALSE(r.commanded);
  Pose pose = integrate(s.followers[0].initial_pose, Twist{}, s.dt);

  // 1: fresh on the leader's state of step 0.
  r = step.lockstep(linked(1, StaleAction::kFresh, 0));
  model.restart(1, pose);
  const formation::RobotState leader{kLeader.pose, kLeader.twist};
  const Twist fresh = model.compute(1, std::vector{leader});
  EXPECT_EQ(r.robot.pose, pose);
  EXPECT_EQ(r.robot.twist, fresh);
  model.advance();
  pose = model.pose();

  // 2: hold: the input of step 1.
  r = step.lockstep(linked(2, StaleAction::kHold, 0));
  EXPECT_EQ(r.robot.pose, pose);
  EXPECT_EQ(r.robot.twist, fresh);
  EXPECT_FALSE(r.commanded);
  pose = integrate(pose, fresh, s.dt);

  // 3: extrapolate: the leader's state of step 0 moved over 3 dt.
  r = step.lockstep(linked(3, StaleAction::kExtrapolate, 0));
  model.restart(3, pose);
  const Twist moved =
      model.compute(3, std::vector{link::extrapolated(leader, 3 * 0.01 - 0 * s.dt)});
  EXPECT_EQ(r.robot.pose, pose);
  EXPECT_EQ(r.robot.twist, moved);
  EXPECT_NE(link::extrapolated(leader, 0.03).pose, leader.pose);
  model.advance();
  pose = model.pose();

  // 4: brake: (0, 0).
  r = step.lockstep(linked(4, StaleAction::kBrake, 0));
  EXPECT_EQ(r.robot.pose, pose);
  EXPECT_EQ(r.robot.twist, Twist{});
  EXPECT_EQ(step.rows().size(), 5u);
  EXPECT_EQ(step.rows()[4].twist, Twist{});
  ASSERT_TRUE(step.rows()[4].commanded);  // limits: v_cmd, omega_cmd = the input
  EXPECT_FALSE(step.rows()[4].ref);
}

TEST(FollowerStepLink, BadLinksAreNotActedOn) {
  const Scenario s = pair();
  FollowerStep step("f1", assignment_of(s));
  ont::Step bad = linked(0, StaleAction::kFresh, 0);
  bad.link->held = {1};
  try {
    step.lockstep(bad);
    ADD_FAILURE();
  } catch (const StepError& e) {
    EXPECT_NE(std::string(e.what()).find("step.link.held[0] = 1: must be within 0..0"),
              std::string::npos)
        << e.what();
  }
  // Realtime takes :link (a robot it follows is away, PROTOCOL.md section 5)
  // under the same checks.
  FollowerStep realtime("f1", assignment_of(pair("realtime")));
  bad = linked(0, StaleAction::kHold, 0);
  bad.link->held = {1};
  try {
    realtime.realtime(bad);
    ADD_FAILURE();
  } catch (const StepError& e) {
    EXPECT_NE(std::string(e.what()).find("step.link.held[0] = 1: must be within 0..0"),
              std::string::npos)
        << e.what();
  }
  EXPECT_TRUE(realtime.realtime(linked(0, StaleAction::kFresh, 0)).has_value());
}

}  // namespace
}  // namespace piconet::follower
