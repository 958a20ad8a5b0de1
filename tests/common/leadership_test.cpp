// Leadership that moves in simulate() (common/leadership/): the handover's
// formation, the successor's tracking, the re-mapped followers, losses and
// the silence of a master's links, and the scenario's rules.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <numbers>
#include <random>
#include <set>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "common/leadership/handover.hpp"
#include "common/scenario_json.hpp"
#include "common/simulate.hpp"
#include "property_test_support.hpp"
#include "scenario_test_support.hpp"

namespace piconet {
namespace {

using nlohmann::json;

json example() {
  std::ifstream in(std::string(PICONET_SCENARIO_DIR) + "/examples/handover_three_robots.json");
  return json::parse(in);
}

/// The example with only a scheduled change to f1 at 40 s, for `duration`.
json change_only(double duration) {
  json j = example();
  j["duration"] = duration;
  j["leadership"].erase("losses");
  return j;
}

std::size_t robot(const SimulationResult& r, const std::string& name) {
  for (std::size_t i = 0; i < r.robots.size(); ++i) {
    if (r.robots[i].name == name) return i;
  }
  ADD_FAILURE() << "no robot " << name;
  return 0;
}

const std::vector<TraceRow>& rows_of(const SimulationResult& r, const std::string& name) {
  return r.robots[robot(r, name)].rows;
}

/// Max of a row value over t in [from, to].
template <typename F>
double max_over(const std::vector<TraceRow>& rows, double from, double to, F value) {
  double m = 0.0;
  for (const auto& row : rows) {
    if (row.t >= from && row.t <= to) m = std::max(m, value(row));
  }
  return m;
}

TEST(Leadership, EveryRobotHasEveryRowAndTheMasterColumnSaysWhoLed) {
  const SimulationResult r = simulate(scenario_from_json(example()));
  const long n = 24000;
  for (const auto& run : r.robots) {
    ASSERT_EQ(run.rows.size(), static_cast<std::size_t>(n + 1)) << run.name;
    for (long k = 0; k <= n; ++k) ASSERT_EQ(run.rows[static_cast<std::size_t>(k)].k, k);
  }
  const auto& leader = rows_of(r, "leader");
  EXPECT_EQ(leader[7999].master, "leader");
  EXPECT_EQ(leader[8000].master, "f1");  // the change at t = 40 s
  EXPECT_EQ(leader[16000].master, "-");  // f1 lost at t = 80 s
  EXPECT_EQ(leader[24000].master, "f2");
  // Each robot's own rows are a master's (ref, xi) or a follower's (formation error).
  EXPECT_TRUE(rows_of(r, "f1")[9000].xi.has_value());
  EXPECT_FALSE(rows_of(r, "f1")[9000].formation_error.has_value());
  EXPECT_TRUE(leader[9000].formation_error.has_value());
  std::ostringstream csv;
  write_trace(csv, leader);
  EXPECT_EQ(csv.str().substr(0, csv.str().find('\n')), trace_header_with_master());
  EXPECT_NE(csv.str().find(",fresh,f1\n"), std::string::npos);

  const json& h = r.summary.extra["leadership"]["handovers"];
  ASSERT_EQ(h.size(), 2u);
  EXPECT_EQ(h[0]["from"], "leader");
  EXPECT_EQ(h[0]["to"], "f1");
  EXPECT_EQ(h[0]["why"], "scheduled");
  EXPECT_EQ(h[0]["gap"].get<double>(), 0.0);
  EXPECT_EQ(h[1]["from"], "f1");
  EXPECT_EQ(h[1]["to"], "f2");
  EXPECT_EQ(h[1]["why"], "lost");
  // f1's last state is of t = 79.995 s; silent for more than 0.5 s at
  // t = 80.5, f2 leads from the next step.
  EXPECT_NEAR(h[1]["last_heard"].get<double>(), 79.995, 1e-9);
  EXPECT_NEAR(h[1]["t"].get<double>(), 80.505, 1e-9);
  EXPECT_NEAR(h[1]["gap"].get<double>(), 0.51, 1e-9);
  EXPECT_EQ(h[1]["formation_error"]["after"]["rows"], 1000);  // the leader, 5 s
  EXPECT_EQ(r.summary.extra["leadership"]["masters"].size(), 3u);
}

TEST(Leadership, AfterAScheduledChangeTheSuccessorTracksUnderTheLeadersController) {
  const SimulationResult r = simulate(scenario_from_json(change_only(140.0)));
  const auto& f1 = rows_of(r, "f1");
  const auto& leader = rows_of(r, "leader");
  const TraceRow& at = f1[8000];
  ASSERT_TRUE(at.position_error && at.xi && at.ref);
  // The shifted reference: the eight moved by f1's offset from the leader.
  const Trajectory eight = eight_trajectory();
  const Point x_d = eight.at(40.0).p;
  EXPECT_NEAR(at.ref->x - at.pose.x, x_d.x - leader[8000].pose.x, 1e-9);
  EXPECT_NEAR(at.ref->y - at.pose.y, x_d.y - leader[8000].pose.y, 1e-9);
  auto error = [](const TraceRow& row) { return *row.position_error; };
  const double early = max_over(f1, 40.0, 50.0, error);
  const double late = max_over(f1, 130.0, 140.0, error);
  EXPECT_GT(early, 0.05);  // it starts off its reference's heading and speed
  EXPECT_LT(late, 1e-3);
  EXPECT_LT(late, early / 100.0);
}

TEST(Leadership, TheSameReferenceBringsTheSuccessorOntoTheMissionsTrajectory) {
  json j = change_only(140.0);
  j["leadership"]["reference"] = "same";
  j["leadership"]["old_master"] = "stop";
  const SimulationResult r = simulate(scenario_from_json(j));
  const auto& f1 = rows_of(r, "f1");
  const Point x_d = eight_trajectory().at(140.0).p;
  EXPECT_NEAR(f1.back().ref->x, x_d.x, 1e-12);
  EXPECT_NEAR(f1.back().ref->y, x_d.y, 1e-12);
  EXPECT_LT(*f1.back().position_error, 1e-3);
  // The stopped leader stands still from the change on.
  const auto& leader = rows_of(r, "leader");
  EXPECT_EQ(leader.back().pose, leader[8000].pose);
  EXPECT_EQ(leader.back().twist, Twist{});
  EXPECT_FALSE(leader.back().position_error.has_value());
}

TEST(Leadership, ReMappedFollowersConvergeToTheirKeptSeparationsAndBearings) {
  const SimulationResult r = simulate(scenario_from_json(change_only(140.0)));
  for (const char* name : {"f2", "leader"}) {
    SCOPED_TRACE(name);
    const auto& rows = rows_of(r, name);
    // At the handover the robot is where it is kept: its separation and
    // bearing from f1 are its targets.
    const TraceRow& at = rows[8000];
    ASSERT_TRUE(at.sep_1 && at.bearing_1 && at.formation_error);
    EXPECT_LT(*at.formation_error, 1e-9);
    auto error = [](const TraceRow& row) { return *row.formation_error; };
    EXPECT_GT(max_over(rows, 40.0, 60.0, error), 1e-4);  // f1's new motion moves it off
    EXPECT_LT(*rows.back().formation_error, 1e-4);
    EXPECT_NEAR(*rows.back().sep_1, std::max(*at.sep_1, 2.0), 1e-4);
    EXPECT_NEAR(*rows.back().bearing_1, *at.bearing_1, 1e-4);
  }
}

TEST(Leadership, KeepingTargetsTheOldMastersFollowersTakeTheirOwnTargetsToTheNewOne) {
  json j = change_only(140.0);
  j["leadership"]["keep"] = "targets";
  const SimulationResult r = simulate(scenario_from_json(j));
  const auto& f2 = rows_of(r, "f2");
  EXPECT_GT(*f2[8000].formation_error, 1.0);  // its targets are now from f1
  EXPECT_LT(*f2.back().formation_error, 1e-3);
  EXPECT_NEAR(*f2.back().sep_1, 2.5, 1e-3);
  EXPECT_NEAR(*f2.back().bearing_1, -2.0 * std::numbers::pi / 3.0, 1e-3);
}

TEST(Leadership, ASuccessorThatIsItselfLostPassesToTheNextInLine) {
  json j = example();
  j["leadership"].erase("changes");
  j["leadership"]["losses"] = {{{"t", 30}}, {{"t", 60}}};
  j["duration"] = 120;
  const SimulationResult r = simulate(scenario_from_json(j));
  const json& h = r.summary.extra["leadership"]["handovers"];
  ASSERT_EQ(h.size(), 2u);
  EXPECT_EQ(h[0]["from"], "leader");
  EXPECT_EQ(h[0]["to"], "f1");
  EXPECT_EQ(h[1]["from"], "f1");
  EXPECT_EQ(h[1]["to"], "f2");
  for (const auto& e : h) {
    EXPECT_EQ(e["why"], "lost");
    EXPECT_GT(e["gap"].get<double>(), 0.5);
    EXPECT_LT(e["gap"].get<double>(), 0.5 + 2 * 0.005 + 1e-9);
  }
  // Both lost robots stand still from their loss; f2 leads to the end.
  for (const auto& [name, t] : {std::pair<std::string, long>{"leader", 6000}, {"f1", 12000}}) {
    const auto& rows = rows_of(r, name);
    EXPECT_EQ(rows.back().pose, rows[static_cast<std::size_t>(t)].pose) << name;
    EXPECT_EQ(rows[static_cast<std::size_t>(t)].twist, Twist{}) << name;
  }
  EXPECT_LT(*rows_of(r, "f2").back().position_error, 1e-3);
  // During each gap there is no master; f2 brakes after stale_after (0.2 s).
  const auto& f2 = rows_of(r, "f2");
  EXPECT_EQ(f2[6050].master, "-");
  EXPECT_EQ(f2[6050].stale_action, "brake");
  EXPECT_EQ(f2[6010].stale_action, "fresh");  // 0.055 s since the last state
}

TEST(Leadership, AMasterWhoseLinksGoSilentIsLostAndTheNextTakesOverItsOwnPiconet) {
  json j = example();
  j["leadership"] = {{"succession", {{{"robot", "f1"}, {"link", {{"model", "ideal"}}}}, "f2"}},
                     {"lost_after", 0.5}};
  j["link"] = {{"model", "faults"}, {"disconnects", {{{"from", 30}, {"to", 200}}}}};
  j["duration"] = 100;
  const SimulationResult r = simulate(scenario_from_json(j));
  const json& h = r.summary.extra["leadership"]["handovers"];
  ASSERT_EQ(h.size(), 1u);
  EXPECT_EQ(h[0]["why"], "silent");
  EXPECT_EQ(h[0]["to"], "f1");
  EXPECT_LT(h[0]["last_heard"].get<double>(), 30.0);
  EXPECT_GT(h[0]["t"].get<double>(), 30.5);
  EXPECT_LT(h[0]["t"].get<double>(), 30.52);
  const json& masters = r.summary.extra["leadership"]["masters"];
  EXPECT_TRUE(masters[0].contains("links"));   // the leader's faults piconet
  EXPECT_FALSE(masters[1].contains("links"));  // f1's, ideal
  EXPECT_LT(*rows_of(r, "f2").back().formation_error, 1e-3);
  // The silent leader counts as lost: it stands still from the handover.
  const auto& leader = rows_of(r, "leader");
  EXPECT_EQ(leader.back().pose, leader[6200].pose);
}

TEST(Leadership, UnderTheSameDisconnectTheSuccessorIsSilentTooAndTheLineRunsOut) {
  // The disconnect is the scenario's link's: f1's piconet has it too.
  json j = example();
  j["leadership"] = {{"succession", {"f1"}}, {"lost_after", 0.5}};
  j["link"] = {{"model", "faults"}, {"disconnects", {{{"from", 30}, {"to", 200}}}}};
  j["duration"] = 40;
  const SimulationResult r = simulate(scenario_from_json(j));
  const json& h = r.summary.extra["leadership"]["handovers"];
  ASSERT_EQ(h.size(), 2u);
  EXPECT_EQ(h[0]["to"], "f1");
  EXPECT_EQ(h[1]["from"], "f1");
  EXPECT_TRUE(h[1]["to"].is_null());  // no one is left in the line
  for (const auto& e : h) EXPECT_EQ(e["why"], "silent");
  // f1's piconet starts empty: f2 waits, then hears nothing, is silent for
  // 0.5 s and f1 counts as lost; f2 brakes to the end.
  EXPECT_GT(h[1]["t"].get<double>(), h[0]["t"].get<double>() + 0.5);
  const auto& f2 = rows_of(r, "f2");
  EXPECT_EQ(f2.back().master, "-");
  EXPECT_EQ(f2.back().twist, Twist{});
  // With a second successor, f1's silence passes the role to f2, which then
  // leads alone (no follower is left to be silent to).
  j["leadership"]["succession"] = {"f1", "f2"};
  const SimulationResult r2 = simulate(scenario_from_json(j));
  const json& h2 = r2.summary.extra["leadership"]["handovers"];
  ASSERT_EQ(h2.size(), 2u);
  EXPECT_EQ(h2[1]["to"], "f2");
  EXPECT_EQ(rows_of(r2, "f2").back().master, "f2");
  EXPECT_LT(*rows_of(r2, "f2").back().position_error, 0.05);
}

TEST(Leadership, ASlowLinkIsNotASilentOne) {
  // bluetooth-br cannot carry a 420-byte step every 5 ms to two slaves: the
  // states arrive older and older (data age beyond lost_after), but they
  // arrive, so the leader is not lost.
  json j = example();
  j["link"] = {{"model", "bluetooth-br"}, {"seed", 3}, {"packet_error_rate", 0.05}};
  const SimulationResult r = simulate(scenario_from_json(j));
  const json& l = r.summary.extra["leadership"];
  ASSERT_EQ(l["handovers"].size(), 2u);
  EXPECT_EQ(l["handovers"][0]["why"], "scheduled");
  EXPECT_EQ(l["handovers"][1]["why"], "lost");
  EXPECT_GT(l["masters"][0]["links"]["f1"]["data_age"]["max"].get<double>(), 0.5);
}

TEST(Leadership, TheNewMasterPagesItsRobotsOneAfterTheOther) {
  json j = change_only(60.0);
  j["leadership"]["page_time"] = 0.5;
  const SimulationResult r = simulate(scenario_from_json(j));
  const SimulationResult at_once = simulate(scenario_from_json(change_only(60.0)));
  // The new formation's order: the old master (it follows f1), then f2.
  const auto& leader = rows_of(r, "leader");
  const auto& f2 = rows_of(r, "f2");
  EXPECT_EQ(leader[8099].stale_action, "waiting");  // 40.495 s
  EXPECT_EQ(leader[8100].stale_action, "fresh");    // paged at 40.5 s
  EXPECT_EQ(f2[8199].stale_action, "waiting");
  EXPECT_EQ(f2[8200].stale_action, "fresh");  // at 41 s
  EXPECT_EQ(f2[8150].twist, Twist{});         // it stands still until then
  // Robots not yet paged do not make the new master silent.
  EXPECT_EQ(r.summary.extra["leadership"]["handovers"].size(), 1u);
  const double paged =
      r.summary.extra["leadership"]["handovers"][0]["formation_error"]["after"]["max"]
          .get<double>();
  const double instant =
      at_once.summary.extra["leadership"]["handovers"][0]["formation_error"]["after"]["max"]
          .get<double>();
  EXPECT_GT(paged, 10.0 * instant);
  EXPECT_LT(*f2.back().formation_error, 1e-3);
}

TEST(Leadership, ANewMasterThatWaitsForItsRobotsKeepsTheFormationTogether) {
  json j = change_only(60.0);
  j["leadership"]["page_time"] = 0.64;
  const SimulationResult off = simulate(scenario_from_json(j));
  j["leadership"]["wait_for_robots"] = true;
  const SimulationResult r = simulate(scenario_from_json(j));
  const auto& f1 = rows_of(r, "f1");
  // Two robots to page: f1 stands still until 41.28 s, then goes on from
  // where the mission was at 40 s (its reference delayed by 1.28 s).
  EXPECT_EQ(f1[8255].twist, Twist{});
  EXPECT_NE(f1[8256].twist, Twist{});
  const Point x_d = eight_trajectory().at(40.0).p;
  EXPECT_NEAR(f1[8256].ref->x - f1[8000].pose.x, x_d.x - rows_of(r, "leader")[8000].pose.x, 1e-9);
  EXPECT_NEAR(f1[8256].ref->y - f1[8000].pose.y, x_d.y - rows_of(r, "leader")[8000].pose.y, 1e-9);
  auto after = [](const SimulationResult& run) {
    return run.summary.extra["leadership"]["handovers"][0]["formation_error"]["after"]["max"]
        .get<double>();
  };
  EXPECT_LT(after(r), 0.01);
  EXPECT_GT(after(off), 1.0);
}

TEST(Leadership, ALineThatNeverActsMovesTheRobotsAsTodayToTheBit) {
  json j = example();
  const Scenario plain = [&] {
    json p = j;
    p.erase("leadership");
    return scenario_from_json(p);
  }();
  j["leadership"] = {{"succession", {"f1"}}};
  const SimulationResult today = simulate(plain);
  const SimulationResult r = simulate(scenario_from_json(j));
  ASSERT_EQ(today.robots.size(), r.robots.size());
  for (std::size_t i = 0; i < r.robots.size(); ++i) {
    ASSERT_EQ(today.robots[i].rows.size(), r.robots[i].rows.size());
    for (std::size_t k = 0; k < r.robots[i].rows.size(); ++k) {
      TraceRow row = r.robots[i].rows[k];
      EXPECT_EQ(row.master, "leader");
      row.master.clear();
      if (i > 0) {
        EXPECT_EQ(row.stale_action, "fresh");
        row.stale_action.clear();
        row.data_age.reset();
      }
      ASSERT_EQ(row, today.robots[i].rows[k]) << i << " " << k;
    }
  }
}

TEST(Leadership, AnSscFollowerOfBothMastersKeepsTheOldOneOrFollowsTheNewOneBySbc) {
  std::ifstream in(std::string(PICONET_SCENARIO_DIR) + "/paper/fig12_ssc_eq44.json");
  json j = json::parse(in);
  j["duration"] = 120;
  j["leadership"] = {{"succession", {"f1"}}, {"changes", {{{"t", 50}}}}};
  {
    const SimulationResult r = simulate(scenario_from_json(j));
    EXPECT_LT(*rows_of(r, "f2").back().formation_error, 1e-3);
    EXPECT_TRUE(rows_of(r, "f2").back().sep_2.has_value());  // still SSC on (leader, f1)
  }
  j["leadership"]["old_master"] = "stop";
  const SimulationResult r = simulate(scenario_from_json(j));
  EXPECT_LT(*rows_of(r, "f2").back().formation_error, 1e-3);
  EXPECT_FALSE(rows_of(r, "f2").back().sep_2.has_value());  // SBC on f1
}

TEST(Leadership, ARemapGivesRobotsTheirLawsUnderTheNewMaster) {
  json j = change_only(120.0);
  j["leadership"]["succession"] = {{{"robot", "f1"},
                                    {"remap",
                                     {{"f2",
                                       {{"controller",
                                         {{"type", "sbc"},
                                          {"leader", "leader"},
                                          {"target", {{"l_d", 3}, {"phi_d", "pi"}}}}}}}}}}};
  const SimulationResult r = simulate(scenario_from_json(j));
  const auto& f2 = rows_of(r, "f2");
  EXPECT_LT(*f2.back().formation_error, 1e-3);
  EXPECT_NEAR(*f2.back().sep_1, 3.0, 1e-3);  // behind the old leader, which follows f1
  // The same remap with the old leader stopping names a robot that is out.
  j["leadership"]["old_master"] = "stop";
  try {
    simulate(scenario_from_json(j));
    ADD_FAILURE() << "no error";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.path(), "leadership.succession[0]");
    EXPECT_NE(std::string(e.what()).find("f2 would follow leader, which is not in the formation"),
              std::string::npos)
        << e.what();
  }
}

TEST(Leadership, NextInLineSkipsRobotsThatAreOut) {
  const Scenario s = scenario_from_json(example());
  const LeadershipSpec& spec = *s.leadership;
  EXPECT_EQ(leadership::next_in_line(spec, "leader", "", {"leader", "f1", "f2"}), 0u);
  EXPECT_EQ(leadership::next_in_line(spec, "leader", "", {"leader", "f2"}), 1u);
  EXPECT_EQ(leadership::next_in_line(spec, "f1", "", {"leader", "f1", "f2"}), 1u);
  EXPECT_EQ(leadership::next_in_line(spec, "leader", "f1", {"leader", "f2"}), 1u);
  EXPECT_EQ(leadership::next_in_line(spec, "f2", "", {"leader", "f1", "f2"}), std::nullopt);
  EXPECT_EQ(leadership::next_in_line(spec, "leader", "", {"leader"}), std::nullopt);
}

TEST(Leadership, ChangesAndLossesFallOnTheFirstStepAtOrAfterTheirTime) {
  json j = change_only(60.0);
  j["leadership"]["changes"] = {{{"t", 40.0025}, {"to", "f1"}}};
  const SimulationResult r = simulate(scenario_from_json(j));
  EXPECT_EQ(rows_of(r, "leader")[8000].master, "leader");
  EXPECT_EQ(rows_of(r, "leader")[8001].master, "f1");
}

TEST(Leadership, TheLeaderInTheLineTakesTheRoleBack) {
  json j = change_only(150.0);
  j["leadership"]["succession"] = {"f1", "leader"};
  j["leadership"]["changes"] = {{{"t", 40}, {"to", "f1"}}, {{"t", 80}}};
  const SimulationResult r = simulate(scenario_from_json(j));
  const json& h = r.summary.extra["leadership"]["handovers"];
  ASSERT_EQ(h.size(), 2u);
  EXPECT_EQ(h[1]["from"], "f1");
  EXPECT_EQ(h[1]["to"], "leader");  // the next in line after f1
  const auto& leader = rows_of(r, "leader");
  EXPECT_EQ(leader.back().master, "leader");
  EXPECT_LT(*leader.back().position_error, 1e-3);
  EXPECT_LT(*rows_of(r, "f1").back().formation_error, 1e-3);  // f1 follows it again
}

TEST(Leadership, AChangeAtTheStartOrWhileTheMasterIsLostIsHandledAtItsStep) {
  json j = change_only(20.0);
  j["leadership"]["changes"] = {{{"t", 0}, {"to", "f1"}}, {{"t", 10.2}, {"to", "f2"}}};
  j["leadership"]["losses"] = {{{"t", 10}}};
  const SimulationResult r = simulate(scenario_from_json(j));
  const json& l = r.summary.extra["leadership"];
  EXPECT_EQ(l["masters"][0]["steps"], 0);  // the leader never leads a step
  EXPECT_EQ(rows_of(r, "leader")[0].master, "f1");
  // f1 is lost at 10 s; the change at 10.2 s falls in the gap and is skipped;
  // f2 takes over as the next in line after the silence.
  ASSERT_EQ(l["skipped_changes"].size(), 1u);
  EXPECT_EQ(l["skipped_changes"][0]["why"], "the master is lost");
  ASSERT_EQ(l["handovers"].size(), 2u);
  EXPECT_EQ(l["handovers"][1]["to"], "f2");
  EXPECT_EQ(l["handovers"][1]["why"], "lost");
}

TEST(Leadership, AChangeToTheMasterItselfIsSkipped) {
  json j = change_only(50.0);
  j["leadership"]["changes"] = {{{"t", 10}, {"to", "f1"}}, {{"t", 20}, {"to", "f1"}}};
  const SimulationResult r = simulate(scenario_from_json(j));
  const json& l = r.summary.extra["leadership"];
  EXPECT_EQ(l["handovers"].size(), 1u);
  ASSERT_EQ(l["skipped_changes"].size(), 1u);
  EXPECT_EQ(l["skipped_changes"][0]["why"], "already the master");
  EXPECT_EQ(rows_of(r, "f2").back().master, "f1");
}

TEST(Leadership, APostureTaskIsTakenOverWithItsGoalShifted) {
  std::ifstream in(std::string(PICONET_SCENARIO_DIR) + "/paper/fig20_sbc_posture.json");
  json j = json::parse(in);
  j["leadership"] = {{"succession", {"f1"}}, {"changes", {{{"t", 5}}}}};
  const SimulationResult r = simulate(scenario_from_json(j));
  const auto& f1 = rows_of(r, "f1");
  const auto& leader = rows_of(r, "leader");
  // The goal (0, 0) moved by f1's offset from the leader at 5 s.
  ASSERT_TRUE(f1.back().ref.has_value());
  EXPECT_NEAR(f1.back().ref->x, f1[500].pose.x - leader[500].pose.x, 1e-12);
  EXPECT_NEAR(f1.back().ref->y, f1[500].pose.y - leader[500].pose.y, 1e-12);
  EXPECT_LT(*f1.back().position_error, 0.01);
  EXPECT_LT(*leader.back().formation_error, 0.05);
}

TEST(Leadership, RandomLinesChangesAndLossesOnTheDeepFormationKeepTheRunWhole) {
  // Seeded random cases on the seven-follower, three-level formation (SBC
  // and SSC on followers of followers): a random line, changes and losses,
  // options and link. Each run must have every row of every robot, name
  // a master the handovers explain, keep a lost robot still, and give the
  // master's rows a reference and the followers' a formation error.
  std::ifstream in(std::string(PICONET_SCENARIO_DIR) + "/integration/deep_formation.json");
  const json deep = json::parse(in);
  std::vector<std::string> robots{"leader"};
  for (const auto& f : deep["followers"]) robots.push_back(f["name"].get<std::string>());
  std::mt19937_64 rng(14);
  const int count = test::cases(12);
  std::map<std::string, int> whys;  // over all cases: the test reaches every kind
  for (int c = 0; c < count; ++c) {
    json j = deep;
    j["duration"] = 20;
    std::vector<std::string> line(robots.begin() + 1, robots.end());
    std::shuffle(line.begin(), line.end(), rng);
    line.resize(2 + rng() % 4);
    if (rng() % 3 == 0) line.push_back("leader");
    json changes = json::array();
    json losses = json::array();
    std::uniform_real_distribution<double> when(0.0, 20.0);
    std::vector<double> tc(rng() % 4), tl(rng() % 3);
    for (auto& t : tc) t = std::round(when(rng) * 100.0) / 100.0;
    for (auto& t : tl) t = std::round(when(rng) * 100.0) / 100.0 + 0.005;
    std::sort(tc.begin(), tc.end());
    tc.erase(std::unique(tc.begin(), tc.end()), tc.end());
    std::sort(tl.begin(), tl.end());
    tl.erase(std::unique(tl.begin(), tl.end()), tl.end());
    for (const double t : tc) {
      json e = {{"t", t}};
      if (rng() % 2 == 0) e["to"] = line[rng() % line.size()];
      changes.push_back(e);
    }
    for (const double t : tl) losses.push_back({{"t", t}});
    j["leadership"] = {{"succession", line},
                       {"changes", changes},
                       {"losses", losses},
                       {"lost_after", 0.1 + 0.1 * static_cast<double>(rng() % 5)},
                       {"old_master", rng() % 2 ? "follow" : "stop"},
                       {"keep", rng() % 2 ? "geometry" : "targets"},
                       {"reference", rng() % 2 ? "shifted" : "same"},
                       {"page_time", rng() % 3 == 0 ? 0.05 : 0.0}};
    const unsigned link = rng() % 3;
    if (link == 1) {
      j["link"] = {{"model", "faults"},
                   {"seed", c},
                   {"loss_down", 0.05},
                   {"delay", 0.01},
                   {"disconnects", {{{"from", 8}, {"to", 9}}}}};
    } else if (link == 2) {
      j["link"] = {{"model", "bluetooth-br"}, {"seed", c}, {"packet_error_rate", 0.05}};
    }
    SCOPED_TRACE(j["leadership"].dump() + " link " + std::to_string(link));
    const SimulationResult r = simulate(scenario_from_json(j));
    const json& l = r.summary.extra["leadership"];
    ASSERT_EQ(r.robots.size(), robots.size());
    std::set<std::string> masters_named;
    for (const auto& run : r.robots) {
      ASSERT_EQ(run.rows.size(), 2001u) << run.name;
      for (std::size_t k = 0; k < run.rows.size(); ++k) {
        const TraceRow& row = run.rows[k];
        ASSERT_EQ(row.k, static_cast<long>(k));
        ASSERT_FALSE(row.master.empty());
        masters_named.insert(row.master);
        if (row.master == run.name) {
          ASSERT_TRUE(row.ref && row.position_error) << run.name << " " << k;
          ASSERT_FALSE(row.formation_error.has_value()) << run.name << " " << k;
        }
        ASSERT_TRUE(std::isfinite(row.pose.x) && std::isfinite(row.pose.y)) << run.name << k;
      }
    }
    // Every master named in the rows led a period; every handover with a
    // successor starts one.
    std::set<std::string> periods;
    for (const auto& m : l["masters"]) periods.insert(m["robot"].get<std::string>());
    for (const auto& m : masters_named) {
      if (m != "-") {
        EXPECT_EQ(periods.count(m), 1u) << m;
      }
    }
    std::size_t successors = 0;
    for (const auto& h : l["handovers"]) {
      successors += h["to"].is_null() ? 0 : 1;
      ++whys[h["why"].get<std::string>() + (h["to"].is_null() ? " to none" : "")];
    }
    EXPECT_EQ(l["masters"].size(), 1 + successors);
    // A master that was lost stands still from the handover that replaced it on.
    for (const auto& h : l["handovers"]) {
      if (h["why"] == "scheduled" || h["to"].is_null()) continue;
      const auto& rows = rows_of(r, h["from"].get<std::string>());
      const auto from = static_cast<std::size_t>(h["k"].get<long>());
      for (std::size_t k = from; k < rows.size(); ++k) {
        ASSERT_EQ(rows[k].pose, rows[from].pose) << h.dump() << " " << k;
      }
    }
  }
  for (const char* why : {"scheduled", "lost", "silent"}) {
    EXPECT_GT(whys[why], 0) << why;
  }
}

TEST(Leadership, EveryRuleNamesItsPath) {
  const json base = example();
  struct Case {
    std::string what;
    json leadership;
    std::string error;
  };
  const std::vector<Case> cases = {
      {"no line",
       {{"succession", json::array()}},
       "leadership.succession = []: must be a non-empty array"},
      {"unknown robot",
       {{"succession", {"f9"}}},
       "leadership.succession[0] = \"f9\": no such robot"},
      {"twice",
       {{"succession", {"f1", "f1"}}},
       "leadership.succession[1] = \"f1\": already in the line (leadership.succession[0])"},
      {"unknown field",
       {{"succession", {"f1"}}, {"when", 3}},
       "leadership.when = 3: unknown field"},
      {"entry field",
       {{"succession", {{{"robot", "f1"}, {"x", 1}}}}},
       "leadership.succession[0].x = 1: unknown field"},
      {"change to",
       {{"succession", {"f1"}}, {"changes", {{{"t", 1}, {"to", "f2"}}}}},
       "leadership.changes[0].to = \"f2\": not in leadership.succession"},
      {"change order",
       {{"succession", {"f1"}}, {"changes", {{{"t", 5}}, {{"t", 5}}}}},
       "leadership.changes[1].t = 5: must be after the previous entry's t (5 s)"},
      {"change late",
       {{"succession", {"f1"}}, {"changes", {{{"t", 500}}}}},
       "leadership.changes[0].t = 500: must be <= duration (120 s)"},
      {"change t",
       {{"succession", {"f1"}}, {"changes", {{{"to", "f1"}}}}},
       "leadership.changes[0].t: required field missing"},
      {"loss negative",
       {{"succession", {"f1"}}, {"losses", {{{"t", -1}}}}},
       "leadership.losses[0].t = -1: must be >= 0"},
      {"lost_after",
       {{"succession", {"f1"}}, {"lost_after", 0}},
       "leadership.lost_after = 0: must be > 0"},
      {"old_master",
       {{"succession", {"f1"}}, {"old_master", "flee"}},
       "leadership.old_master = \"flee\": must be one of"},
      {"reference",
       {{"succession", {"f1"}}, {"reference", "new"}},
       "leadership.reference = \"new\": must be one of"},
      {"keep",
       {{"succession", {"f1"}}, {"keep", "all"}},
       "leadership.keep = \"all\": must be one of"},
      {"wait_for_robots",
       {{"succession", {"f1"}}, {"wait_for_robots", 1}},
       "leadership.wait_for_robots = 1: must be true or false"},
      {"page_time",
       {{"succession", {"f1"}}, {"page_time", -1}},
       "leadership.page_time = -1: must be >= 0 and <= 86400 (s)"},
      {"report_window",
       {{"succession", {"f1"}}, {"report_window", -2}},
       "leadership.report_window = -2: must be > 0"},
      {"remap itself",
       {{"succession",
         {{{"robot", "f1"},
           {"remap", {{"f1", {{"controller", {{"type", "sbc"}, {"leader", "f2"}}}}}}}}}}},
       "leadership.succession[0].remap.f1 = \"f1\": the new master follows no one"},
      {"remap unknown",
       {{"succession",
         {{{"robot", "f1"},
           {"remap", {{"f7", {{"controller", {{"type", "sbc"}, {"leader", "f2"}}}}}}}}}}},
       "leadership.succession[0].remap.f7 = \"f7\": no such robot"},
      {"remap leader",
       {{"succession",
         {{{"robot", "f1"},
           {"remap", {{"f2", {{"controller", {{"type", "sbc"}, {"leader", "f8"}}}}}}}}}}},
       "leadership.succession[0].remap.f2.controller.leader = \"f8\": no such robot"},
      {"remap gains",
       {{"succession",
         {{{"robot", "f1"},
           {"remap",
            {{"f2",
              {{"controller",
                {{"type", "sbc"}, {"leader", "f1"}, {"gains", {{"k_1", -2}}}}}}}}}}}}},
       "leadership.succession[0].remap.f2.controller.gains.k_1 = -2: must be > 0"},
      {"entry link",
       {{"succession", {{{"robot", "f1"}, {"link", {{"model", "radio"}}}}}}},
       "leadership.succession[0].link.model = \"radio\": must be one of"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.what);
    json j = base;
    j["leadership"] = c.leadership;
    const std::string error = test::scenario_error(j);
    EXPECT_EQ(error.rfind(c.error, 0), 0u) << error;
  }
  json j = base;
  j["followers"][1]["sensing"] = {{"mode", "observed"}};
  EXPECT_EQ(test::scenario_error(j).rfind(
                "followers[1].sensing.mode = \"observed\": a run with leadership", 0),
            0u)
      << test::scenario_error(j);
}

}  // namespace
}  // namespace piconet
