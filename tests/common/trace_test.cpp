#include "common/trace.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <sstream>

#include <gtest/gtest.h>
#include <unistd.h>

#include "common/trace_stream.hpp"

namespace piconet {
namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> fields(1);
  for (const char c : line) {
    if (c == ',') {
      fields.emplace_back();
    } else {
      fields.back() += c;
    }
  }
  return fields;
}

double parse(const std::string& text) {
  double v = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  EXPECT_EQ(ec, std::errc());
  EXPECT_EQ(end, text.data() + text.size());
  return v;
}

TEST(Trace, HeaderIsTheFixedSchema) {
  EXPECT_EQ(trace_header(),
            "k,t,x,y,theta,v,omega,xi,ref_x,ref_y,position_error,formation_error,sep_1,bearing_1,"
            "sep_2,bearing_2,v_cmd,omega_cmd");
}

TEST(Trace, NumbersAreShortestRoundTrip) {
  EXPECT_EQ(format_number(0.1), "0.1");
  EXPECT_EQ(format_number(-2.0), "-2");
  EXPECT_EQ(format_number(1e-300), "1e-300");
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> uniform(-1e3, 1e3);
  for (int i = 0; i < 2000; ++i) {
    const double x = uniform(rng) * std::pow(10.0, static_cast<int>(rng() % 20) - 10);
    EXPECT_EQ(parse(format_number(x)), x);  // bit for bit
  }
}

TEST(Trace, RowFieldsRoundTripAndEmptyWhereAbsent) {
  TraceRow leader;
  leader.k = 7;
  leader.t = 0.07;
  leader.pose = {1.0 / 3.0, -2.5, 0.1};
  leader.twist = {0.5, -1e-17};
  leader.ref = Point{1.0, 2.0};
  leader.position_error = 0.25;
  const auto f = split(format_trace_row(leader));
  ASSERT_EQ(f.size(), 18u);
  EXPECT_EQ(f[0], "7");
  EXPECT_EQ(parse(f[2]), 1.0 / 3.0);
  EXPECT_EQ(parse(f[6]), -1e-17);
  EXPECT_EQ(f[7], "");  // xi
  EXPECT_EQ(parse(f[8]), 1.0);
  EXPECT_EQ(parse(f[10]), 0.25);
  for (int i = 11; i < 18; ++i) EXPECT_EQ(f[i], "") << i;

  TraceRow follower = leader;
  follower.xi = 0.125;
  follower.formation_error = 1e-9;
  follower.sep_1 = 2.0;
  follower.bearing_1 = std::acos(-1.0) / 3.0;
  follower.sep_2 = 2.5;
  follower.bearing_2 = -0.5;
  follower.commanded = Twist{2.5, -1.0 / 3.0};
  const auto g = split(format_trace_row(follower));
  ASSERT_EQ(g.size(), 18u);
  EXPECT_EQ(parse(g[7]), 0.125);
  EXPECT_EQ(parse(g[11]), 1e-9);
  EXPECT_EQ(parse(g[13]), std::acos(-1.0) / 3.0);
  EXPECT_EQ(parse(g[15]), -0.5);
  EXPECT_EQ(parse(g[16]), 2.5);
  EXPECT_EQ(parse(g[17]), -1.0 / 3.0);

  std::ostringstream out;
  const std::vector<TraceRow> rows = {leader, follower};
  write_trace(out, rows);
  EXPECT_EQ(out.str(), trace_header() + "\n" + format_trace_row(leader) + "\n" +
                           format_trace_row(follower) + "\n");
}

TEST(Trace, ARowWithAMasterHasTheLinkColumnsThenTheMaster) {
  TraceRow master;
  master.k = 3;
  master.t = 0.03;
  master.ref = Point{1.0, 2.0};
  master.position_error = 0.5;
  master.master = "f1";
  const auto f = split(format_trace_row(master));
  ASSERT_EQ(f.size(), 21u);
  EXPECT_EQ(f[18], "");  // data_age: a master's row has none
  EXPECT_EQ(f[19], "");  // stale_action
  EXPECT_EQ(f[20], "f1");
  TraceRow follower = master;
  follower.data_age = 0.25;
  follower.stale_action = "brake";
  follower.master = "-";
  const auto g = split(format_trace_row(follower));
  ASSERT_EQ(g.size(), 21u);
  EXPECT_EQ(parse(g[18]), 0.25);
  EXPECT_EQ(g[19], "brake");
  EXPECT_EQ(g[20], "-");
  std::ostringstream out;
  const std::vector<TraceRow> rows = {master, follower};
  write_trace(out, rows);
  EXPECT_EQ(out.str(), trace_header_with_master() + "\n" + format_trace_row(master) + "\n" +
                           format_trace_row(follower) + "\n");
  EXPECT_EQ(trace_header_with_master(), trace_header_with_link() + ",master");
}

