// Binary traces (--trace-format binary, common/trace_stream.hpp): NumPy .npy
// records holding the CSV's numbers bit for bit (a run with leadership's
// master column too), readable after a kill, and refused with a clear error
// when the file is not one.
#include <fcntl.h>
#include <unistd.h>

#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/scenario_json.hpp"
#include "common/simulate.hpp"
#include "common/trace.hpp"
#include "common/trace_stream.hpp"

namespace piconet {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;

struct TemporaryDirectory {
  fs::path path;
  explicit TemporaryDirectory(const std::string& name)
      : path(fs::temp_directory_path() /
             ("piconet_trace_binary_" + name + "_" + std::to_string(::getpid()))) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TemporaryDirectory() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

std::string read_bytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const fs::path& file, const std::string& bytes) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

/// deep_links.json (seven followers, three levels, input limits, its faults
/// link with hold / brake / extrapolate) with every sensing mode, 4 s.
Scenario links_and_sensing() {
  std::ifstream in(std::string(PICONET_SCENARIO_DIR) + "/integration/deep_links.json");
  json j = json::parse(in);
  j["duration"] = 4.0;
  const json sensing[] = {{{"mode", "observed"}},
                          {{"mode", "fused"}, {"rate_hz", 20}, {"heading_sigma", 0.05}},
                          {{"mode", "observed"}, {"seed", 9}},
                          {{"mode", "communicated"}},
                          {{"mode", "fused"}},
                          {{"mode", "observed"}, {"rate_hz", 50}, {"range_sigma", 0.05}},
                          {{"mode", "fused"}, {"seed", 2}}};
  for (std::size_t i = 0; i < j["followers"].size() && i < 7; ++i) {
    j["followers"][i]["sensing"] = sensing[i];
  }
  return scenario_from_json(j);
}

/// One CSV line's fields as doubles: NaN for an empty field (the binary
/// trace's "does not apply"); the last field as text when `text_last`.
std::vector<double> csv_numbers(const std::string& line, bool text_last, std::string* last) {
  std::vector<std::string> fields(1);
  for (const char c : line) {
    if (c == ',') {
      fields.emplace_back();
    } else {
      fields.back() += c;
    }
  }
  if (text_last) {
    *last = fields.back();
    fields.pop_back();
  }
  std::vector<double> out;
  for (const auto& f : fields) {
    if (f.empty()) {
      out.push_back(std::numeric_limits<double>::quiet_NaN());
      continue;
    }
    double v = 0.0;
    const auto [end, ec] = std::from_chars(f.data(), f.data() + f.size(), v);
    EXPECT_EQ(ec, std::errc()) << f;
    EXPECT_EQ(end, f.data() + f.size()) << f;
    out.push_back(v);
  }
  return out;
}

std::string error_of(const fs::path& file) {
  try {
    read_binary_trace(file);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(BinaryTrace, FormatNamesAndFiles) {
  EXPECT_EQ(parse_trace_format("csv"), TraceFormat::kCsv);
  EXPECT_EQ(parse_trace_format("binary"), TraceFormat::kBinary);
  EXPECT_EQ(parse_trace_format("npy"), std::nullopt);
  EXPECT_STREQ(trace_format_name(TraceFormat::kBinary), "binary");
  EXPECT_EQ(trace_file("d", "f1", TraceFormat::kBinary), fs::path("d/trace_f1.npy"));
  EXPECT_EQ(trace_file("d", "f1", TraceFormat::kCsv), fs::path("d/trace_f1.csv"));
}

TEST(BinaryTrace, HeaderIsNpyVersionOneAlignedAndOfFixedLength) {
  for (const bool link : {false, true}) {
    const std::string h0 = binary_trace_header(link, 0);
    const std::string h = binary_trace_header(link, 123456789);
    ASSERT_EQ(h0.size(), h.size());
    EXPECT_EQ(h.size() % 64, 0u);
    EXPECT_EQ(h.substr(0, 8), std::string("\x93NUMPY\x01\x00", 8));
    EXPECT_EQ(static_cast<std::size_t>(static_cast<unsigned char>(h[8]) |
                                       (static_cast<unsigned char>(h[9]) << 8)),
              h.size() - 10);
    EXPECT_EQ(h.back(), '\n');
    EXPECT_THAT(h, HasSubstr("'fortran_order': False, 'shape': (123456789,), }"));
    EXPECT_THAT(h, HasSubstr("{'descr': [('k', '<i8'), ('t', '<f8'), ('x', '<f8')"));
    EXPECT_EQ(h.find("stale_action', '|S11')") != std::string::npos, link);
  }
  // With the master field: the same rules, one field more.
  const std::string m0 = binary_trace_header(true, 0, true);
  const std::string m = binary_trace_header(true, 123456789, true);
  ASSERT_EQ(m0.size(), m.size());
  EXPECT_EQ(m.size() % 64, 0u);
  EXPECT_THAT(m, HasSubstr("('stale_action', '|S11'), ('master', '|S32')], 'fortran_order'"));
  // A master trace implies the link columns.
  EXPECT_EQ(binary_trace_header(false, 7, true), binary_trace_header(true, 7, true));
}

// The acceptance test of the format: a run with link models (hold, brake,
// extrapolate, waiting) and sensing followers, written both ways. Every
// number of every CSV line has the same bits as the binary record's, the
// stale_action the same text, and read_binary_trace() gives simulate()'s rows.
TEST(BinaryTrace, HoldsTheCsvsDoublesBitForBit) {
  const Scenario s = links_and_sensing();
  const SimulationResult r = simulate(s);
  const TemporaryDirectory csv("csv"), bin("bin");
  write_run_directory(csv.path, r.traces(), r.summary, TraceFormat::kCsv);
  write_run_directory(bin.path, r.traces(), r.summary, TraceFormat::kBinary);
  EXPECT_EQ(read_bytes(csv.path / "summary.json"), read_bytes(bin.path / "summary.json"));
  std::size_t compared = 0, empty = 0;
  std::set<std::string> actions;
  for (const auto& trace : r.traces()) {
    const BinaryTrace b = read_binary_trace(trace_file(bin.path, trace.name, TraceFormat::kBinary));
    std::ifstream in(trace_file(csv.path, trace.name, TraceFormat::kCsv));
    std::string line;
    std::getline(in, line);
    std::string header;
    for (const auto& c : b.columns) header += (header.empty() ? "" : ",") + c;
    EXPECT_EQ(line, header) << trace.name;
    ASSERT_EQ(b.rows.size(), trace.rows.size()) << trace.name;
    EXPECT_EQ(b.header_rows, trace.rows.size());
    EXPECT_FALSE(b.partial_row);
    // The records' raw bytes, number by number, against the CSV's text.
    const std::string bytes = read_bytes(trace_file(bin.path, trace.name, TraceFormat::kBinary));
    const std::size_t record = 8 + 17 * 8 + (b.link_columns ? 8 + 11 : 0);
    const char* p = bytes.data() + binary_trace_header(b.link_columns, 0).size();
    for (std::size_t i = 0; i < trace.rows.size(); ++i, p += record) {
      ASSERT_TRUE(std::getline(in, line)) << trace.name << " row " << i;
      std::string action;
      const auto numbers = csv_numbers(line, b.link_columns, &action);
      ASSERT_EQ(numbers.size(), 18u + (b.link_columns ? 1 : 0)) << line;
      std::int64_t k = 0;
      std::memcpy(&k, p, 8);
      EXPECT_EQ(static_cast<double>(k), numbers[0]);
      for (std::size_t c = 1; c < numbers.size(); ++c) {
        std::uint64_t bits = 0;
        std::memcpy(&bits, p + 8 * c, 8);
        const double value = std::bit_cast<double>(bits);
        if (std::isnan(numbers[c])) {
          EXPECT_TRUE(std::isnan(value)) << trace.name << " row " << i << " column " << c;
          ++empty;
        } else {
          EXPECT_EQ(bits, std::bit_cast<std::uint64_t>(numbers[c]))
              << trace.name << " row " << i << " column " << b.columns[c];
        }
        ++compared;
      }
      if (b.link_columns) {
        EXPECT_EQ(std::string(p + 8 * 19, strnlen(p + 8 * 19, 11)), action);
        actions.insert(action);
      }
    }
    EXPECT_FALSE(std::getline(in, line)) << trace.name << ": more CSV lines than records";
    EXPECT_EQ(b.rows, std::vector<TraceRow>(trace.rows.begin(), trace.rows.end())) << trace.name;
  }
  EXPECT_GT(compared, 50000u);  // 8 robots x 401 rows x 18 numbers
  EXPECT_GT(empty, 0u);
  // The run exercises the link columns: more than one stale action.
  EXPECT_GE(actions.size(), 3u) << ::testing::PrintToString(actions);
}

TEST(BinaryTrace, StreamedEqualsWrittenAndCountsEveryFlushedRow) {
  const Scenario s = links_and_sensing();
  const SimulationResult r = simulate(s);
  const TemporaryDirectory dir("stream");
  write_run_directory(dir.path, r.traces(), r.summary, TraceFormat::kBinary);
  const auto traces = r.traces();
  const auto& follower = traces[1];
  const fs::path file = dir.path / "streamed.npy";
  {
    TraceStream stream(file, true, TraceFormat::kBinary);
    // Before any row: a valid file of 0 rows.
    EXPECT_EQ(read_binary_trace(file).rows.size(), 0u);
    for (std::size_t i = 0; i < 10; ++i) stream.append(follower.rows[i]);
    stream.flush();
    // Flushed, not closed (a process killed here): all 10, counted.
    const BinaryTrace b = read_binary_trace(file);
    EXPECT_EQ(b.rows.size(), 10u);
    EXPECT_EQ(b.header_rows, 10u);
    for (std::size_t i = 10; i < follower.rows.size(); ++i) stream.append(follower.rows[i]);
  }
  EXPECT_EQ(read_bytes(file),
            read_bytes(trace_file(dir.path, follower.name, TraceFormat::kBinary)));
}

/// handover_three_robots.json shortened to 2 s with its handovers inside:
/// a change to f1 at 0.5 s, f1 lost at 1.2 s and f2 master after
/// lost_after = 0.1 s (no master in between: "-").
Scenario handover_run() {
  json j = json::parse(
      read_bytes(fs::path(PICONET_SCENARIO_DIR) / "examples" / "handover_three_robots.json"));
  j["duration"] = 2.0;
  j["leadership"] = {{"succession", {"f1", "f2"}},
                     {"changes", {{{"t", 0.5}, {"to", "f1"}}}},
                     {"losses", {{{"t", 1.2}}}},
                     {"lost_after", 0.1}};
  return scenario_from_json(j);
}

// A run with leadership: every robot's trace has the link columns and the
// master field ('|S32', the longest robot name), in binary as in CSV. The
// rows read back equal simulate()'s (master and stale_action included), and
// every CSV number has the record's bits.
TEST(BinaryTrace, ARunWithLeadershipHoldsItsMasterColumnBitForBit) {
  const Scenario s = handover_run();
  ASSERT_TRUE(s.leadership);
  const SimulationResult r = simulate(s);
  const TemporaryDirectory csv("leadership_csv"), bin("leadership_bin");
  write_run_directory(csv.path, r.traces(), r.summary, TraceFormat::kCsv);
  write_run_directory(bin.path, r.traces(), r.summary, TraceFormat::kBinary);
  EXPECT_EQ(read_bytes(csv.path / "summary.json"), read_bytes(bin.path / "summary.json"));
  std::set<std::string> masters;
  std::size_t compared = 0, empty_master_links = 0;
  for (const auto& trace : r.traces()) {
    const fs::path file = trace_file(bin.path, trace.name, TraceFormat::kBinary);
    const BinaryTrace b = read_binary_trace(file);
    EXPECT_TRUE(b.master_column) << trace.name;
    EXPECT_TRUE(b.link_columns) << trace.name;
    EXPECT_EQ(b.columns, trace_columns(true, true));
    EXPECT_EQ(b.columns.back(), "master");
    const std::string header = binary_trace_header(true, trace.rows.size(), true);
    EXPECT_THAT(header, HasSubstr("('stale_action', '|S11'), ('master', '|S32')]"));
    ASSERT_EQ(b.rows.size(), trace.rows.size()) << trace.name;
    EXPECT_EQ(b.header_rows, trace.rows.size());
    EXPECT_FALSE(b.partial_row);
    EXPECT_EQ(b.rows, std::vector<TraceRow>(trace.rows.begin(), trace.rows.end())) << trace.name;
    // The raw records against the CSV's lines.
    const std::string bytes = read_bytes(file);
    ASSERT_EQ(bytes.compare(0, header.size(), header), 0) << trace.name;
    const std::size_t record = 8 + 17 * 8 + 8 + 11 + 32;
    ASSERT_EQ(bytes.size(), header.size() + record * trace.rows.size());
    std::ifstream in(trace_file(csv.path, trace.name, TraceFormat::kCsv));
    std::string line;
    std::getline(in, line);
    EXPECT_EQ(line, trace_header_with_master());
    const char* p = bytes.data() + header.size();
    for (std::size_t i = 0; i < trace.rows.size(); ++i, p += record) {
      ASSERT_TRUE(std::getline(in, line)) << trace.name << " row " << i;
      const auto comma = line.rfind(',');
      const std::string master = line.substr(comma + 1);
      std::string action;
      const auto numbers = csv_numbers(line.substr(0, comma), true, &action);
      ASSERT_EQ(numbers.size(), 19u) << line;
      std::int64_t k = 0;
      std::memcpy(&k, p, 8);
      EXPECT_EQ(static_cast<double>(k), numbers[0]);
      for (std::size_t c = 1; c < numbers.size(); ++c, ++compared) {
        std::uint64_t bits = 0;
        std::memcpy(&bits, p + 8 * c, 8);
        if (std::isnan(numbers[c])) {
          EXPECT_TRUE(std::isnan(std::bit_cast<double>(bits))) << trace.name << " row " << i;
        } else {
          EXPECT_EQ(bits, std::bit_cast<std::uint64_t>(numbers[c]))
              << trace.name << " row " << i << " column " << b.columns[c];
        }
      }
      EXPECT_EQ(std::string(p + 8 * 19, strnlen(p + 8 * 19, 11)), action);
      const char* m = p + 8 * 19 + 11;
      EXPECT_EQ(std::string(m, strnlen(m, 32)), master) << trace.name << " row " << i;
      // NUL-padded to the field's width.
      EXPECT_EQ(std::string(m + master.size(), 32 - master.size()),
                std::string(32 - master.size(), '\0'));
      if (master == trace.name) {
        // A master's own rows: its link fields are empty.
        EXPECT_TRUE(std::isnan(numbers[18])) << trace.name << " row " << i;
        EXPECT_EQ(action, "");
        ++empty_master_links;
      }
      masters.insert(master);
    }
    EXPECT_FALSE(std::getline(in, line)) << trace.name << ": more CSV lines than records";
  }
  EXPECT_EQ(compared, 3u * 401 * 18);  // 3 robots x 401 rows x 18 numbers after k
  EXPECT_GT(empty_master_links, 0u);
  // The master moves: the leader, f1, nobody, then f2.
  EXPECT_EQ(masters, (std::set<std::string>{"-", "f1", "f2", "leader"}));

  // Streamed row by row (as a master process writes its period) equals the
  // written file byte for byte; a flushed, unclosed stream is readable.
  const auto traces = r.traces();
  const fs::path streamed = bin.path / "streamed.npy";
  {
    TraceStream stream(streamed, false, TraceFormat::kBinary, true);
    for (std::size_t i = 0; i < 10; ++i) stream.append(traces[1].rows[i]);
    stream.flush();
    const BinaryTrace b = read_binary_trace(streamed);
    EXPECT_TRUE(b.master_column);
    EXPECT_EQ(b.header_rows, 10u);
    for (std::size_t i = 10; i < traces[1].rows.size(); ++i) stream.append(traces[1].rows[i]);
  }
  EXPECT_EQ(read_bytes(streamed),
            read_bytes(trace_file(bin.path, traces[1].name, TraceFormat::kBinary)));
  // TraceFiles (the processes' writer) gives the same files.
  const TemporaryDirectory files("leadership_files");
  {
    std::vector<std::string> names;
    for (const auto& t : traces) names.push_back(t.name);
    TraceFiles sink(files.path, names, false, TraceFormat::kBinary, true);
    for (std::size_t robot = 0; robot < traces.size(); ++robot) {
      for (const auto& row : traces[robot].rows) sink.row(robot, row);
    }
    sink.close();
  }
  for (const auto& t : traces) {
    EXPECT_EQ(read_bytes(trace_file(files.path, t.name, TraceFormat::kBinary)),
              read_bytes(trace_file(bin.path, t.name, TraceFormat::kBinary)))
        << t.name;
  }
}

TEST(BinaryTrace, AMasterLongerThanTheFieldOrEmptyIsRefused) {
  TraceRow row;
  row.master = std::string(kMaxRobotNameBytes, 'm');  // the longest name a scenario allows
  std::string out;
  append_binary_row(out, row, true, true);
  EXPECT_EQ(out.size(), 8u + 17 * 8 + 8 + 11 + 32);
  const TemporaryDirectory dir("long_master");
  const fs::path file = dir.path / "trace_m.npy";
  write_bytes(file, binary_trace_header(true, 1, true) + out);
  EXPECT_EQ(read_binary_trace(file).rows.at(0).master, row.master);
  row.master += "m";
  EXPECT_THROW(append_binary_row(out, row, true, true), std::logic_error);
  row.master.clear();
  EXPECT_THROW(append_binary_row(out, row, true, true), std::logic_error);
  // A record whose master field is all NUL is not a trace's.
  std::string blank = out.substr(0, 8 + 17 * 8 + 8 + 11) + std::string(32, '\0');
  write_bytes(file, binary_trace_header(true, 1, true) + blank);
  EXPECT_EQ(error_of(file), file.string() + ": record 0 (byte offset " +
                                std::to_string(binary_trace_header(true, 0, true).size() + 163) +
                                "): master is empty: it names the master at t_k, or \"-\"");
}

TEST(BinaryTrace, ReaderCutsAPartialLastRecordAndCountsRowsPastTheHeader) {
  const Scenario s = links_and_sensing();
  const SimulationResult r = simulate(s);
  const auto traces = r.traces();
  const auto& rows = traces[2].rows;
  const TemporaryDirectory dir("partial");
  const fs::path file = dir.path / "trace_f2.npy";
  {
    TraceStream stream(file, true, TraceFormat::kBinary);
    for (std::size_t i = 0; i < 5; ++i) stream.append(rows[i]);
  }
  std::string bytes = read_bytes(file);
  // A kill in the middle of a write: 5 rows and part of a sixth.
  std::string sixth;
  append_binary_row(sixth, rows[5], true);
  write_bytes(file, bytes + sixth.substr(0, 70));
  BinaryTrace b = read_binary_trace(file);
  EXPECT_EQ(b.rows.size(), 5u);
  EXPECT_TRUE(b.partial_row);
  EXPECT_EQ(b.rows.back(), rows[4]);
  // A kill between the rows' write and the header's rewrite: the header
  // counts 5, the file holds 6 whole rows; the reader takes all 6.
  write_bytes(file, bytes + sixth);
  b = read_binary_trace(file);
  EXPECT_EQ(b.header_rows, 5u);
  EXPECT_EQ(b.rows.size(), 6u);
  EXPECT_FALSE(b.partial_row);
  EXPECT_EQ(b.rows.back(), rows[5]);
}

TEST(BinaryTrace, BadFilesGetAClearError) {
  const TemporaryDirectory dir("bad");
  const fs::path file = dir.path / "trace_x.npy";
  write_bytes(file, "k,t,x,y\n0,0,0,0\n");
  EXPECT_EQ(error_of(file), file.string() +
                                ": not a binary trace: wrong magic (a .npy file starts with "
                                "\\x93NUMPY)");
  write_bytes(file, "");
  EXPECT_THAT(error_of(file), HasSubstr("wrong magic"));
  const std::string header = binary_trace_header(false, 0);
  write_bytes(file, header.substr(0, 8));
  EXPECT_EQ(error_of(file),
            file.string() + ": truncated header: 8 bytes, the preamble alone is 10");
  write_bytes(file, header.substr(0, 100));
  EXPECT_EQ(error_of(file), file.string() +
                                ": truncated header: 100 bytes, the header says it has " +
                                std::to_string(header.size()));
  std::string v2 = header;
  v2[6] = 2;
  write_bytes(file, v2);
  EXPECT_EQ(error_of(file), file.string() + ": npy version 2.0: binary traces are version 1.0");
  // A valid .npy, but not of a trace's fields.
  std::string other = header;
  other.replace(other.find("('t', '<f8')"), 12, "('T', '<f8')");
  write_bytes(file, other);
  EXPECT_THAT(error_of(file), HasSubstr("header is not a trace's"));
  // The header counts rows the file does not hold.
  write_bytes(file, binary_trace_header(false, 3) + std::string(144 * 2, '\0'));
  EXPECT_EQ(error_of(file),
            file.string() +
                ": the header counts 3 rows, the file holds 2: truncated after it was "
                "written");
  EXPECT_THAT(error_of(dir.path / "missing.npy"), HasSubstr("cannot be read"));
}

TEST(BinaryTrace, AStaleActionLongerThanTheFieldIsRefused) {
  TraceRow row;
  row.stale_action = "extrapolated";
  std::string out;
  EXPECT_THROW(append_binary_row(out, row, true), std::logic_error);
  row.stale_action = "extrapolate";
  append_binary_row(out, row, true);
  EXPECT_EQ(out.size(), 8u + 17 * 8 + 8 + 11);
}

}  // namespace
}  // namespace piconet
