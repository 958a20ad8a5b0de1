#include "leader/leadership_merge.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "common/leadership/leadership_run.hpp"
#include "common/trace.hpp"
#include "common/trace_stream.hpp"

namespace piconet::leader {

namespace {

using nlohmann::json;
namespace fs = std::filesystem;

struct Period {
  fs::path dir;
  json summary;
  long first = 0;
  long end = 0;
  bool killed = false;                      ///< no summary.json: the master was killed
  std::vector<std::vector<TraceRow>> rows;  ///< per robot, in the scenario's order
};

[[noreturn]] void fail(const fs::path& file, const std::string& what) {
  throw std::runtime_error(file.string() + ": " + what);
}

json read_json(const fs::path& file) {
  std::ifstream in(file);
  if (!in) fail(file, "cannot be read");
  try {
    return json::parse(in);
  } catch (const json::exception& e) {
    fail(file, std::string("not JSON: ") + e.what());
  }
}

/// The rows of a trace with the master column, each number read back to
/// the double it was written from (shortest round-trip text).
std::vector<TraceRow> read_master_trace(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) fail(file, "cannot be read");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::size_t at = text.find('\n');
  if (at == std::string::npos || text.compare(0, at, trace_header_with_master()) != 0) {
    fail(file, "line 1: not the header of a trace with the master column");
  }
  std::vector<TraceRow> rows;
  std::vector<std::string_view> fields;
  long number = 1;
  // A last line without its '\n' is a write cut short (a master killed
  // while it wrote): not a row.
  for (std::size_t next; (next = text.find('\n', at + 1)) != std::string::npos; at = next) {
    const std::string_view line(text.data() + at + 1, next - at - 1);
    ++number;
    fields.clear();
    std::string_view rest(line);
    for (;;) {
      const auto comma = rest.find(',');
      fields.push_back(rest.substr(0, comma));
      if (comma == std::string_view::npos) break;
      rest.remove_prefix(comma + 1);
    }
    if (fields.size() != 21) {
      fail(file, "line " + std::to_string(number) + ": " + std::to_string(fields.size()) +
                     " fields, expected 21");
    }
    const auto where = [&](std::size_t i) {
      return "line " + std::to_string(number) + ", field " + std::to_string(i + 1);
    };
    const auto number_at = [&](std::size_t i) -> std::optional<double> {
      const std::string_view f = fields[i];
      if (f.empty()) return std::nullopt;
      double v = 0.0;
      const auto [end, ec] = std::from_chars(f.data(), f.data() + f.size(), v);
      if (ec != std::errc() || end != f.data() + f.size()) {
        fail(file, where(i) + ": not a number: " + std::string(f));
      }
      return v;
    };
    const auto required = [&](std::size_t i) {
      const auto v = number_at(i);
      if (!v) fail(file, where(i) + ": empty");
      return *v;
    };
    TraceRow row;
    const std::string_view k = fields[0];
    const auto [end, ec] = std::from_chars(k.data(), k.data() + k.size(), row.k);
    if (ec != std::errc() || end != k.data() + k.size()) {
      fail(file, where(0) + ": not a step: " + std::string(k));
    }
    row.t = required(1);
    row.pose = {required(2), required(3), required(4)};
    row.twist = {required(5), required(6)};
    row.xi = number_at(7);
    const auto ref_x = number_at(8);
    const auto ref_y = number_at(9);
    if (ref_x.has_value() != ref_y.has_value()) fail(file, where(8) + ": ref_x without ref_y");
    if (ref_x) row.ref = Point{*ref_x, *ref_y};
    row.position_error = number_at(10);
    row.formation_error = number_at(11);
    row.sep_1 = number_at(12);
    row.bearing_1 = number_at(13);
    row.sep_2 = number_at(14);
    row.bearing_2 = number_at(15);
    const auto v_cmd = number_at(16);
    const auto omega_cmd = number_at(17);
    if (v_cmd.has_value() != omega_cmd.has_value()) {
      fail(file, where(16) + ": v_cmd without omega_cmd");
    }
    if (v_cmd) row.commanded = Twist{*v_cmd, *omega_cmd};
    row.data_age = number_at(18);
    row.stale_action = std::string(fields[19]);
    row.master = std::string(fields[20]);
    if (row.master.empty()) fail(file, where(20) + ": no master");
    rows.push_back(std::move(row));
  }
  return rows;
}

/// A period's trace in either format: trace_<name>.npy (--trace-format
/// binary, with the master field) or trace_<name>.csv; `format` is set by
/// the first trace read and every later one must be of it.
std::vector<TraceRow> read_period_trace(const fs::path& dir, const std::string& name,
                                        std::optional<TraceFormat>& format) {
  const fs::path npy = trace_file(dir, name, TraceFormat::kBinary);
  const fs::path csv = trace_file(dir, name, TraceFormat::kCsv);
  const bool binary = fs::exists(npy);
  if (binary && fs::exists(csv))
    fail(dir, "both " + npy.filename().string() + " and " + csv.filename().string() +
                  ": a period is written in one format");
  const TraceFormat here = binary ? TraceFormat::kBinary : TraceFormat::kCsv;
  if (format && *format != here) {
    fail(binary ? npy : csv, std::string("a ") + trace_format_name(here) +
                                 " trace, the periods before are " + trace_format_name(*format));
  }
  format = here;
  if (!binary) return read_master_trace(csv);
  BinaryTrace trace = read_binary_trace(npy);  // throws "PATH: ..." itself
  if (!trace.master_column) fail(npy, "not a trace with the master field");
  return std::move(trace.rows);
}

CollisionRecord collision_of(const json& c, double dt) {
  CollisionRecord r;
  r.t = c.at("t").get<double>();
  r.k = std::lround(r.t / dt);
  r.robot_a = c.at("robots").at(0).get<std::string>();
  r.robot_b = c.at("robots").at(1).get<std::string>();
  r.l = c.at("l").get<double>();
  r.limit = c.at("limit").get<double>();
  r.by = c.at("by").get<double>();
  r.from = c.at("from").get<double>();
  r.to = c.at("to").get<double>();
  r.steps = c.at("steps").get<long>();
  r.last_k = std::lround(r.to / dt);
  return r;
}

}  // namespace