TEST(Trace, SummaryStatisticsAndJson) {
  std::vector<TraceRow> rows(4);
  const double errors[] = {1.0, 2.0, 3.0, 6.0};
  for (int i = 0; i < 4; ++i) {
    rows[i].k = i;
    rows[i].position_error = errors[i];
    rows[i].formation_error = errors[i] / 2;
  }
  const RobotSummary r = summarize_robot("f1", "sbc", rows);
  EXPECT_NEAR(r.position_error.mean, 3.0, 1e-15);
  EXPECT_NEAR(r.position_error.var, (4.0 + 1.0 + 0.0 + 9.0) / 4.0, 1e-14);  // population
  EXPECT_NEAR(r.position_error.std, std::sqrt(3.5), 1e-14);
  EXPECT_NEAR(r.position_error.max, 6.0, 0.0);
  EXPECT_NEAR(r.position_error.final, 6.0, 0.0);
  ASSERT_TRUE(r.formation_error.has_value());
  EXPECT_NEAR(r.formation_error->mean, 1.5, 1e-15);

  RunSummary s;
  s.scenario = "x";
  s.dt = 0.01;
  s.duration = 1.0;
  s.steps = 100;
  s.robots = {summarize_robot("leader", "polar", rows), r};
  s.robots[0].formation_error.reset();
  CollisionLog log;
  log.add(3, 0.03, "leader", "f1", 1.5, 2.0);
  s.collisions = log.records();
  s.extra["realtime"] = {{"deadline_misses", 0}};
  const auto j = summary_to_json(s);
  EXPECT_EQ(j["scenario"], "x");
  EXPECT_EQ(j["steps"], 100);
  EXPECT_EQ(j["clock"], "lockstep");
  EXPECT_EQ(j["robots"]["leader"]["controller"], "polar");
  EXPECT_FALSE(j["robots"]["leader"].contains("formation_error"));
  EXPECT_NEAR(j["robots"]["f1"]["position_error"]["var"].get<double>(), 3.5, 1e-14);
  for (const char* key : {"mean", "std", "var", "max", "final"}) {
    EXPECT_TRUE(j["robots"]["f1"]["formation_error"].contains(key)) << key;
  }
  EXPECT_EQ(j["collision_count"], 1);
  EXPECT_EQ(j["collisions"][0]["robots"], nlohmann::json::array({"leader", "f1"}));
  EXPECT_NEAR(j["collisions"][0]["by"].get<double>(), 0.5, 0.0);
  EXPECT_EQ(j["realtime"]["deadline_misses"], 0);

  const std::string table = error_table(s);
  EXPECT_NE(table.find("leader"), std::string::npos);
  EXPECT_NE(table.find("sbc"), std::string::npos);
  EXPECT_NE(table.find("formation"), std::string::npos);
}

TEST(Trace, CollisionLogGroupsConsecutiveStepsAndKeepsTheDeepest) {
  CollisionLog log;
  log.add(10, 0.1, "leader", "f1", 1.9, 2.0);
  log.add(10, 0.1, "leader", "f2", 1.95, 2.0);
  log.add(11, 0.11, "leader", "f1", 1.7, 2.0);
  log.add(12, 0.12, "leader", "f1", 1.8, 2.0);
  log.add(20, 0.2, "leader", "f1", 1.99, 2.0);  // a gap: a new episode
  ASSERT_EQ(log.records().size(), 3u);
  const CollisionRecord& first = log.records()[0];
  EXPECT_EQ(first.steps, 3);
  EXPECT_EQ(first.k, 11);
  EXPECT_NEAR(first.l, 1.7, 0.0);
  EXPECT_NEAR(first.by, 2.0 - 1.7, 0.0);
  EXPECT_NEAR(first.from, 0.1, 0.0);
  EXPECT_NEAR(first.to, 0.12, 0.0);
  EXPECT_EQ(log.records()[1].robot_b, "f2");
  EXPECT_EQ(log.records()[2].steps, 1);
  EXPECT_EQ(log.steps(), 5);
}

