// simulate() under link models (common/simulate.hpp, common/link/link_schedule.hpp).
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "common/scenario_json.hpp"
#include "common/simulate.hpp"
#include "scenario_test_support.hpp"

namespace piconet {
namespace {

const TraceRow& last(const SimulationResult& r, std::size_t robot) {
  return r.robots[robot].rows.back();
}

TEST(SimulateLinks, ExplicitIdealIsTodayBitForBit) {
  nlohmann::json j = test::scenario_file_json("integration/deep_formation.json");
  const SimulationResult today = simulate(scenario_from_json(j));
  j["link"] = {{"model", "ideal"}};
  j["followers"][2]["link"] = {{"model", "ideal"}};
  const SimulationResult ideal = simulate(scenario_from_json(j));
  ASSERT_EQ(today.robots.size(), ideal.robots.size());
  for (std::size_t r = 0; r < today.robots.size(); ++r) {
    EXPECT_EQ(today.robots[r].rows, ideal.robots[r].rows) << r;
  }
  EXPECT_FALSE(ideal.summary.extra.contains("links"));
}

TEST(SimulateLinks, DelayBelowDtUsesTheStateOneStepOldAndConverges) {
  nlohmann::json j = test::scenario_file_json("paper/fig13_ssc_eq46.json");
  j["duration"] = 60.0;
  const SimulationResult ideal = simulate(scenario_from_json(j));
  const double dt = j["dt"].get<double>();
  j["link"] = {{"model", "faults"}, {"delay", 0.4 * dt}};
  const SimulationResult r = simulate(scenario_from_json(j));
  for (std::size_t robot = 1; robot < r.robots.size(); ++robot) {
    const auto& rows = r.robots[robot].rows;
    EXPECT_EQ(rows[0].stale_action, "waiting");
    for (std::size_t k = 1; k < rows.size(); ++k) {
      ASSERT_TRUE(rows[k].data_age) << k;
      // f1 uses the leader's state one step old; f2 also f1's, relayed over
      // two hops of 0.4 dt each: one step old too.
      EXPECT_NEAR(*rows[k].data_age, dt, 1e-12) << robot << " " << k;
      EXPECT_EQ(rows[k].stale_action, "fresh");
    }
    EXPECT_LT(*last(r, robot).formation_error, 0.05);
    EXPECT_LT(*last(ideal, robot).formation_error, 0.05);
  }
  EXPECT_NEAR(r.summary.extra["links"]["f1"]["data_age"]["max"].get<double>(), dt, 1e-12);
}

SimulationResult with_disconnect(const std::string& policy) {
  nlohmann::json j = test::scenario_file_json("paper/fig10_sbc_eq46.json");
  j["duration"] = 4.0;
  j["link"] = {{"model", "faults"}, {"disconnects", {{{"from", 1.0}, {"to", 2.0}}}}};
  j["stale_policy"] = policy;
  j["stale_after"] = 0.1;
  return simulate(scenario_from_json(j));
}

TEST(SimulateLinks, StalePoliciesDoWhatTheySay) {
  const double dt = 0.005;
  for (const std::string policy : {"hold", "brake", "extrapolate"}) {
    const SimulationResult r = with_disconnect(policy);
    const auto& rows = r.robots[1].rows;
    long stale = 0;
    for (std::size_t k = 1; k < rows.size(); ++k) {
      const double t = rows[k].t;
      const bool expect_stale = t > 1.0 + 0.1 + 1e-9 && t < 2.0 - 1e-9;
      if (!expect_stale) {
        if (t < 1.0 || t >= 2.0) {
          EXPECT_EQ(rows[k].stale_action, "fresh") << t;
        }
        continue;
      }
      ++stale;
      EXPECT_EQ(rows[k].stale_action, policy) << t;
      EXPECT_GT(*rows[k].data_age, 0.1);
      if (policy == "brake") {
        EXPECT_EQ(rows[k].twist, Twist{});
      } else if (policy == "hold") {
        EXPECT_EQ(rows[k].twist, rows[k - 1].twist);
      } else {
        EXPECT_NE(rows[k].twist, rows[k - 1].twist);
      }
    }
    EXPECT_GT(stale, static_cast<long>(0.8 / dt));
    EXPECT_EQ(r.summary.extra["links"]["f1"]["stale_policy"].get<std::string>(), policy);
  }
}

nlohmann::json deep_under(const std::string& model, int seed) {
  nlohmann::json j = test::scenario_file_json("integration/deep_formation.json");
  j["duration"] = 3.0;
  if (model == "faults") {
    j["link"] = {{"model", "faults"}, {"seed", seed},    {"loss_down", 0.1},     {"loss_up", 0.1},
                 {"delay", 0.002},    {"jitter", 0.004}, {"bandwidth", 200000.0}};
  } else {
    j["link"] = {{"model", "bluetooth-br"}, {"seed", seed}, {"packet_error_rate", 0.1}};
  }
  j["followers"][6]["link"] = {{"model", "faults"}, {"seed", seed}, {"delay", 0.02}};
  j["followers"][6]["stale_policy"] = "extrapolate";
  return j;
}

TEST(SimulateLinks, DeepFormationUnderEachModelIsReproducibleFromItsSeed) {
  for (const std::string model : {"faults", "bluetooth-br"}) {
    const SimulationResult a = simulate(scenario_from_json(deep_under(model, 3)));
    const SimulationResult b = simulate(scenario_from_json(deep_under(model, 3)));
    const SimulationResult c = simulate(scenario_from_json(deep_under(model, 4)));
    bool differs = false;
    for (std::size_t r = 0; r < a.robots.size(); ++r) {
      EXPECT_EQ(a.robots[r].rows, b.robots[r].rows) << model << " " << r;
      differs = differs || a.robots[r].rows != c.robots[r].rows;
    }
    EXPECT_TRUE(differs) << model;
    EXPECT_EQ(summary_to_json(a.summary), summary_to_json(b.summary));
    const auto& links = a.summary.extra["links"];
    EXPECT_GT(links["f1"]["messages"].get<long>(), 0);
    if (model == "faults") {
      EXPECT_GT(links["f1"]["lost"].get<long>(), 0);
    } else {
      EXPECT_GT(links["f1"]["resent"].get<long>(), 0);
      EXPECT_GT(links["f1"]["busy_time"].get<double>(), 0.0);
    }
  }
}

TEST(SimulateLinks, SchemaErrorsNameThePath) {
  nlohmann::json j = test::scenario_file_json("paper/fig10_sbc_eq46.json");
  j["link"] = {{"model", "faults"}, {"loss_down", 1.5}};
  EXPECT_THROW(
      {
        try {
          scenario_from_json(j);
        } catch (const ScenarioError& e) {
          EXPECT_STREQ(e.what(), "link.loss_down = 1.5: must be in [0, 1)");
          throw;
        }
      },
      ScenarioError);
  j["link"] = {{"model", "bluetooth-br"}, {"packets", {"DH7"}}};
  try {
    scenario_from_json(j);
    ADD_FAILURE();
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.path(), "link.packets[0]");
  }
  j["link"] = {{"model", "ideal"}};
  j["followers"][0]["link"] = {{"model", "faults"},
                               {"disconnects", {{{"from", 2.0}, {"to", 1.0}}}}};
  try {
    scenario_from_json(j);
    ADD_FAILURE();
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.path(), "followers[0].link.disconnects[0].to");
  }
  j["followers"][0].erase("link");
  j["followers"][0]["stale_policy"] = "panic";
  try {
    scenario_from_json(j);
    ADD_FAILURE();
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.path(), "followers[0].stale_policy");
  }
}

}  // namespace
}  // namespace piconet
