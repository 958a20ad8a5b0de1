#include "common/simulate.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "common/formation/relative.hpp"
#include "common/formation/ssc.hpp"
#include "common/input_limits.hpp"
#include "common/scenario_json.hpp"

namespace piconet {
namespace {

using nlohmann::json;

/// Leader on Eq. (44) with dynamic feedback, f1 SBC (Eq. 47), f2 SSC on the
/// leader and f1 (Eq. 49), as the paper's Fig. 12, shortened.
json formation(double duration) {
  json j = json::parse(R"({
    "name": "short_formation", "dt": 0.005,
    "leader": {"initial_pose": {"x": 0, "y": 0, "theta": 0}, "trajectory": {"type": "eight"},
               "controller": {"type": "dynamic_feedback"}},
    "followers": [
      {"name": "f1", "initial_pose": {"x": 0, "y": 2.5, "theta": 0},
       "controller": {"type": "sbc", "leader": "leader", "target": {"l_d": 2, "phi_d": "pi/3", "d": 1}}},
      {"name": "f2", "initial_pose": {"x": -3.5, "y": 0.5, "theta": 0},
       "controller": {"type": "ssc", "leader_1": "leader", "leader_2": "f1",
                      "target": {"l_1d": 2, "l_2d": 2, "d": 1, "phi_1d": "4*pi/3"}}}
    ]})");
  j["duration"] = duration;
  return j;
}

TEST(Simulate, IsDeterministicBitForBit) {
  const Scenario s = scenario_from_json(formation(5.0));
  const SimulationResult a = simulate(s);
  const SimulationResult b = simulate(s);
  ASSERT_EQ(a.robots.size(), 3u);
  for (std::size_t i = 0; i < a.robots.size(); ++i) {
    EXPECT_EQ(a.robots[i].rows, b.robots[i].rows) << a.robots[i].name;  // operator== on doubles
  }
}

TEST(Simulate, SummaryKeptWhileRecordingIsThatOfTheRows) {
  // The Recorder keeps the statistics as it records; they are those of a
  // pass over the finished rows, bit for bit (input limits included).
  json j = formation(8.0);
  j["followers"][1]["limits"] = {{"v_max", 0.8}, {"omega_max", 0.6}};
  const Scenario s = scenario_from_json(j);
  const SimulationResult r = simulate(s);
  ASSERT_EQ(r.summary.robots.size(), r.robots.size());
  for (std::size_t i = 0; i < r.robots.size(); ++i) {
    const InputLimits limits = i == 0 ? s.leader.limits : s.followers[i - 1].limits;
    const RobotSummary again =
        summarize_robot(r.robots[i].name, r.robots[i].controller, r.robots[i].rows, limits);
    const RobotSummary& kept = r.summary.robots[i];
    RunSummary one;
    RunSummary other;
    one.robots = {kept};
    other.robots = {again};
    EXPECT_EQ(summary_to_json(one).dump(), summary_to_json(other).dump()) << r.robots[i].name;
    EXPECT_EQ(kept.position_error.mean, again.position_error.mean);
    EXPECT_EQ(kept.position_error.var, again.position_error.var);
    EXPECT_EQ(kept.position_error.count, r.robots[i].rows.size());
  }
  ASSERT_TRUE(r.summary.robots[2].steps_at_limit.has_value());
  EXPECT_GT(*r.summary.robots[2].steps_at_limit, 0);
}

TEST(Simulate, RecordsEveryStepAtTk) {
  const Scenario s = scenario_from_json(formation(1.0));
  const SimulationResult r = simulate(s);
  EXPECT_EQ(r.summary.steps, 200);
  for (const auto& robot : r.robots) {
    ASSERT_EQ(robot.rows.size(), 201u);
    for (std::size_t k = 0; k < robot.rows.size(); ++k) {
      EXPECT_EQ(robot.rows[k].k, static_cast<long>(k));
      EXPECT_EQ(robot.rows[k].t, static_cast<double>(k) * s.dt);
    }
  }
  EXPECT_EQ(r.robots[0].name, "leader");
  EXPECT_EQ(r.robots[0].controller, "dynamic_feedback");
  EXPECT_EQ(r.robots[2].controller, "ssc");
  EXPECT_EQ(r.summary.robots.size(), 3u);
  EXPECT_FALSE(r.summary.robots[0].formation_error.has_value());
  EXPECT_TRUE(r.summary.robots[2].formation_error.has_value());
}

TEST(Simulate, EvaluatesInTopologicalOrderWithSameStepInputs) {
  // Listing the SSC follower before the robot it follows changes nothing:
  // robots are evaluated in the formation graph's order.
  const json j = formation(2.0);
  json reversed = j;
  std::swap(reversed["followers"][0], reversed["followers"][1]);
  const SimulationResult a = simulate(scenario_from_json(j));
  const SimulationResult b = simulate(scenario_from_json(reversed));
  EXPECT_EQ(a.robots[1].rows, b.robots[2].rows);  // f1
  EXPECT_EQ(a.robots[2].rows, b.robots[1].rows);  // f2

  // f2's input at step k uses f1's input of the same step k.
  const Scenario s = scenario_from_json(j);
  const auto& law = std::get<SscLaw>(s.followers[1].law);
  for (const long k : {0L, 1L, 100L, 399L}) {
    const auto& l = a.robots[0].rows[k];
    const auto& f1 = a.robots[1].rows[k];
    const auto& f2 = a.robots[2].rows[k];
    const Twist expected =
        formation::ssc({l.pose, l.twist}, {f1.pose, f1.twist}, f2.pose, law.target, law.gains);
    EXPECT_EQ(f2.twist, expected) << "k = " << k;
  }
}

TEST(Simulate, ShortFormationRunHoldsTheFormation) {
  const SimulationResult r = simulate(scenario_from_json(formation(25.0)));
  EXPECT_LT(r.summary.robots[0].position_error.final, 1e-3);
  EXPECT_LT(r.summary.robots[1].formation_error->final, 1e-3);
  EXPECT_LT(r.summary.robots[2].formation_error->final, 1e-3);
  // And the error did decay from its start (castor 0.77 m off for f1).
  EXPECT_GT(r.summary.robots[1].formation_error->max, 0.5);
}

TEST(Simulate, ReportsCollisionsWithWhoWhenAndHowDeep) {
  json j = formation(0.5);
  j["followers"] = json::array({j["followers"][0]});
  j["followers"][0]["initial_pose"] = {{"x", -0.5}, {"y", 0}, {"theta", 0}};  // castor at 0.5 m
  const SimulationResult r = simulate(scenario_from_json(j));
  ASSERT_FALSE(r.summary.collisions.empty());
  const CollisionRecord& c = r.summary.collisions.front();
  EXPECT_EQ(c.robot_a, "leader");
  EXPECT_EQ(c.robot_b, "f1");
  EXPECT_NEAR(c.from, 0.0, 0.0);
  EXPECT_NEAR(c.limit, 2.0, 0.0);
  // The deepest step is the first one: l = 0.5 m, by 1.5 m.
  EXPECT_NEAR(c.l, 0.5, 1e-12);
  EXPECT_NEAR(c.by, 1.5, 1e-12);
  // Every violating step is counted and matches the recorded separations.
  long below = 0;
  for (const auto& row : r.robots[1].rows) {
    if (*row.sep_1 < 2.0 - kCollisionTolerance) ++below;
  }
  long counted = 0;
  for (const auto& e : r.summary.collisions) counted += e.steps;
  EXPECT_EQ(counted, below);
}

TEST(Simulate, PostureLeaderAlone) {
  const json j = json::parse(R"({
    "duration": 1, "dt": 0.01,
    "leader": {"initial_pose": {"x": -10, "y": -10}, "goal": {"x": 0, "y": 0},
               "controller": {"type": "polar"}}})");
  const SimulationResult r = simulate(scenario_from_json(j));
  ASSERT_EQ(r.robots.size(), 1u);
  EXPECT_NEAR(r.summary.robots[0].position_error.max, std::hypot(10.0, 10.0), 1e-12);
  EXPECT_LT(r.summary.robots[0].position_error.final, r.summary.robots[0].position_error.max);
}