json merge_leadership_run(const Scenario& scenario, const fs::path& run_dir) {
  if (!scenario.leadership) {
    throw std::runtime_error("scenario '" + scenario.name +
                             "' has no leadership: nothing to merge");
  }
  const bool realtime = scenario.clock.mode == ClockSpec::Mode::kRealtime;
  std::vector<std::string> names{scenario.leader.name};
  for (const auto& f : scenario.followers) names.push_back(f.name);
  std::vector<Period> periods;
  std::error_code ec;
  for (fs::recursive_directory_iterator it(run_dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (!it->is_directory() || it->path().filename().string().rfind("master_from_", 0) != 0) {
      continue;
    }
    const fs::path file = it->path() / "summary.json";
    Period p;
    p.dir = it->path();
    if (!fs::exists(file)) {
      // A master killed in its period (realtime: its robots took the role
      // over): what its traces hold.
      if (!realtime) continue;
      p.killed = true;
      periods.push_back(std::move(p));
      continue;
    }
    p.summary = read_json(file);
    try {
      const json& l = p.summary.at("leadership");
      p.first = l.at("first_step").get<long>();
      p.end = l.at("end_step").get<long>();
    } catch (const json::exception& e) {
      fail(file, std::string("leadership.first_step / end_step: ") + e.what());
    }
    periods.push_back(std::move(p));
  }
  if (ec) throw std::runtime_error(run_dir.string() + ": cannot be read: " + ec.message());
  if (periods.empty()) {
    throw std::runtime_error(run_dir.string() +
                             ": no master_from_<k>/summary.json of a period under it");
  }
  std::optional<TraceFormat> read_format;
  for (Period& p : periods) {
    for (const auto& name : names) p.rows.push_back(read_period_trace(p.dir, name, read_format));
    if (!p.killed) continue;
    // Its steps: those of its robots' rows; what it recorded of the period.
    bool any = false;
    for (const auto& rows : p.rows) {
      if (rows.empty()) continue;
      p.first = any ? std::min(p.first, rows.front().k) : rows.front().k;
      p.end = any ? std::max(p.end, rows.back().k + 1) : rows.back().k + 1;
      any = true;
    }
    // The master column of its rows names it (the robots out of the
    // formation have none: their rows are written at a period's end).
    std::string master = "?";
    for (const auto& rows : p.rows) {
      if (!rows.empty()) {
        master = rows.front().master;
        break;
      }
    }
    p.summary = {{"leadership",
                  {{"period",
                    {{"robot", master},
                     {"from", scenario.time(p.first)},
                     {"to", scenario.time(std::max(p.first, p.end - 1))},
                     {"steps", p.end - p.first},
                     {"killed", true}}},
                   {"first_step", p.first},
                   {"end_step", p.end},
                   {"started_by", nullptr},
                   {"handovers", json::array()},
                   {"skipped_changes", json::array()}}},
                 {"collisions", json::array()}};
  }
  std::sort(periods.begin(), periods.end(),
            [](const Period& a, const Period& b) { return a.first < b.first; });
  // A period whose master was killed has no summary of its own: the
  // handover that started it, as the masters before and after saw it.
  for (std::size_t i = 1; i < periods.size(); ++i) {
    Period& p = periods[i];
    if (!p.killed) continue;
    if (const fs::path file = p.dir / "takeover.json"; fs::exists(file)) {
      p.summary["leadership"]["started_by"] = read_json(file);  // its own record
      continue;
    }
    const Period& before = periods[i - 1];
    leadership::HandoverRecord h;
    h.t = scenario.time(p.first);
    h.k = p.first;
    h.from = before.summary["leadership"]["period"]["robot"].get<std::string>();
    h.to = p.summary["leadership"]["period"]["robot"].get<std::string>();
    h.why = "lost";
    h.last_heard = scenario.time(std::max(before.end - 1, 0L));
    p.summary["leadership"]["started_by"] = h.to_json();
  }
  // Realtime: a master that was only slow (stopped, not killed) ran on
  // beside its successor, its robots gone; from the successor's first step
  // on, the successor's rows are the run's.
  for (std::size_t i = 0; realtime && i + 1 < periods.size(); ++i) {
    Period& p = periods[i];
    const long cut = std::max(periods[i + 1].first, p.first);
    if (p.end <= cut) continue;
    p.end = cut;
    for (auto& rows : p.rows) {
      rows.erase(
          std::remove_if(rows.begin(), rows.end(), [&](const TraceRow& r) { return r.k >= cut; }),
          rows.end());
    }
    json& l = p.summary["leadership"];
    l["end_step"] = p.end;
    l["period"]["to"] = scenario.time(std::max(p.first, p.end - 1));
    l["period"]["steps"] = p.end - p.first;
    l["period"]["cut_at_successor"] = true;
    p.killed = true;  // its robots' rows may end at different steps
  }
  long next = 0;
  for (const Period& p : periods) {
    // Realtime: a gap between two masters is the time the handover took.
    if (realtime ? p.first < next : p.first != next) {
      fail(p.dir / "summary.json", "leadership.first_step = " + std::to_string(p.first) +
                                       ", expected " + std::to_string(next) +
                                       " (the step after the period before)");
    }
    next = p.end;
  }
  const long steps = scenario.steps();
  if (next != steps + 1) {
    throw std::runtime_error(run_dir.string() + ": the periods end at step " +
                             std::to_string(next - 1) + ", the run at step " +
                             std::to_string(steps) + " (a master failed; see its summary.json)");
  }

  std::vector<std::vector<TraceRow>> rows(names.size());
  json masters = json::array();
  std::vector<leadership::HandoverRecord> handovers;
  json skipped = json::array();
  std::vector<CollisionRecord> collisions;
  json listed = json::array();
  const std::optional<TraceFormat> format = read_format;
  for (Period& p : periods) {
    const fs::path file = p.dir / "summary.json";
    try {
      const json& l = p.summary.at("leadership");
      masters.push_back(l.at("period"));
      for (const auto& h : l.at("handovers")) {
        handovers.push_back(leadership::HandoverRecord::from_json(h));
      }
      // A takeover from a master that was killed is recorded by the new one.
      if (const json& by = l.at("started_by"); !by.is_null()) {
        const auto record = leadership::HandoverRecord::from_json(by);
        if (std::none_of(handovers.begin(), handovers.end(),
                         [&](const leadership::HandoverRecord& h) { return h.k == record.k; })) {
          handovers.push_back(record);
        }
      }
      for (const auto& s : l.at("skipped_changes")) skipped.push_back(s);
      for (const auto& c : p.summary.at("collisions"))
        collisions.push_back(collision_of(c, scenario.dt));
      listed.push_back({{"dir", fs::relative(p.dir, run_dir).string()},
                        {"master", l.at("period").at("robot")},
                        {"first_step", p.first},
                        {"end_step", p.end},
                        {"network", p.summary.value("network", json::object())}});
    } catch (const json::exception& e) {
      fail(file, e.what());
    }
    for (std::size_t r = 0; r < names.size(); ++r) {
      const fs::path trace = trace_file(p.dir, names[r], format.value_or(TraceFormat::kCsv));
      std::vector<TraceRow> part = std::move(p.rows[r]);
      const bool whole =
          static_cast<long>(part.size()) == p.end - p.first &&
          (part.empty() || (part.front().k == p.first && part.back().k == p.end - 1));
      // A killed master's robots may have rows up to different steps, and a
      // realtime follower has no row of a step whose reply never came.
      const bool cut = (p.killed || realtime) &&
                       (part.empty() || (part.front().k >= p.first && part.back().k < p.end));
      if (!whole && !cut) {
        fail(trace, std::to_string(part.size()) + " rows, expected steps " +
                        std::to_string(p.first) + " to " + std::to_string(p.end - 1));
      }
      rows[r].insert(rows[r].end(), std::make_move_iterator(part.begin()),
                     std::make_move_iterator(part.end()));
    }
  }
  SimulationResult result =
      leadership::leadership_result(scenario, std::move(rows), std::move(masters), handovers,
                                    std::move(skipped), std::move(collisions));
  result.summary.extra["network"] = {{"periods", listed}};
  if (realtime) result.summary.clock = "realtime";
  // In the periods' format: binary periods give the run's trace_<robot>.npy.
  write_run_directory(run_dir, result.traces(), result.summary, format.value_or(TraceFormat::kCsv));
  return summary_to_json(result.summary);
}

}  // namespace piconet::leader
