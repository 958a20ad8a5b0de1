// Followers that sense (common/estimation/, "sensing" of scenarios/README.md):
// the scenario fields and their errors, and simulate() with observers.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "common/scenario_json.hpp"
#include "common/simulate.hpp"
#include "scenario_test_support.hpp"

namespace piconet {
namespace {

using nlohmann::json;

TEST(SensingScenario, ReadsEveryFieldWithDefaults) {
  json j = test::scenario_file_json("paper/fig12_ssc_eq44.json");
  j["followers"][0]["sensing"] = {{"mode", "observed"}};
  j["followers"][1]["sensing"] = {
      {"mode", "fused"},      {"rate_hz", 20}, {"range_sigma", 0.05}, {"bearing_sigma", 0.02},
      {"heading_sigma", 0.1}, {"seed", 42},    {"accel_sigma", 0.3},  {"angular_accel_sigma", 0.4}};
  const Scenario s = scenario_from_json(j);
  const auto& a = *s.followers[0].sensing;
  EXPECT_EQ(a.mode, estimation::SensingMode::kObserved);
  EXPECT_FALSE(a.rate_hz);
  EXPECT_FALSE(a.heading_sigma);
  estimation::SensingSpec defaults;
  defaults.mode = estimation::SensingMode::kObserved;
  EXPECT_EQ(a, defaults);
  const auto& b = *s.followers[1].sensing;
  EXPECT_EQ(b.mode, estimation::SensingMode::kFused);
  EXPECT_EQ(b.period(s.dt), 10);
  EXPECT_EQ(b.seed, 42u);
  EXPECT_NEAR(*b.heading_sigma, 0.1, 0.0);
  EXPECT_NEAR(b.angular_accel_sigma, 0.4, 0.0);
  EXPECT_TRUE(senses(s.followers[1]));
  j["followers"][1]["sensing"] = {{"mode", "communicated"}};
  EXPECT_FALSE(senses(scenario_from_json(j).followers[1]));
}

TEST(SensingScenario, ErrorsNameTheField) {
  json j = test::scenario_file_json("paper/fig09_sbc_eq44.json");
  j["followers"][0]["sensing"] = {{"mode", "guessed"}};
  EXPECT_NE(test::scenario_error(j).find("followers[0].sensing.mode"), std::string::npos)
      << test::scenario_error(j);
  j["followers"][0]["sensing"] = {{"mode", "observed"}, {"range_sigma", 0}};
  EXPECT_EQ(test::scenario_error(j), "followers[0].sensing.range_sigma = 0: must be > 0");
  j["followers"][0]["sensing"] = {{"mode", "observed"}, {"bearing_sigma", -1}};
  EXPECT_EQ(test::scenario_error(j), "followers[0].sensing.bearing_sigma = -1: must be > 0");
  j["followers"][0]["sensing"] = {{"mode", "observed"}, {"rate_hz", 30}};
  EXPECT_EQ(test::scenario_error(j),
            "followers[0].sensing.rate_hz = 30: 1 / (rate_hz dt) must be a whole number of steps "
            ">= 1 (dt = 0.005 s)");
  j["followers"][0]["sensing"] = {{"mode", "observed"}, {"seed", -3}};
  EXPECT_NE(test::scenario_error(j).find("followers[0].sensing.seed"), std::string::npos)
      << test::scenario_error(j);
  j["followers"][0]["sensing"] = {{"mode", "observed"}, {"noise", 1}};
  EXPECT_NE(test::scenario_error(j).find("followers[0].sensing.noise"), std::string::npos)
      << test::scenario_error(j);
  j["followers"][0]["sensing"] = {{"mode", "observed"}};
  j["clock"] = {{"mode", "realtime"}};
  EXPECT_NE(test::scenario_error(j).find("followers[0].sensing.mode"), std::string::npos)
      << test::scenario_error(j);
}

SimulationResult run(json j, double duration) {
  j["duration"] = duration;
  return simulate(scenario_from_json(j));
}

TEST(SimulateSensing, CommunicatedIsTodayBitForBit) {
  json j = test::scenario_file_json("integration/deep_links.json");
  const SimulationResult today = run(j, 2.0);
  for (auto& f : j["followers"]) f["sensing"] = {{"mode", "communicated"}};
  const SimulationResult same = run(j, 2.0);
  for (std::size_t r = 0; r < today.robots.size(); ++r) {
    EXPECT_EQ(today.robots[r].rows, same.robots[r].rows) << r;
  }
}

TEST(SimulateSensing, ReproducibleFromTheSeedAndChangedByIt) {
  json j = test::scenario_file_json("paper/fig12_ssc_eq44.json");
  j["followers"][0]["sensing"] = {{"mode", "observed"}, {"seed", 3}};
  j["followers"][1]["sensing"] = {{"mode", "observed"}, {"seed", 3}};
  const SimulationResult a = run(j, 5.0), b = run(j, 5.0);
  for (std::size_t r = 0; r < a.robots.size(); ++r) EXPECT_EQ(a.robots[r].rows, b.robots[r].rows);
  j["followers"][0]["sensing"]["seed"] = 4;
  const SimulationResult c = run(j, 5.0);
  EXPECT_NE(a.robots[1].rows.back().pose, c.robots[1].rows.back().pose);
}

// The paper's formations (Fig. 9: SBC; Fig. 12: SBC and SSC) followed by
// observation alone keep the formation: after 60 s of the figure eight every
// follower's formation error (measured against the true poses) is below 5 cm,
// about the communicated run's (below 1 cm) plus the estimate's error.
TEST(SimulateSensing, ObservedFormationsConverge) {
  for (const char* file : {"paper/fig09_sbc_eq44.json", "paper/fig12_ssc_eq44.json"}) {
    json j = test::scenario_file_json(file);
    const SimulationResult told = run(j, 60.0);
    for (auto& f : j["followers"]) f["sensing"] = {{"mode", "observed"}, {"seed", 1}};
    const SimulationResult seen = run(j, 60.0);
    for (std::size_t r = 1; r < seen.robots.size(); ++r) {
      const double e = *seen.robots[r].rows.back().formation_error;
      EXPECT_LT(e, 0.05) << file << " robot " << r;
      EXPECT_LT(*told.robots[r].rows.back().formation_error, 0.01) << file << " robot " << r;
      EXPECT_NE(seen.robots[r].rows.back().pose, told.robots[r].rows.back().pose);
    }
  }
}

// Over a link that loses the leader for 2 s (a disconnect) with the brake
// policy, a communicated follower stops and falls behind (by more than 0.3 m);
// an observed or fused one keeps the formation through it: its largest error
// over the disconnect and the second after it is below a third of that, and
// below 0.1 m (range and bearing only: the heading, seen only through the
// path's direction, costs a few centimetres at l_d = 2 m).
TEST(SimulateSensing, FusedKeepsTheFormationThroughADisconnect) {
  json j = test::scenario_file_json("paper/fig09_sbc_eq44.json");
  j["link"] = {{"model", "faults"}, {"disconnects", {{{"from", 20.0}, {"to", 22.0}}}}};
  j["stale_policy"] = "brake";
  auto max_error_in = [](const SimulationResult& r, double from, double to) {
    double m = 0;
    for (const auto& row : r.robots[1].rows) {
      if (row.t >= from && row.t <= to) m = std::max(m, *row.formation_error);
    }
    return m;
  };
  const SimulationResult told = run(j, 30.0);
  j["followers"][0]["sensing"] = {{"mode", "fused"}};
  const SimulationResult fused = run(j, 30.0);
  j["followers"][0]["sensing"] = {{"mode", "observed"}};
  const SimulationResult seen = run(j, 30.0);
  const double e_told = max_error_in(told, 20.0, 23.0);
  const double e_fused = max_error_in(fused, 20.0, 23.0);
  const double e_seen = max_error_in(seen, 20.0, 23.0);
  std::printf("max formation error over [20, 23] s: communicated %.4f, fused %.4f, observed %.4f\n",
              e_told, e_fused, e_seen);
  EXPECT_GT(e_told, 0.3);
  EXPECT_LT(e_fused, e_told / 3);
  EXPECT_LT(e_seen, e_told / 3);
  EXPECT_LT(e_fused, 0.1);
  EXPECT_LT(e_seen, 0.1);
  // Outside the disconnect the fused follower is the communicated one.
  EXPECT_EQ(fused.robots[1].rows[1000].pose, told.robots[1].rows[1000].pose);
}

}  // namespace
}  // namespace piconet
