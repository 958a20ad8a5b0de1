#include "common/scenario_json.hpp"
#include "scenario_test_support.hpp"

#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include <gtest/gtest.h>
#include <unistd.h>

namespace piconet {
namespace {

using nlohmann::json;

/// A small valid scenario: a tracking leader, an SBC and an SSC follower.
json base() {
  return json::parse(R"({
    "name": "base", "duration": 10, "dt": 0.01,
    "leader": {"initial_pose": {"x": 0, "y": 0, "theta": 0},
               "trajectory": {"type": "eight"},
               "controller": {"type": "dynamic_feedback", "gains": {"k_p1": 1}}},
    "followers": [
      {"name": "f1", "initial_pose": {"x": 0, "y": 2.5},
       "controller": {"type": "sbc", "leader": "leader",
                      "target": {"l_d": 2, "phi_d": "pi/3", "d": 1}, "gains": {"k_1": 1, "k_2": 1}}},
      {"name": "f2", "initial_pose": {"x": -3, "y": 0.5},
       "controller": {"type": "ssc", "leader_1": "leader", "leader_2": "f1",
                      "target": {"l_1d": 2, "l_2d": 2, "phi_1d": "4*pi/3"}}}
    ]})");
}

TEST(ScenarioJson, ReadsTheBaseScenarioWithDefaults) {
  const Scenario s = scenario_from_json(base());
  EXPECT_EQ(s.name, "base");
  EXPECT_NEAR(s.dt, 0.01, 0.0);
  EXPECT_EQ(s.steps(), 1000);
  EXPECT_EQ(s.clock.mode, ClockSpec::Mode::kLockstep);
  EXPECT_EQ(s.transport.listen, "tcp://127.0.0.1:0");
  EXPECT_EQ(s.leader.name, "leader");
  const auto& task = std::get<TrackingTask>(s.leader.task);
  EXPECT_EQ(task.direction, Direction::kForward);
  EXPECT_FALSE(task.xi_0.has_value());
  const auto& g = std::get<tracking::DynamicFeedbackGains>(task.controller);
  EXPECT_NEAR(g.k_p1, 1.0, 0.0);
  EXPECT_NEAR(g.k_d1, tracking::DynamicFeedbackGains{}.k_d1, 0.0);  // default kept
  ASSERT_EQ(s.followers.size(), 2u);
  const auto& sbc = std::get<SbcLaw>(s.followers[0].law);
  EXPECT_EQ(sbc.leader, "leader");
  EXPECT_NEAR(sbc.target.phi_d, std::numbers::pi / 3, 1e-15);
  EXPECT_NEAR(s.followers[0].initial_pose.theta, 0.0, 0.0);
  const auto& ssc = std::get<SscLaw>(s.followers[1].law);
  EXPECT_EQ(ssc.leader_2, "f1");
  ASSERT_TRUE(ssc.phi_1d.has_value());
  EXPECT_NEAR(*ssc.phi_1d, 4 * std::numbers::pi / 3, 1e-15);
  EXPECT_FALSE(ssc.phi_2d.has_value());
}

TEST(ScenarioJson, TopLevelRules) {
  json j = base();
  j["dt"] = 0;
  EXPECT_EQ(test::scenario_error(j), "dt = 0: must be > 0");
  j = base();
  j["dt"] = 20;
  EXPECT_EQ(test::scenario_error(j), "dt = 20: must be <= duration");
  j = base();
  j.erase("duration");
  EXPECT_EQ(test::scenario_error(j), "duration: required field missing");
  j = base();
  j["duration"] = true;
  EXPECT_EQ(test::scenario_error(j),
            "duration = true: must be a number or an expression string such as \"pi/3\"");
  j = base();
  j["name"] = 3;
  EXPECT_EQ(test::scenario_error(j), "name = 3: must be a string");
  j = base();
  j["followers"] = json::object();
  EXPECT_EQ(test::scenario_error(j), "followers = {}: must be an array");
  EXPECT_EQ(test::scenario_error(json::array()), "scenario = []: must be an object");
}

TEST(ScenarioJson, UnknownFieldsAreErrors) {
  json j = base();
  j["durration"] = 5;
  EXPECT_EQ(test::scenario_error(j).rfind("durration = 5: unknown field (known here: ", 0), 0u)
      << test::scenario_error(j);
  j = base();
  j["leader"]["controller"]["gains"]["k_x"] = 1;
  EXPECT_EQ(test::scenario_error(j),
            "leader.controller.gains.k_x = 1: unknown field (known here: \"k_d1\", \"k_d2\", "
            "\"k_p1\", \"k_p2\", \"xi_min\")");
  j = base();
  j["followers"][0]["initial_pose"]["z"] = 0;
  EXPECT_EQ(test::scenario_error(j).rfind("followers[0].initial_pose.z = 0: unknown field", 0), 0u);
  j = base();
  j["leader"]["trajectory"]["radius"] = 3;  // not a field of "eight"
  EXPECT_EQ(test::scenario_error(j).rfind("leader.trajectory.radius = 3: unknown field", 0), 0u);
}

TEST(ScenarioJson, GainsAreValidatedByTheirStructWithThePath) {
  json j = base();
  j["leader"]["controller"]["gains"]["k_p1"] = -1;
  EXPECT_EQ(test::scenario_error(j), "leader.controller.gains.k_p1 = -1: must be > 0");
  j = base();
  j["leader"]["controller"] = {{"type", "cascaded"}, {"gains", {{"c_3", -2}}}};
  EXPECT_EQ(test::scenario_error(j), "leader.controller.gains.c_3 = -2: must be > -1");
  j = base();
  j["followers"][1]["controller"]["gains"] = {{"k_2", 0}};
  EXPECT_EQ(test::scenario_error(j), "followers[1].controller.gains.k_2 = 0: must be > 0");
  j = base();
  j["leader"]["controller"]["gains"]["k_d2"] = "fast";
  EXPECT_EQ(test::scenario_error(j),
            "leader.controller.gains.k_d2 = \"fast\": bad expression: expected a number, pi or "
            "'(' at offset 0, found 'f'");
}

TEST(ScenarioJson, ControllersByName) {
  json j = base();
  j["leader"]["controller"] = {{"type", "cascaded"}, {"variant", "eq23"}};
  auto s = scenario_from_json(j);
  EXPECT_TRUE(std::get<tracking::CascadedGains>(std::get<TrackingTask>(s.leader.task).controller)
                  .use_sin_e3);
  j["leader"]["controller"]["variant"] = "eq24";
  EXPECT_EQ(test::scenario_error(j),
            "leader.controller.variant = \"eq24\": must be one of \"eq22\", \"eq23\"");
  j["leader"]["controller"] = {{"type", "error_model"}, {"variant", "eq23"}};
  EXPECT_EQ(test::scenario_error(j),
            "leader.controller.variant = \"eq23\": applies to \"cascaded\" only");
  j["leader"]["controller"] = {{"type", "error_model"}, {"xi_0", 1}};
  EXPECT_EQ(test::scenario_error(j),
            "leader.controller.xi_0 = 1: applies to \"dynamic_feedback\" only");
  j["leader"]["controller"] = {{"type", "dynamic_feedback"}, {"xi_0", 0.0125}};
  s = scenario_from_json(j);
  EXPECT_NEAR(*std::get<TrackingTask>(s.leader.task).xi_0, 0.0125, 0.0);
  j["leader"]["controller"] = {{"type", "pid"}};
  EXPECT_EQ(test::scenario_error(j),
            "leader.controller.type = \"pid\": must be one of \"approximate_linearization\", "
            "\"cascaded\", \"error_model\", \"dynamic_feedback\"");
  j["leader"]["controller"] = {{"gains", json::object()}};
  EXPECT_EQ(test::scenario_error(j), "leader.controller.type: required field missing");
}

TEST(ScenarioJson, PostureTask) {
  json j = base();
  j["leader"].erase("trajectory");
  j["leader"]["goal"] = {{"x", -10}, {"y", 10}};
  j["leader"]["controller"] = {{"type", "polar"}, {"gains", {{"k_1", 1}, {"k_2", 3}, {"k_3", 2}}}};
  auto s = scenario_from_json(j);
  const auto& task = std::get<PostureTask>(s.leader.task);
  EXPECT_NEAR(task.goal.y, 10.0, 0.0);
  EXPECT_TRUE(std::holds_alternative<posture::PolarGains>(task.controller));
  j["leader"]["controller"] = {{"type", "dynamic_feedback"}, {"gains", {{"xi_0", 0.5}}}};
  s = scenario_from_json(j);
  EXPECT_NEAR(std::get<posture::DynamicFeedbackPostureGains>(
                  std::get<PostureTask>(s.leader.task).controller)
                  .xi_0,
              0.5, 0.0);
  j["leader"]["controller"] = {{"type", "cascaded"}};
  EXPECT_EQ(test::scenario_error(j),
            "leader.controller.type = \"cascaded\": must be one of \"smooth_time_varying\", "
            "\"polar\", \"dynamic_feedback\"");
  j["leader"]["trajectory"] = {{"type", "eight"}};
  EXPECT_EQ(test::scenario_error(j),
            "leader: give either \"trajectory\" (tracking) or \"goal\" (posture stabilization), "
            "not both");
  j["leader"].erase("trajectory");
  j["leader"].erase("goal");
  EXPECT_EQ(test::scenario_error(j),
            "leader: needs \"trajectory\" (tracking) or \"goal\" (posture stabilization)");
}

TEST(ScenarioJson, Trajectories) {
  json j = base();
  j["leader"]["trajectory"] = {{"type", "circle"},
                               {"center", {{"x", 1}, {"y", 2}}},
                               {"radius", 3},
                               {"rate", "-pi/10"},
                               {"direction", "backward"}};
  auto s = scenario_from_json(j);
  const auto& task = std::get<TrackingTask>(s.leader.task);
  EXPECT_EQ(task.direction, Direction::kBackward);
  const FlatOutput expected = circle_trajectory({1, 2}, 3, -std::numbers::pi / 10, 0).at(1.5);
  const FlatOutput got = task.trajectory.at(1.5);
  EXPECT_NEAR(got.p.x, expected.p.x, 1e-12);
  EXPECT_NEAR(got.dp.y, expected.dp.y, 1e-12);
  j["leader"]["trajectory"]["radius"] = 0;
  EXPECT_EQ(test::scenario_error(j), "leader.trajectory.radius = 0: must be > 0");
  j["leader"]["trajectory"]["radius"] = 3;
  j["leader"]["trajectory"]["rate"] = 0;
  EXPECT_EQ(test::scenario_error(j), "leader.trajectory.rate = 0: must not be 0");
  j["leader"]["trajectory"] = {
      {"type", "line"}, {"start", {{"x", 0}, {"y", 0}}}, {"velocity", {{"x", 0}, {"y", 0}}}};
  EXPECT_EQ(test::scenario_error(j),
            "leader.trajectory.velocity = {\"x\":0,\"y\":0}: must not be zero");
  j["leader"]["trajectory"] = {
      {"type", "harmonic"}, {"x", {{"rate", 1}}}, {"y", {{"amplitude", 2}, {"frequency", 1}}}};
  s = scenario_from_json(j);
  EXPECT_NEAR(std::get<TrackingTask>(s.leader.task).trajectory.at(2.0).p.x, 2.0, 1e-15);
  j["leader"]["trajectory"]["y"]["omega"] = 1;
  EXPECT_EQ(test::scenario_error(j).rfind("leader.trajectory.y.omega = 1: unknown field", 0), 0u);
  j["leader"]["trajectory"] = {{"type", "spiral"}};
  EXPECT_EQ(test::scenario_error(j).rfind(
                "leader.trajectory.type = \"spiral\": must be one of \"eight\"", 0),
            0u);
  j["leader"]["trajectory"] = {{"type", "lissajous"}, {"center", {{"x", 0}, {"y", 0}}}};
  EXPECT_EQ(test::scenario_error(j), "leader.trajectory.amplitude: required field missing");
  j["leader"]["trajectory"] = {{"type", "eight"}, {"direction", "sideways"}};
  EXPECT_EQ(test::scenario_error(j),
            "leader.trajectory.direction = \"sideways\": must be one of \"forward\", \"backward\"");
}

TEST(ScenarioJson, FollowerRules) {
  json j = base();
  j["followers"][1]["controller"]["leader_2"] = "f9";
  EXPECT_EQ(test::scenario_error(j), "followers[1].controller.leader_2 = \"f9\": no such robot");
  j = base();
  j["followers"][0]["controller"]["leader"] = "f1";
  EXPECT_EQ(test::scenario_error(j),
            "followers[0].controller.leader = \"f1\": a robot cannot follow itself");
  j = base();
  j["followers"][1]["controller"]["leader_2"] = "leader";
  EXPECT_EQ(test::scenario_error(j),
            "followers[1].controller.leader_2 = \"leader\": must differ from leader_1");
  j = base();
  j["followers"][1]["name"] = "f1";
  EXPECT_EQ(test::scenario_error(j),
            "followers[1].name = \"f1\": duplicate robot name (also followers[0].name)");
  j = base();
  j["followers"][0]["name"] = "leader";
  EXPECT_EQ(test::scenario_error(j),
            "followers[0].name = \"leader\": duplicate robot name (also leader.name)");
  j = base();
  j["followers"][0]["name"] = "f 1";
  EXPECT_EQ(test::scenario_error(j),
            "followers[0].name = \"f 1\": must be 1 to 32 characters of A-Z a-z 0-9 _ -, "
            "starting with a letter");
  j = base();
  j["followers"][0]["controller"]["target"]["l_d"] = 1.5;
  EXPECT_EQ(test::scenario_error(j),
            "followers[0].controller.target.l_d = 1.5: must be >= 2 d = 2 (collision limit of "
            "paper section 2)");
  j = base();
  j["followers"][0]["controller"]["target"] = {{"d", 1.5}};
  EXPECT_EQ(test::scenario_error(j),
            "followers[0].controller.target.l_d = 2: must be >= 2 d = 3 (collision limit of "
            "paper section 2)");
  j = base();
  j["followers"][0]["controller"]["target"]["d"] = 0;
  EXPECT_EQ(test::scenario_error(j), "followers[0].controller.target.d = 0: must be > 0");
  j = base();
  j["followers"][1]["controller"]["target"]["min_sin"] = 1;
  EXPECT_EQ(test::scenario_error(j),
            "followers[1].controller.target.min_sin = 1: must be > 0 and < 1");
  j = base();
  j["followers"][0]["controller"]["type"] = "lf";
  EXPECT_EQ(test::scenario_error(j),
            "followers[0].controller.type = \"lf\": must be one of \"sbc\", \"ssc\"");
  j = base();
  j["followers"][0]["controller"].erase("leader");
  EXPECT_EQ(test::scenario_error(j), "followers[0].controller.leader: required field missing");
  j = base();
  j["followers"][0]["via"] = "";
  EXPECT_EQ(
      test::scenario_error(j),
      "followers[0].via = \"\": must be a non-empty string (a local adapter such as \"hci1\")");
  j = base();
  j["followers"][0]["via"] = "hci1";
  EXPECT_EQ(scenario_from_json(j).followers[0].via, "hci1");
}

TEST(ScenarioJson, CyclesAreRejectedWithThePath) {
  json j = base();
  j["followers"][0]["controller"]["leader"] = "f2";  // f1 -> f2 -> f1
  EXPECT_EQ(test::scenario_error(j), "followers[1]: formation graph has a cycle f1 -> f2 -> f1");
}

TEST(ScenarioJson, Schedule) {
  json j = base();
  j["followers"][0]["schedule"] = json::parse(R"([{"t": 100, "phi_d": "pi + pi/3"}])");
  auto s = scenario_from_json(j);
  ASSERT_EQ(s.followers[0].schedule.size(), 1u);
  EXPECT_NEAR(*s.followers[0].schedule[0].phi_d, std::numbers::pi + std::numbers::pi / 3, 1e-15);
  EXPECT_FALSE(s.followers[0].schedule[0].l_d.has_value());
  j["followers"][0]["schedule"] = json::parse(R"([{"t": 5, "l_d": 3}, {"t": 5, "l_d": 4}])");
  EXPECT_EQ(test::scenario_error(j),
            "followers[0].schedule[1].t = 5: must be later than the previous entry's t");
  j["followers"][0]["schedule"] = json::parse(R"([{"t": -1, "l_d": 3}])");
  EXPECT_EQ(test::scenario_error(j), "followers[0].schedule[0].t = -1: must be >= 0");
  j["followers"][0]["schedule"] = json::parse(R"([{"t": 1}])");
  EXPECT_EQ(test::scenario_error(j), "followers[0].schedule[0]: must change \"l_d\" or \"phi_d\"");
  j["followers"][0]["schedule"] = json::parse(R"([{"t": 1, "l_1d": 3}])");
  EXPECT_EQ(test::scenario_error(j),
            "followers[0].schedule[0].l_1d = 3: applies to \"ssc\" followers only");
  j["followers"][0]["schedule"] = json::parse(R"([{"t": 1, "l_d": 1}])");
  EXPECT_EQ(test::scenario_error(j),
            "followers[0].schedule[0].l_d = 1: must be >= 2 d = 2 (collision limit of paper "
            "section 2)");
  j = base();
  j["followers"][1]["schedule"] = json::parse(R"([{"t": 1, "phi_d": 1}])");
  EXPECT_EQ(test::scenario_error(j),
            "followers[1].schedule[0].phi_d = 1: applies to \"sbc\" followers only");
  j["followers"][1]["schedule"] = json::parse(R"({"t": 1})");
  EXPECT_EQ(test::scenario_error(j), "followers[1].schedule = {\"t\":1}: must be an array");
}

TEST(ScenarioJson, ClockAndTransport) {
  json j = base();
  j["clock"] = {{"mode", "realtime"}, {"rate_hz", 20}, {"stale_after", 0.5}};
  j["transport"] = {{"listen", "rfcomm://hci0/1"}, {"max_followers", 7}, {"join_timeout", 3}};
  auto s = scenario_from_json(j);
  EXPECT_EQ(s.clock.mode, ClockSpec::Mode::kRealtime);
  EXPECT_NEAR(s.clock.rate_hz, 20.0, 0.0);
  EXPECT_EQ(s.transport.max_followers, 7);
  j["transport"]["max_followers"] = 8;
  EXPECT_EQ(test::scenario_error(j),
            "transport.max_followers = 8: must be <= 7 with rfcomm (a piconet has 7 active "
            "slaves)");
  j["transport"]["max_followers"] = 2.5;
  EXPECT_EQ(test::scenario_error(j), "transport.max_followers = 2.5: must be an integer >= 1");
  j["transport"] = {{"listen", "udp://x"}};
  EXPECT_EQ(test::scenario_error(j),
            "transport.listen = \"udp://x\": must be an endpoint URI tcp://HOST:PORT or "
            "rfcomm://ADAPTER/CHANNEL");
  j["transport"] = {{"join_timeout", -1}};
  EXPECT_EQ(test::scenario_error(j), "transport.join_timeout = -1: must be > 0");
  EXPECT_NEAR(scenario_from_json(base()).transport.rejoin_within, 10.0, 0.0);  // the default
  j["transport"] = {{"rejoin_within", 0}};
  EXPECT_NEAR(scenario_from_json(j).transport.rejoin_within, 0.0, 0.0);
  j["transport"] = {{"rejoin_within", -0.5}};
  EXPECT_EQ(test::scenario_error(j),
            "transport.rejoin_within = -0.5: must be >= 0 and <= 86400 (s)");
  j["transport"] = {{"key_file", "keys/piconet.key"}, {"insecure_listen", true}};
  s = scenario_from_json(j);
  EXPECT_EQ(s.transport.key_file, "keys/piconet.key");
  EXPECT_TRUE(s.transport.insecure_listen);
  j["transport"] = {{"key_file", ""}};
  EXPECT_EQ(test::scenario_error(j),
            "transport.key_file = \"\": must be the path of a key file (a non-empty "
            "string)");
  j["transport"] = {{"insecure_listen", "yes"}};
  EXPECT_EQ(test::scenario_error(j), "transport.insecure_listen = \"yes\": must be true or false");
  j.erase("transport");
  j["clock"] = {{"mode", "fast"}};
  EXPECT_EQ(test::scenario_error(j),
            "clock.mode = \"fast\": must be one of \"lockstep\", \"realtime\"");
  j["clock"] = {{"rate_hz", 0}};
  EXPECT_EQ(test::scenario_error(j), "clock.rate_hz = 0: must be > 0");
}

TEST(ScenarioJson, ExpressionReader) {
  EXPECT_NEAR(parse_real_expression("pi/3"), std::numbers::pi / 3, 1e-16);
  EXPECT_NEAR(parse_real_expression("-pi/2"), -std::numbers::pi / 2, 1e-16);
  EXPECT_NEAR(parse_real_expression("4*pi/3"), 4 * std::numbers::pi / 3, 1e-15);
  EXPECT_NEAR(parse_real_expression("pi + pi/3"), std::numbers::pi + std::numbers::pi / 3, 1e-15);
  EXPECT_NEAR(parse_real_expression("2*pi*40"), 2 * std::numbers::pi * 40, 1e-12);
  EXPECT_NEAR(parse_real_expression(" ( 1 + 2 ) * -3 "), -9.0, 0.0);
  EXPECT_NEAR(parse_real_expression("1.5e-3"), 1.5e-3, 0.0);
  EXPECT_NEAR(parse_real_expression("10 - 2 - 3"), 5.0, 0.0);  // left associative
  EXPECT_NEAR(parse_real_expression("8 / 2 / 2"), 2.0, 0.0);
  const auto message = [](const char* text) {
    try {
      parse_real_expression(text);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(message("pi/x"), "bad expression: expected a number, pi or '(' at offset 3, found 'x'");
  EXPECT_EQ(message(""), "bad expression: expected a number, pi or '(' at offset 0, found the end");
  EXPECT_EQ(message("pi pi"),
            "bad expression: expected an operator or the end at offset 3, found 'p'");
  EXPECT_EQ(message("(1 + 2"), "bad expression: expected ')' at offset 6, found the end");
  EXPECT_EQ(message("pix"), "bad expression: expected a number, pi or '(' at offset 0, found 'p'");
  EXPECT_EQ(message("1 / (pi - pi)"), "bad expression: division by zero at offset 4");
  EXPECT_EQ(message("1e308 * 10"), "bad expression: result is not finite");
  json j = base();
  j["leader"]["initial_pose"]["theta"] = "pi/x";
  EXPECT_EQ(test::scenario_error(j),
            "leader.initial_pose.theta = \"pi/x\": bad expression: expected a number, pi or '(' "
            "at offset 3, found 'x'");
}

TEST(ScenarioJson, InputLimits) {
  json j = base();
  j["leader"]["limits"] = {{"v_max", 1.5}, {"omega_max", "pi/2"}};
  j["followers"][0]["limits"] = {{"v_max", 2.0}};
  const Scenario s = scenario_from_json(j);
  EXPECT_EQ(s.leader.limits.v_max, 1.5);
  EXPECT_DOUBLE_EQ(*s.leader.limits.omega_max, std::numbers::pi / 2);
  EXPECT_EQ(s.followers[0].limits.v_max, 2.0);
  EXPECT_FALSE(s.followers[0].limits.omega_max.has_value());
  EXPECT_FALSE(s.followers[1].limits.any());

  j = base();
  j["leader"]["limits"] = {{"v_max", -1}};
  EXPECT_EQ(test::scenario_error(j), "leader.limits.v_max = -1: must be > 0");
  j = base();
  j["followers"][1]["limits"] = {{"omega_max", 0}};
  EXPECT_EQ(test::scenario_error(j), "followers[1].limits.omega_max = 0: must be > 0");
  j = base();
  j["followers"][1]["limits"] = {{"vmax", 1}};
  EXPECT_EQ(test::scenario_error(j),
            "followers[1].limits.vmax = 1: unknown field (known here: \"omega_max\", \"v_max\")");
  j = base();
  j["leader"]["limits"] = 3;
  EXPECT_EQ(test::scenario_error(j), "leader.limits = 3: must be an object");
}

TEST(ScenarioJson, FormationOrderPutsLeadersFirst) {
  json j = base();
  std::swap(j["followers"][0], j["followers"][1]);  // f2 (SSC on f1) listed first
  const Scenario s = scenario_from_json(j);
  EXPECT_EQ(formation_order(s), (std::vector<std::size_t>{1, 0}));
  EXPECT_EQ(formation_order(scenario_from_json(base())), (std::vector<std::size_t>{0, 1}));
}

TEST(ScenarioJson, LoadScenarioErrorsNameTheFile) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("piconet_scenario_json_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto missing = dir / "missing.json";
  try {
    load_scenario(missing);
    ADD_FAILURE() << "no error";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(std::string(e.what()), missing.string() + ": cannot be read");
  }
  const auto broken = dir / "broken.json";
  std::ofstream(broken) << "{\"duration\": ";
  try {
    load_scenario(broken);
    ADD_FAILURE() << "no error";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(broken.string() + ": not valid JSON: ", 0), 0u);
  }
  const auto named = dir / "from_stem.json";
  json j = base();
  j.erase("name");
  std::ofstream(named) << j.dump();
  EXPECT_EQ(load_scenario(named).name, "from_stem");
  std::filesystem::remove_all(dir);
}

TEST(ScenarioJson, EveryShippedScenarioLoads) {
  int count = 0;
  for (const char* folder : {"paper", "examples"}) {
    for (const auto& entry : std::filesystem::directory_iterator(
             std::filesystem::path(PICONET_SCENARIO_DIR) / folder)) {
      if (entry.path().extension() != ".json") continue;
      SCOPED_TRACE(entry.path().string());
      const Scenario s = load_scenario(entry.path());
      EXPECT_EQ(s.name, entry.path().stem().string());
      EXPECT_GT(s.steps(), 0);
      ++count;
    }
  }
  EXPECT_GE(count, 25);  // 24 paper experiments and at least one example
}

}  // namespace
}  // namespace piconet
