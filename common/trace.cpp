#include "common/trace.hpp"

#include <array>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <system_error>

#include "common/scenario_json.hpp"
#include "common/shortest_double.hpp"
#include "common/trace_stream.hpp"

namespace piconet {
namespace {

/// Longest line of a row but for stale_action: k, 17 numbers and data_age
/// with their commas, the comma before stale_action.
constexpr std::size_t kMaxRowChars = 20 + 18 * (1 + kShortestDoubleMaxChars) + 1;

char* put(char* out, const std::optional<double>& value) {
  *out++ = ',';
  return value ? write_shortest(out, *value) : out;
}

/// The row's line up to stale_action at `out`, which has kMaxRowChars free;
/// returns its end.
char* put_row(char* out, const TraceRow& row) {
  out = write_integer(out, row.k);
  for (const double v :
       {row.t, row.pose.x, row.pose.y, row.pose.theta, row.twist.v, row.twist.omega}) {
    *out++ = ',';
    out = write_shortest(out, v);
  }
  out = put(out, row.xi);
  out = put(out, row.ref ? std::optional<double>(row.ref->x) : std::nullopt);
  out = put(out, row.ref ? std::optional<double>(row.ref->y) : std::nullopt);
  out = put(out, row.position_error);
  out = put(out, row.formation_error);
  out = put(out, row.sep_1);
  out = put(out, row.bearing_1);
  out = put(out, row.sep_2);
  out = put(out, row.bearing_2);
  out = put(out, row.commanded ? std::optional<double>(row.commanded->v) : std::nullopt);
  out = put(out, row.commanded ? std::optional<double>(row.commanded->omega) : std::nullopt);
  if (!row.stale_action.empty() || !row.master.empty()) {
    out = put(out, row.data_age);
    *out++ = ',';  // append_trace_line() adds stale_action itself
  }
  return out;
}

nlohmann::json stats_json(const ErrorSummary& s) {
  return {{"mean", s.mean}, {"std", s.std}, {"var", s.var}, {"max", s.max}, {"final", s.final}};
}

}  // namespace

void CollisionLog::add(long k, double t, const std::string& robot_a, const std::string& robot_b,
                       double l, double limit) {
  for (auto it = records_.rbegin(); it != records_.rend(); ++it) {
    if (it->robot_a != robot_a || it->robot_b != robot_b) continue;
    if (it->last_k != k - 1) break;
    it->last_k = k;
    it->to = t;
    ++it->steps;
    if (limit - l > it->by) {
      it->k = k;
      it->t = t;
      it->l = l;
      it->by = limit - l;
    }
    return;
  }
  records_.push_back({k, t, robot_a, robot_b, l, limit, limit - l, t, t, 1, k});
}

long CollisionLog::steps() const {
  long n = 0;
  for (const auto& r : records_) n += r.steps;
  return n;
}

std::string format_number(double value) {
  char buffer[kShortestDoubleMaxChars];
  return std::string(buffer, write_shortest(buffer, value));
}

const std::string& trace_header() {
  static const std::string header =
      "k,t,x,y,theta,v,omega,xi,ref_x,ref_y,position_error,formation_error,sep_1,bearing_1,sep_2,"
      "bearing_2,v_cmd,omega_cmd";
  return header;
}

const std::string& trace_header_with_link() {
  static const std::string header = trace_header() + ",data_age,stale_action";
  return header;
}

const std::string& trace_header_with_master() {
  static const std::string header = trace_header_with_link() + ",master";
  return header;
}

std::string format_trace_row(const TraceRow& row) {
  std::string line;
  append_trace_line(line, row);
  line.pop_back();
  return line;
}

void append_trace_line(std::string& out, const TraceRow& row) {
  char buffer[kMaxRowChars];
  out.append(buffer, put_row(buffer, row));
  out += row.stale_action;
  if (!row.master.empty()) {
    out += ',';
    out += row.master;
  }
  out += '\n';
}

void write_trace(std::ostream& out, std::span<const TraceRow> rows) {
  const bool master = !rows.empty() && !rows.front().master.empty();
  const bool link = !rows.empty() && !rows.front().stale_action.empty();
  std::string chunk = master ? trace_header_with_master()
                      : link ? trace_header_with_link()
                             : trace_header();
  chunk += '\n';
  constexpr std::size_t kChunk = 256 * 1024;
  chunk.reserve(kChunk + 2 * kMaxRowChars);
  for (const auto& row : rows) {
    append_trace_line(chunk, row);
    if (chunk.size() >= kChunk) {
      out.write(chunk.data(), static_cast<std::streamsize>(chunk.size()));
      chunk.clear();
    }
  }
  out.write(chunk.data(), static_cast<std::streamsize>(chunk.size()));
}

void RunningRobotSummary::add(const TraceRow& row) {
  if (row.position_error) position_.add(*row.position_error);
  if (row.formation_error) formation_.add(*row.formation_error);
  if (row.at_limit()) ++at_limit_;
}

RobotSummary RunningRobotSummary::summary(const std::string& name, const std::string& controller,
                                          const InputLimits& limits) const {
  RobotSummary s{name, controller, position_.summary(), std::nullopt, std::nullopt, limits};
  if (formation_.count() > 0) s.formation_error = formation_.summary();
  if (limits.any()) s.steps_at_limit = at_limit_;
  return s;
}

RobotSummary summarize_robot(const std::string& name, const std::string& controller,
                             std::span<const TraceRow> rows, const InputLimits& limits) {
  RunningRobotSummary s;
  for (const auto& row : rows) s.add(row);
  return s.summary(name, controller, limits);
}

nlohmann::json summary_to_json(const RunSummary& summary) {
  nlohmann::json robots = nlohmann::json::object();
  for (const auto& r : summary.robots) {
    nlohmann::json robot = {{"controller", r.controller}};
    if (r.formation_error) robot["formation_error"] = stats_json(*r.formation_error);
    robot["position_error"] = stats_json(r.position_error);
    if (r.steps_at_limit) robot["steps_at_limit"] = *r.steps_at_limit;
    if (r.limits.any()) robot["limits"] = to_json(r.limits);
    robots[r.name] = robot;
  }
  nlohmann::json collisions = nlohmann::json::array();
  for (const auto& c : summary.collisions) {
    collisions.push_back({{"t", c.t},
                          {"robots", {c.robot_a, c.robot_b}},
                          {"l", c.l},
                          {"limit", c.limit},
                          {"by", c.by},
                          {"from", c.from},
                          {"to", c.to},
                          {"steps", c.steps}});
  }
  nlohmann::json out = {
      {"scenario", summary.scenario}, {"dt", summary.dt},
      {"duration", summary.duration}, {"steps", summary.steps},
      {"clock", summary.clock},       {"robots", robots},
      {"collisions", collisions},     {"collision_count", summary.collisions.size()}};
  long steps = 0;
  for (const auto& c : summary.collisions) steps += c.steps;
  out["collision_steps"] = steps;
  for (const auto& [key, value] : summary.extra.items()) out[key] = value;
  return out;
}

std::string error_table(const RunSummary& summary) {
  std::string out;
  std::array<char, 256> line{};
  std::snprintf(line.data(), line.size(), "%-10s %-26s %-10s %11s %11s %11s %11s %11s\n", "robot",
                "controller", "error", "mean [m]", "std [m]", "var [m^2]", "max [m]", "final [m]");
  out += line.data();
  const auto add = [&](const RobotSummary& r, const char* kind, const ErrorSummary& s) {
    std::snprintf(line.data(), line.size(),
                  "%-10s %-26s %-10s %11.4g %11.4g %11.4g %11.4g %11.4g\n", r.name.c_str(),
                  r.controller.c_str(), kind, s.mean, s.std, s.var, s.max, s.final);
    out += line.data();
  };
  for (const auto& r : summary.robots) {
    if (r.formation_error) add(r, "formation", *r.formation_error);
    add(r, "position", r.position_error);
  }
  if (!summary.collisions.empty()) {
    long steps = 0;
    for (const auto& c : summary.collisions) steps += c.steps;
    std::snprintf(line.data(), line.size(), "collisions: %zu episodes, %ld steps with l < 2d\n",
                  summary.collisions.size(), steps);
    out += line.data();
  }
  return out;
}

void write_run_directory(const std::filesystem::path& dir, std::span<const RobotTrace> traces,
                         const RunSummary& summary, TraceFormat format) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error(dir.string() + ": cannot create directory: " + ec.message());
  for (const auto& trace : traces) {
    if (format == TraceFormat::kBinary) {
      // The processes' own writer, so that a --local trace and a process's
      // are the same bytes. A run with handovers has the master column and
      // the link columns on every robot's rows (a master's link fields
      // empty), as its CSV has.
      const bool master = !trace.rows.empty() && !trace.rows.front().master.empty();
      TraceStream stream(trace_file(dir, trace.name, format),
                         !trace.rows.empty() && !trace.rows.front().stale_action.empty(), format,
                         master);
      for (const auto& row : trace.rows) stream.append(row);
      stream.close();
      continue;
    }
    const auto file = trace_file(dir, trace.name, format);
    std::ofstream out(file);
    write_trace(out, trace.rows);
    out.flush();
    if (!out) throw std::runtime_error(file.string() + ": cannot be written");
  }
  const auto file = dir / "summary.json";
  std::ofstream out(file);
  out << summary_to_json(summary).dump(2) << '\n';
  out.flush();
  if (!out) throw std::runtime_error(file.string() + ": cannot be written");
}

}  // namespace piconet