// Input limits: every robot's applied input stays within its own limits, and
// the polar law still brings the robot home (scaling both inputs by one
// positive factor scales its Lyapunov derivative by that factor).
TEST(Simulate, InputLimitsHoldForEveryRobotAndStep) {
  json j = json::parse(R"({
    "duration": 60, "dt": 0.01,
    "leader": {"initial_pose": {"x": -10, "y": -10}, "goal": {"x": 0, "y": 0},
               "controller": {"type": "polar"}, "limits": {"v_max": 1.0, "omega_max": 1.5}},
    "followers": [
      {"name": "f1", "initial_pose": {"x": -12, "y": -9, "theta": 0},
       "controller": {"type": "sbc", "leader": "leader", "target": {"l_d": 2, "phi_d": "pi/2", "d": 0.5}},
       "limits": {"v_max": 1.2}}]})");
  const SimulationResult r = simulate(scenario_from_json(j));
  ASSERT_EQ(r.robots.size(), 2u);
  const double v_max[] = {1.0, 1.2};
  for (std::size_t i = 0; i < 2; ++i) {
    int at_limit = 0;
    for (const TraceRow& row : r.robots[i].rows) {
      EXPECT_LE(std::abs(row.twist.v), v_max[i]) << r.robots[i].name << " k " << row.k;
      EXPECT_LE(std::abs(row.twist.omega), i == 0 ? 1.5 : INFINITY) << "k " << row.k;
      if (std::abs(row.twist.v) == v_max[i]) ++at_limit;
    }
    EXPECT_GT(at_limit, 100) << r.robots[i].name;  // the limits did act
  }
  EXPECT_LT(r.summary.robots[0].position_error.final, 0.05);
  // Each row of a limited robot holds the law's command; what was applied is
  // that command saturated, and summary.json counts the steps whose command
  // was beyond a limit.
  const InputLimits limits[] = {{1.0, 1.5}, {1.2, std::nullopt}};
  for (std::size_t i = 0; i < 2; ++i) {
    long at = 0;
    for (const TraceRow& row : r.robots[i].rows) {
      ASSERT_TRUE(row.commanded.has_value()) << r.robots[i].name << " k " << row.k;
      EXPECT_EQ(saturate(*row.commanded, limits[i]), row.twist) << "k " << row.k;
      at += std::abs(row.commanded->v) > *limits[i].v_max ||
            (limits[i].omega_max && std::abs(row.commanded->omega) > *limits[i].omega_max);
    }
    ASSERT_TRUE(r.summary.robots[i].steps_at_limit.has_value());
    EXPECT_EQ(*r.summary.robots[i].steps_at_limit, at);
    EXPECT_EQ(summary_to_json(r.summary)["robots"][r.robots[i].name]["steps_at_limit"], at);
  }
  // Without limits the same run commands far more.
  j["leader"].erase("limits");
  j["followers"][0].erase("limits");
  const SimulationResult free = simulate(scenario_from_json(j));
  EXPECT_FALSE(free.summary.robots[0].steps_at_limit.has_value());
  for (const auto& robot : free.robots) {
    for (const TraceRow& row : robot.rows) ASSERT_FALSE(row.commanded.has_value());
  }
  EXPECT_FALSE(summary_to_json(free.summary)["robots"]["leader"].contains("steps_at_limit"));
  double v_free = 0.0;
  for (const TraceRow& row : free.robots[0].rows) v_free = std::max(v_free, std::abs(row.twist.v));
  EXPECT_GT(v_free, 5.0);
}

}  // namespace
}  // namespace piconet