TEST(Trace, WritesARunDirectory) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("piconet_trace_test_" + std::to_string(::getpid())) / "run";
  std::filesystem::remove_all(dir.parent_path());
  std::vector<TraceRow> rows(2);
  rows[1].k = 1;
  const std::vector<RobotTrace> traces = {{"leader", rows}};
  RunSummary s;
  s.scenario = "w";
  write_run_directory(dir, traces, s);
  std::ifstream csv(dir / "trace_leader.csv");
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, trace_header());
  int count = 0;
  while (std::getline(csv, line)) ++count;
  EXPECT_EQ(count, 2);
  std::ifstream summary(dir / "summary.json");
  EXPECT_EQ(nlohmann::json::parse(summary)["scenario"], "w");
  std::filesystem::remove_all(dir.parent_path());
}

std::string file_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A lockstep leader holds its rows and writes them once the next step is
// sent: the files are byte for byte those written row by row.
TEST(Trace, HeldRowsAreWrittenAtCatchUpInTheOrderRecorded) {
  const auto root =
      std::filesystem::temp_directory_path() / ("piconet_held_rows_" + std::to_string(::getpid()));
  std::filesystem::remove_all(root);
  const std::vector<std::string> names = {"leader", "f1"};
  std::vector<TraceRow> rows;
  for (long k = 0; k < 3000; ++k) {  // more than a 64 KiB buffer of lines
    TraceRow r;
    r.k = k;
    r.t = 0.01 * static_cast<double>(k);
    r.pose = Pose{std::sin(r.t) * 8.0, std::cos(r.t) / 3.0, r.t * 0.7};
    r.position_error = 1e-3 / (1.0 + static_cast<double>(k));
    rows.push_back(r);
  }
  const auto write = [&](const std::filesystem::path& dir, bool hold) {
    std::filesystem::create_directories(dir);
    TraceFiles files(dir, names);
    files.hold_rows(hold);
    for (std::size_t i = 0; i < rows.size(); ++i) {
      files.row(0, rows[i]);
      files.row(1, rows[rows.size() - 1 - i]);
      if (hold && i == 10) {
        files.flush();  // a flush writes what is held: the header and 11 rows
        const std::string so_far = file_text(dir / "trace_f1.csv");
        EXPECT_EQ(std::count(so_far.begin(), so_far.end(), '\n'), 12);
      }
      if (hold && i % 7 == 0) {
        // 2 rows an i since the last catch-up (the flush at i = 10 is one)
        EXPECT_EQ(files.held_rows(), i == 0 ? 2u : i == 14 ? 8u : 14u) << i;
        files.catch_up();
        EXPECT_EQ(files.held_rows(), 0u);
      }
    }
    files.close();  // and so does the close
  };
  write(root / "direct", false);
  {  // a sink nobody asks to catch up holds kMaxHeldRows at most
    std::filesystem::create_directories(root / "bounded");
    TraceFiles files(root / "bounded", names);
    files.hold_rows(true);
    for (std::size_t i = 0; i < TraceFiles::kMaxHeldRows + 5; ++i) files.row(0, rows[i % 10]);
    EXPECT_EQ(files.held_rows(), 5u);
  }  // destroyed without close(): the 5 held rows are written too
  const std::string bounded = file_text(trace_file(root / "bounded", "leader", TraceFormat::kCsv));
  EXPECT_EQ(std::count(bounded.begin(), bounded.end(), '\n'),
            static_cast<long>(TraceFiles::kMaxHeldRows) + 6);
  write(root / "held", true);
  for (const auto& name : names) {
    const std::string direct = file_text(trace_file(root / "direct", name, TraceFormat::kCsv));
    EXPECT_EQ(std::count(direct.begin(), direct.end(), '\n'), 3001) << name;
    EXPECT_EQ(file_text(trace_file(root / "held", name, TraceFormat::kCsv)), direct) << name;
  }
  std::filesystem::remove_all(root);
}

}  // namespace
}  // namespace piconet
