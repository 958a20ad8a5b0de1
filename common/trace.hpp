#pragma once
// Trace rows (one CSV per robot) and the run summary (summary.json), in the
// fixed formats the plotting scripts read:
//
//   k,t,x,y,theta,v,omega,xi,ref_x,ref_y,position_error,formation_error,sep_1,bearing_1,sep_2,bearing_2,v_cmd,omega_cmd
//
// v, omega are the input the robot applied; v_cmd, omega_cmd (robots with
// input limits only) what its law commanded before the limits scaled it
// (equal to v, omega on the steps within them). A field that does not apply
// to a robot is left empty. Numbers are written
// in shortest round-trip form (std::to_chars), so two traces of one run are
// equal byte for byte and a trace read back with std::from_chars gives the
// same doubles.

#include <filesystem>
#include <optional>
#include <ostream>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/error_stats.hpp"
#include "common/input_limits.hpp"
#include "common/pose.hpp"

namespace piconet {

/// One robot at step k: the pose at t_k and the input held over [t_k, t_k+1).
struct TraceRow {
  long k = 0;
  double t = 0.0;  ///< t_k = k dt [s]
  Pose pose;
  Twist twist;
  std::optional<double> xi;               ///< compensator state (xi [m/s] or x_d [m])
  std::optional<Point> ref;               ///< leader: desired position; follower: formation point
  std::optional<double> position_error;   ///< [m]
  std::optional<double> formation_error;  ///< followers [m]
  std::optional<double> sep_1, bearing_1, sep_2, bearing_2;  ///< followers [m], [rad]
  /// Robots with input limits: the law's input before saturate() (twist is
  /// what was applied). Empty for robots without limits.
  std::optional<Twist> commanded;
  /// Followers under a link model (common/link/link_schedule.hpp): the age
  /// t_k - t_j of the oldest followed state the input used [s] (empty before
  /// any arrived), and what the follower did: "fresh", "hold", "brake",
  /// "extrapolate" or "waiting" (nothing received yet: (0, 0)). Empty
  /// stale_action: no link model; the row then has the 18 columns only.
  std::optional<double> data_age;
  std::string stale_action;
  /// Runs with leadership that moves (scenarios/README.md, "Leadership"):
  /// the master at t_k ("-" while there is none). Set, the row has the link
  /// columns and then this one (empty link fields on a master's rows).
  std::string master;
  /// True when the limits changed the law's input on this step.
  bool at_limit() const { return commanded && *commanded != twist; }
  friend bool operator==(const TraceRow&, const TraceRow&) = default;
};

/// How a run writes its traces (`--trace-format csv|binary`).
enum class TraceFormat {
  kCsv,     ///< trace_<name>.csv (the default)
  kBinary,  ///< trace_<name>.npy (NumPy .npy, see above)
};
/// "csv" or "binary".
const char* trace_format_name(TraceFormat format);
/// The inverse of trace_format_name(); nullopt for any other text.
std::optional<TraceFormat> parse_trace_format(std::string_view text);
/// `dir`/trace_<name>.csv or .npy.
std::filesystem::path trace_file(const std::filesystem::path& dir, const std::string& name,
                                 TraceFormat format);

/// The CSV header line (without the newline).
const std::string& trace_header();
/// The header of a follower's trace under a link model: trace_header()
/// then ",data_age,stale_action" (appended, so readers by name keep working).
const std::string& trace_header_with_link();
/// The header of every trace of a run with leadership:
/// trace_header_with_link() then ",master".
const std::string& trace_header_with_master();
/// One CSV line (without the newline); with data_age and stale_action at the
/// end when stale_action is set, and master after them when that is.
std::string format_trace_row(const TraceRow& row);
/// Appends format_trace_row(row) and '\n' to `out` (no temporary string).
void append_trace_line(std::string& out, const TraceRow& row);
/// Shortest round-trip text of a double, as std::to_chars writes it
/// (common/shortest_double.hpp).
std::string format_number(double value);

/// Writes the header and every row, each line ending in '\n'.
void write_trace(std::ostream& out, std::span<const TraceRow> rows);

/// A broken collision condition l > 2d: one episode, the consecutive steps
/// from..to at which one link broke it, reported at its deepest step.
struct CollisionRecord {
  long k = 0;           ///< the deepest step
  double t = 0.0;       ///< its time [s]
  std::string robot_a;  ///< the robot followed
  std::string robot_b;  ///< the follower
  double l = 0.0;       ///< separation at the deepest step [m]
  double limit = 0.0;   ///< 2d [m]
  double by = 0.0;      ///< limit - l at the deepest step [m]
  double from = 0.0;    ///< first violating step's time [s]
  double to = 0.0;      ///< last violating step's time [s]
  long steps = 0;       ///< number of violating steps
  long last_k = 0;      ///< last violating step
};

/// Collects violations step by step into episodes (a link that stays below
/// 2d for many steps is one record, not thousands).
class CollisionLog {
 public:
  void add(long k, double t, const std::string& robot_a, const std::string& robot_b, double l,
           double limit);
  const std::vector<CollisionRecord>& records() const { return records_; }
  /// Violating steps over all episodes.
  long steps() const;

 private:
  std::vector<CollisionRecord> records_;
};

/// What summary.json says about one robot.
struct RobotSummary {
  std::string name;
  std::string controller;
  ErrorSummary position_error;
  std::optional<ErrorSummary> formation_error;  ///< followers only
  /// Robots with input limits: rows on which the limits changed the law's
  /// input (TraceRow::at_limit()).
  std::optional<long> steps_at_limit;
  InputLimits limits;  ///< the robot's, as the scenario gives them
};

struct RunSummary {
  std::string scenario;
  double dt = 0.0;
  double duration = 0.0;
  long steps = 0;
  std::string clock = "lockstep";
  std::vector<RobotSummary> robots;                 ///< the leader first
  std::vector<CollisionRecord> collisions;          ///< episodes
  nlohmann::json extra = nlohmann::json::object();  ///< further keys (network runs)
};

/// summarize_robot() row by row, as rows are recorded (the Recorder's, so a
/// summary needs no second pass over every row).
class RunningRobotSummary {
 public:
  void add(const TraceRow& row);
  RobotSummary summary(const std::string& name, const std::string& controller,
                       const InputLimits& limits) const;

 private:
  RunningErrorStats position_;
  RunningErrorStats formation_;
  long at_limit_ = 0;
};

/// Error statistics of one robot's rows: position_error and, where the rows
/// have it, formation_error. A row without the value is skipped.
RobotSummary summarize_robot(const std::string& name, const std::string& controller,
                             std::span<const TraceRow> rows, const InputLimits& limits = {});

/// summary.json as documented in scenarios/README.md.
nlohmann::json summary_to_json(const RunSummary& summary);

/// The error table printed by `leader`: one line per robot and error kind
/// (robot, controller, error, mean, std, var, max, final).
std::string error_table(const RunSummary& summary);

/// Writes `dir`/trace_<name>.csv for each robot and `dir`/summary.json,
/// creating `dir`. Throws std::runtime_error naming the file on failure.
struct RobotTrace {
  std::string name;
  std::span<const TraceRow> rows;
};
/// In TraceFormat::kBinary the traces are trace_<name>.npy, written by
/// TraceStream (common/trace_stream.hpp) as a process writes them; the rows
/// of a run with leadership (TraceRow::master set) with the master field.
void write_run_directory(const std::filesystem::path& dir, std::span<const RobotTrace> traces,
                         const RunSummary& summary, TraceFormat format = TraceFormat::kCsv);

}  // namespace piconet
