// The merge of a piconet's master periods (leader/leadership_merge.hpp),
// checked against simulate(): simulate()'s run of a scenario with two
// handovers, cut into the period folders its masters would write, merges
// back into simulate()'s traces and summary.json byte for byte; periods that
// do not follow each other, or a trace short of its period, are named.
#include "leader/leadership_merge.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "common/leadership/leadership_run.hpp"
#include "common/scenario_json.hpp"
#include "common/simulate.hpp"
#include "common/trace.hpp"
#include "common/trace_stream.hpp"

namespace piconet::leader {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;

/// Three robots, 400 steps: a change to f1 at 0.5 s (the leader follows f1),
/// f1 lost at 1.2 s, f2 takes over after lost_after.
Scenario three_robots() {
  return scenario_from_json(json::parse(R"({
    "name": "merge", "duration": 2, "dt": 0.005,
    "leader": {"initial_pose": {"x": 0, "y": 0, "theta": 0}, "trajectory": {"type": "eight"},
               "controller": {"type": "dynamic_feedback"}},
    "followers": [
      {"name": "f1", "initial_pose": {"x": -2.25, "y": 2.1650635094610964, "theta": 0},
       "controller": {"type": "sbc", "leader": "leader",
                      "target": {"l_d": 2.5, "phi_d": "2*pi/3", "d": 1}}},
      {"name": "f2", "initial_pose": {"x": -2.25, "y": -2.1650635094610964, "theta": 0},
       "controller": {"type": "sbc", "leader": "leader",
                      "target": {"l_d": 2.5, "phi_d": "-2*pi/3", "d": 1}}}],
    "leadership": {"succession": ["f1", "f2"], "changes": [{"t": 0.5, "to": "f1"}],
                   "losses": [{"t": 1.2}], "lost_after": 0.1}})"));
}

std::string read(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class LeadershipMergeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) /
           ("leadership_merge_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    scenario_ = three_robots();
    result_ = simulate(scenario_);
    write_run_directory(dir_ / "local", result_.traces(), result_.summary);
    // The periods as the masters write them: each in its master_from_<k>/,
    // every robot's rows of its steps, its summary's "leadership" section.
    const json& l = result_.summary.extra.at("leadership");
    long first = 0;
    for (const json& m : l.at("masters")) {
      const long end = first + m.at("steps").get<long>();
      const fs::path period = dir_ / "run" /
                              (m.at("robot").get<std::string>() == "leader"
                                   ? fs::path()
                                   : fs::path("followers") / m.at("robot").get<std::string>()) /
                              ("master_from_" + std::to_string(first));
      fs::create_directories(period);
      for (const auto& robot : result_.robots) {
        std::vector<TraceRow> rows;
        for (const auto& r : robot.rows) {
          if (r.k >= first && r.k < end) rows.push_back(r);
        }
        std::ofstream out(trace_file(period, robot.name, TraceFormat::kCsv));
        write_trace(out, rows);
      }
      json handovers = json::array();
      for (const json& h : l.at("handovers")) {
        if (h.at("k").get<long>() == end) {
          json record = h;
          record.erase("formation_error");
          handovers.push_back(record);
        }
      }
      json collisions = json::array();
      json summary = {{"leadership",
                       {{"period", m},
                        {"first_step", first},
                        {"end_step", end},
                        {"started_by", nullptr},
                        {"handovers", handovers},
                        {"skipped_changes", json::array()}}},
                      {"collisions", collisions},
                      {"network", {{"listen", "tcp://127.0.0.1:1"}}}};
      std::ofstream(period / "summary.json") << summary.dump(2);
      periods_.push_back(period);
      first = end;
    }
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path dir_;
  Scenario scenario_;
  SimulationResult result_;
  std::vector<fs::path> periods_;
};

TEST_F(LeadershipMergeTest, PeriodsMergeIntoSimulatesTracesAndSummary) {
  ASSERT_EQ(periods_.size(), 3u);  // leader, f1, f2
  const json merged = merge_leadership_run(scenario_, dir_ / "run");
  for (const auto& robot : result_.robots) {
    const std::string name = "trace_" + robot.name + ".csv";
    EXPECT_EQ(read(dir_ / "run" / name), read(dir_ / "local" / name)) << name;
  }
  json local = json::parse(read(dir_ / "local" / "summary.json"));
  json run = json::parse(read(dir_ / "run" / "summary.json"));
  ASSERT_TRUE(run.contains("network"));
  EXPECT_EQ(run["network"]["periods"].size(), 3u);
  EXPECT_EQ(run["network"]["periods"][1]["dir"], "followers/f1/master_from_100");
  run.erase("network");
  EXPECT_EQ(run, local);
  EXPECT_EQ(merged["leadership"]["handovers"].size(), 2u);
}

TEST_F(LeadershipMergeTest, AMissingPeriodOrAShortTraceIsNamed) {
  fs::remove_all(periods_[1]);
  try {
    merge_leadership_run(scenario_, dir_ / "run");
    FAIL() << "merged without f1's period";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("leadership.first_step = 261, expected 100"));
  }
  SetUp();
  {
    // f2's period lost its last rows (a master that could not finish).
    const fs::path trace = periods_[2] / "trace_f2.csv";
    std::string text = read(trace);
    text.erase(text.rfind('\n', text.size() - 2) + 1);
    std::ofstream(trace) << text;
  }
  try {
    merge_leadership_run(scenario_, dir_ / "run");
    FAIL() << "merged a short trace";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("trace_f2.csv: 139 rows, expected steps 261 to 400"));
  }
  try {
    merge_leadership_run(scenario_, dir_ / "nowhere");
    FAIL() << "merged a folder that is not there";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("nowhere: cannot be read"));
  }
  fs::create_directories(dir_ / "empty");
  try {
    merge_leadership_run(scenario_, dir_ / "empty");
    FAIL() << "merged nothing";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("no master_from_<k>/summary.json"));
  }
}

}  // namespace
}  // namespace piconet::leader
