// FollowerStep of a follower that senses (acl/PROTOCOL.md section 14): the
// agree's :sensing over the wire, the step's :seen checked where it arrives,
// and the follower's inputs those of simulate()'s observer.
#include <gtest/gtest.h>

#include <string>

#include "acl/ontology.hpp"
#include "common/estimation/sensing_step.hpp"
#include "common/scenario_json.hpp"
#include "common/unicycle.hpp"
#include "follower/follower_step.hpp"
#include "follower_test_support.hpp"

namespace piconet::follower {
namespace {

namespace ont = acl::ontology;

Scenario pair(const nlohmann::json& sensing, const std::string& clock = "lockstep") {
  auto j = nlohmann::json::parse(R"({
    "name": "pair", "duration": 0.5, "dt": 0.01,
    "leader": {"initial_pose": {"x": 0, "y": 0, "theta": 0}, "trajectory": {"type": "eight"},
               "controller": {"type": "dynamic_feedback"}},
    "followers": [
      {"name": "f1", "initial_pose": {"x": -2.5, "y": 2.5, "theta": 0.2},
       "controller": {"type": "sbc", "leader": "leader",
                      "target": {"l_d": 2.5, "phi_d": "2*pi/3", "d": 1}}}]})");
  j["followers"][0]["sensing"] = sensing;
  j["clock"] = {{"mode", clock}};
  return scenario_from_json(j);
}

using test::assignment_of;

/// The assignment after a round trip through the agree's text.
ont::Assignment over_the_wire(const ont::Assignment& a) {
  std::string text;
  ont::encode_content(ont::Content{a}, text);
  return std::get<ont::Assignment>(ont::decode_content(text));
}

TEST(FollowerStepSensing, TheAgreeCarriesTheSensingSpec) {
  const Scenario s = pair({{"mode", "fused"},
                           {"rate_hz", 20},
                           {"heading_sigma", 0.05},
                           {"seed", 123456789},
                           {"accel_sigma", 0.3}});
  const ont::Assignment back = over_the_wire(assignment_of(s));
  ASSERT_TRUE(back.follower.sensing);
  EXPECT_EQ(*back.follower.sensing, *s.followers[0].sensing);
  const Scenario plain = pair({{"mode", "communicated"}});
  EXPECT_EQ(*over_the_wire(assignment_of(plain)).follower.sensing, *plain.followers[0].sensing);
}

TEST(FollowerStepSensing, BadSensingInTheAgreeIsRefused) {
  ont::Assignment a = assignment_of(pair({{"mode", "observed"}}));
  a.follower.sensing->range_sigma = -1;
  try {
    FollowerStep step("f1", a);
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_STREQ(e.what(), "agree.sensing.range_sigma = -1: must be > 0");
  }
  a = assignment_of(pair({{"mode", "observed"}}));
  a.follower.sensing->rate_hz = 30;
  EXPECT_THROW(FollowerStep("f1", a), ScenarioError);
  a = assignment_of(pair({{"mode", "observed"}}));
  a.clock.mode = ClockSpec::Mode::kRealtime;
  EXPECT_THROW(FollowerStep("f1", a), std::invalid_argument);
}

ont::Step step_of(std::int64_t k, const formation::RobotState& leader) {
  ont::Step s;
  s.k = k;
  s.t = static_cast<double>(k) * 0.01;
  s.robots = {ont::RobotReport{"leader", leader.pose, leader.twist}};
  return s;
}

// Without a link model the sensor sees :robots; the inputs are those of
// simulate()'s observer and model (compute_sensing) to the bit.
TEST(FollowerStepSensing, ObservedInputsAreSimulatesToTheBit) {
  const Scenario s = pair({{"mode", "observed"}, {"seed", 4}});
  FollowerStep step("f1", assignment_of(s));
  FollowerModel model(s.followers[0], s.dt);
  auto observers = estimation::make_observers(s);
  formation::RobotState leader{{0.1, 0.02, 0.05}, {0.3, 0.1}};
  for (long k = 0; k < 20; ++k) {
    const ont::StepReply r = step.lockstep(step_of(k, leader));
    ASSERT_TRUE(
        estimation::compute_sensing(k, model, *observers[0], std::vector{leader}, std::nullopt));
    EXPECT_EQ(r.robot.pose, model.pose()) << k;
    EXPECT_EQ(r.robot.twist, model.twist()) << k;
    model.advance();
    leader.pose = integrate(leader.pose, leader.twist, s.dt);
  }
}

TEST(FollowerStepSensing, SeenIsCheckedWhereItArrives) {
  const formation::RobotState leader{{0.1, 0.02, 0.05}, {0.3, 0.1}};
  {
    // :seen to a follower that does not sense.
    FollowerStep step("f1", assignment_of(pair({{"mode", "communicated"}})));
    ont::Step s = step_of(0, leader);
    s.link = ont::StepLink{StaleAction::kFresh, {0}};
    s.seen = {leader.pose};
    EXPECT_THROW(step.lockstep(s), StepError);
  }
  {
    // Under a link model a sensing follower needs one :seen per followed robot.
    FollowerStep step("f1", assignment_of(pair({{"mode", "fused"}})));
    ont::Step s = step_of(0, leader);
    s.link = ont::StepLink{StaleAction::kFresh, {0}};
    try {
      step.lockstep(s);
      FAIL();
    } catch (const StepError& e) {
      EXPECT_NE(std::string(e.what()).find("step.seen has 0 poses"), std::string::npos) << e.what();
    }
    s.seen = {leader.pose, leader.pose};
    EXPECT_THROW(step.lockstep(s), StepError);
    s.seen = {Pose{1e300, 0, 0}};
    try {
      step.lockstep(s);
      FAIL();
    } catch (const StepError& e) {
      EXPECT_NE(std::string(e.what()).find("step.seen[0].x"), std::string::npos) << e.what();
    }
    s.seen = {leader.pose};
    EXPECT_NO_THROW(step.lockstep(s));
  }
  {
    // :seen without :link.
    FollowerStep step("f1", assignment_of(pair({{"mode", "observed"}})));
    ont::Step s = step_of(0, leader);
    s.seen = {leader.pose};
    EXPECT_THROW(step.lockstep(s), StepError);
  }
}

TEST(FollowerStepSensing, SeenCrossesTheWire) {
  ont::Step s = step_of(3, formation::RobotState{{0.1, 0.02, 0.05}, {0.3, 0.1}});
  s.link = ont::StepLink{StaleAction::kWaiting, {}};
  s.robots.clear();
  s.seen = {Pose{1.5, -2.25, 0.125}, Pose{0.1, 0.2, -3.0}};
  std::string text;
  ont::encode_content(ont::Content{s}, text);
  EXPECT_NE(text.find(":seen ((pose :x 1.5 :y -2.25 :theta 0.125) (pose"), std::string::npos)
      << text;
  EXPECT_EQ(std::get<ont::Step>(ont::decode_content(text)), s);
}

}  // namespace
}  // namespace piconet::follower
