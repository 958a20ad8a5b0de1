// The lockstep sequence under link models (common/link/lockstep_links.hpp):
// what a follower holds is a function of the scenario alone, so the leader
// process can run it with placeholder states and get simulate()'s columns.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include <nlohmann/json.hpp>

#include "common/link/lockstep_links.hpp"
#include "common/scenario_json.hpp"
#include "common/simulate.hpp"
#include "common/unicycle.hpp"

namespace piconet {
namespace {

/// f1 follows the leader, f2 follows f1, f3 (SSC) follows the leader and f2.
nlohmann::json three_levels(const nlohmann::json& link) {
  nlohmann::json j = nlohmann::json::parse(R"({
    "name": "links_three_levels", "duration": 1.5, "dt": 0.01,
    "leader": {"initial_pose": {"x": 0, "y": 0, "theta": 0}, "trajectory": {"type": "eight"},
               "controller": {"type": "dynamic_feedback"}},
    "stale_after": 0.03,
    "followers": [
      {"name": "f1", "initial_pose": {"x": -2.5, "y": 2.5, "theta": 0},
       "controller": {"type": "sbc", "leader": "leader",
                      "target": {"l_d": 2.5, "phi_d": "2*pi/3", "d": 1}}},
      {"name": "f2", "initial_pose": {"x": -2.5, "y": -2.5, "theta": 0.3},
       "controller": {"type": "sbc", "leader": "f1",
                      "target": {"l_d": 2.5, "phi_d": "-2*pi/3", "d": 1}},
       "stale_policy": "extrapolate"},
      {"name": "f3", "initial_pose": {"x": -5, "y": 0.5, "theta": 0},
       "controller": {"type": "ssc", "leader_1": "leader", "leader_2": "f2",
                      "target": {"l_1d": 5, "l_2d": 2.5, "d": 1, "phi_1d": "-3*pi/4"}},
       "stale_policy": "hold"}
    ]})");
  j["link"] = link;
  return j;
}

const nlohmann::json kFaults = {
    {"model", "faults"}, {"seed", 5},
    {"loss_down", 0.2},  {"loss_up", 0.2},
    {"delay", 0.004},    {"jitter", 0.015},
    {"bandwidth", 2e5},  {"disconnects", {{{"from", 0.5}, {"to", 0.8}}}}};
const nlohmann::json kBluetooth = {
    {"model", "bluetooth-br"}, {"seed", 2}, {"packet_error_rate", 0.1}};

TEST(LockstepLinks, PlaceholderStatesGiveSimulatesDataAgeAndActions) {
  for (const auto& link : {kFaults, kBluetooth}) {
    SCOPED_TRACE(link.dump());
    const Scenario scenario = scenario_from_json(three_levels(link));
    const SimulationResult sim = simulate(scenario);
    link::LockstepLinks links(scenario);
    long stale = 0;
    for (long k = 0; k <= scenario.steps(); ++k) {
      links.step(k, {}, [&](std::size_t i, const link::LinkUse& use) {
        const TraceRow& row = sim.robots[1 + i].rows[static_cast<std::size_t>(k)];
        EXPECT_EQ(row.data_age, use.age) << k << " " << i;
        EXPECT_EQ(row.stale_action, stale_action_name(use.action)) << k << " " << i;
        stale += use.action != StaleAction::kFresh && use.action != StaleAction::kWaiting;
        return formation::RobotState{};
      });
    }
    EXPECT_GT(stale, 0);
    EXPECT_EQ(links.summary(), sim.summary.extra["links"]);
  }
}

TEST(LockstepLinks, HeldStepsNeverGoBackAndAgesAreTheirs) {
  const Scenario scenario = scenario_from_json(three_levels(kFaults));
  link::LockstepLinks links(scenario);
  std::vector<std::vector<long>> last(3);
  for (long k = 0; k <= scenario.steps(); ++k) {
    links.step(k, {}, [&](std::size_t i, const link::LinkUse& use) {
      if (!last[i].empty()) {
        for (std::size_t n = 0; n < use.held.size(); ++n) EXPECT_GE(use.held[n], last[i][n]);
      }
      last[i] = use.held;
      if (use.action == StaleAction::kWaiting) {
        EXPECT_FALSE(use.age);
      } else {
        double age = 0.0;
        for (const long h : use.held) {
          EXPECT_LE(h, k);
          age = std::max(age, scenario.time(k) - scenario.time(h));
        }
        EXPECT_EQ(use.age, age);
      }
      return formation::RobotState{};
    });
  }
}

TEST(LockstepLinks, ExtrapolatedMovesAlongTheHeldTwist) {
  const formation::RobotState s{{1.0, 2.0, 0.3}, {0.5, 0.2}};
  const formation::RobotState e = link::extrapolated(s, 0.04);
  EXPECT_EQ(e.pose, integrate(s.pose, s.twist, 0.04));
  EXPECT_EQ(e.twist, s.twist);
  EXPECT_NEAR(e.pose.theta, 0.3 + 0.2 * 0.04, 1e-15);
}

TEST(LockstepLinks, HasLinkModelLooksAtEveryFollowersOwnLink) {
  nlohmann::json j = three_levels({{"model", "ideal"}});
  EXPECT_FALSE(link::has_link_model(scenario_from_json(j)));
  j["followers"][1]["link"] = kFaults;
  EXPECT_TRUE(link::has_link_model(scenario_from_json(j)));
  j = three_levels(kFaults);
  for (auto& f : j["followers"]) f["link"] = {{"model", "ideal"}};
  EXPECT_FALSE(link::has_link_model(scenario_from_json(j)));
}

}  // namespace
}  // namespace piconet
