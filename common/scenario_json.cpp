#include "common/scenario_json.hpp"
#include "common/validation.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <numbers>
#include <set>
#include <stdexcept>
#include <utility>

namespace piconet {
namespace {

using nlohmann::json;

// ---------------------------------------------------------------------------
// Errors

/// The value as it appears in a message: its JSON text, shortened if long.
std::string show(const json& value) {
  std::string text = value.dump();
  if (text.size() > 60) text = text.substr(0, 57) + "...";
  return text;
}

[[noreturn]] void fail(const std::string& path, const json& value, const std::string& rule) {
  throw ScenarioError(path, " = " + show(value) + ": " + rule);
}

[[noreturn]] void fail(const std::string& path, const std::string& rule) {
  throw ScenarioError(path, ": " + rule);
}

std::string join_path(const std::string& parent, std::string_view key) {
  return parent.empty() ? std::string(key) : parent + "." + std::string(key);
}

std::string index_path(const std::string& parent, std::size_t i) {
  return parent + "[" + std::to_string(i) + "]";
}

std::string quoted_list(const std::vector<std::string>& names) {
  std::string out;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i > 0) out += ", ";
    out += '"' + names[i] + '"';
  }
  return out;
}

// ---------------------------------------------------------------------------
// Values

/// A real number: a JSON number, or a string holding an expression ("pi/3").
double real_value(const json& value, const std::string& path) {
  double x = 0.0;
  if (value.is_number()) {
    x = value.get<double>();
  } else if (value.is_string()) {
    try {
      x = parse_real_expression(value.get<std::string>());
    } catch (const std::invalid_argument& e) {
      fail(path, value, e.what());
    }
  } else {
    fail(path, value, "must be a number or an expression string such as \"pi/3\"");
  }
  if (!std::isfinite(x)) fail(path, value, "must be finite");
  return x;
}

/// A real with a rule: `ok(x)` or the message `rule`.
double checked(const json& value, const std::string& path, const std::function<bool(double)>& ok,
               const std::string& rule) {
  const double x = real_value(value, path);
  if (!ok(x)) fail(path, value, rule);
  return x;
}

double positive(const json& value, const std::string& path) {
  return checked(
      value, path, [](double x) { return x > 0.0; }, "must be > 0");
}

/// An object whose fields are read one by one; finish() rejects the rest.
class Object {
 public:
  Object(const json& j, std::string path) : j_(j), path_(std::move(path)) {
    if (!j_.is_object()) fail(path_.empty() ? "scenario" : path_, j_, "must be an object");
  }

  const std::string& path() const { return path_; }
  std::string path(std::string_view key) const { return join_path(path_, key); }
  bool has(const std::string& key) const { return j_.contains(key); }

  /// The field, or nullptr when absent. Marks the field as known.
  const json* find(const std::string& key) {
    known_.insert(key);
    const auto it = j_.find(key);
    return it == j_.end() ? nullptr : &*it;
  }

  const json& required(const std::string& key) {
    const json* value = find(key);
    if (value == nullptr) fail(path(key), "required field missing");
    return *value;
  }

  /// A real field with a default.
  double real(const std::string& key, double fallback) {
    const json* value = find(key);
    return value == nullptr ? fallback : real_value(*value, path(key));
  }

  std::string string(const std::string& key, const std::string& fallback) {
    const json* value = find(key);
    if (value == nullptr) return fallback;
    if (!value->is_string()) fail(path(key), *value, "must be a string");
    return value->get<std::string>();
  }

  std::string required_string(const std::string& key) {
    const json& value = required(key);
    if (!value.is_string()) fail(path(key), value, "must be a string");
    return value.get<std::string>();
  }

  /// A field present here that this object's schema does not know is an error.
  void finish() const {
    for (const auto& [key, value] : j_.items()) {
      if (known_.count(key) == 0) {
        std::vector<std::string> names(known_.begin(), known_.end());
        fail(path(key), value, "unknown field (known here: " + quoted_list(names) + ")");
      }
    }
  }

 private:
  const json& j_;
  std::string path_;
  std::set<std::string> known_;
};

/// One of `choices`, as a string.
std::string choice(const json& value, const std::string& path,
                   const std::vector<std::string>& choices) {
  if (value.is_string()) {
    const auto text = value.get<std::string>();
    if (std::find(choices.begin(), choices.end(), text) != choices.end()) return text;
  }
  fail(path, value, "must be one of " + quoted_list(choices));
}

/// A string (a follower's names: validate() holds their rule).
std::string string_value(const json& value, const std::string& path) {
  if (!value.is_string()) fail(path, value, "must be a string");
  return value.get<std::string>();
}

/// The leader's name: a string, then the rule of robot names.
std::string robot_name(const json& value, const std::string& path) {
  std::string name = string_value(value, path);
  validate_robot_name(name, path);
  return name;
}

Point read_point(const json& j, const std::string& path) {
  Object o(j, path);
  Point p;
  p.x = real_value(o.required("x"), o.path("x"));
  p.y = real_value(o.required("y"), o.path("y"));
  o.finish();
  return p;
}

Pose read_pose(const json& j, const std::string& path) {
  Object o(j, path);
  Pose p;
  p.x = real_value(o.required("x"), o.path("x"));
  p.y = real_value(o.required("y"), o.path("y"));
  p.theta = o.real("theta", 0.0);
  o.finish();
  return p;
}

// ---------------------------------------------------------------------------
// Gains: read the named fields, then (the leader's) the struct's own validate().

template <class Gains>
using GainFields = std::vector<std::pair<std::string, double Gains::*>>;

/// A struct's own validate() (gains, limits) with the struct's JSON path in
/// front of the field its message names ("k_p1 = -1: must be > 0").
template <class Rules>
void check_rules(const Rules& rules, const std::string& path) {
  try {
    rules.validate();
  } catch (const std::invalid_argument& e) {
    throw ScenarioError::of_field(path, e.what());
  }
}

/// The named fields only (a follower's gains: validate() holds their rules).
template <class Gains>
Gains read_gain_fields(const json* j, const std::string& path, const GainFields<Gains>& fields) {
  Gains gains;
  if (j != nullptr) {
    Object o(*j, path);
    for (const auto& [name, member] : fields) gains.*member = o.real(name, gains.*member);
    o.finish();
  }
  return gains;
}

/// The leader's gains: the named fields, then their rules.
template <class Gains>
Gains read_gains(const json* j, const std::string& path, const GainFields<Gains>& fields) {
  Gains gains = read_gain_fields(j, path, fields);
  check_rules(gains, path);
  return gains;
}

// ---------------------------------------------------------------------------
// Leader

HarmonicAxis read_axis(const json& j, const std::string& path) {
  Object o(j, path);
  HarmonicAxis a;
  a.offset = o.real("offset", 0.0);
  a.rate = o.real("rate", 0.0);
  a.amplitude = o.real("amplitude", 0.0);
  a.frequency = o.real("frequency", 0.0);
  a.phase = o.real("phase", 0.0);
  o.finish();
  return a;
}

const std::vector<std::string> kTrajectoryTypes = {"eight", "sine",      "circle_paper", "circle",
                                                   "line",  "lissajous", "harmonic"};

Trajectory read_trajectory(Object& o, Direction& direction) {
  const std::string type = choice(o.required("type"), o.path("type"), kTrajectoryTypes);
  if (const json* dir = o.find("direction")) {
    direction = choice(*dir, o.path("direction"), {"forward", "backward"}) == "forward"
                    ? Direction::kForward
                    : Direction::kBackward;
  }
  Trajectory t;
  if (type == "eight") {
    t = eight_trajectory();
  } else if (type == "sine") {
    t = sine_trajectory();
  } else if (type == "circle_paper") {
    t = paper_circle_trajectory();
  } else if (type == "circle") {
    const Point center = read_point(o.required("center"), o.path("center"));
    const double radius = positive(o.required("radius"), o.path("radius"));
    const double rate = checked(
        o.required("rate"), o.path("rate"), [](double x) { return x != 0.0; }, "must not be 0");
    const double phase = o.real("phase", 0.0);
    t = circle_trajectory(center, radius, rate, phase);
  } else if (type == "line") {
    const Point start = read_point(o.required("start"), o.path("start"));
    const json& vj = o.required("velocity");
    const Point velocity = read_point(vj, o.path("velocity"));
    if (velocity.x == 0.0 && velocity.y == 0.0) fail(o.path("velocity"), vj, "must not be zero");
    t = line_trajectory(start, velocity);
  } else if (type == "lissajous") {
    const Point center = read_point(o.required("center"), o.path("center"));
    const Point amplitude = read_point(o.required("amplitude"), o.path("amplitude"));
    const Point frequency = read_point(o.required("frequency"), o.path("frequency"));
    const json* pj = o.find("phase");
    const Point phase = pj == nullptr ? Point{} : read_point(*pj, o.path("phase"));
    t = lissajous_trajectory(center, amplitude, frequency, phase);
  } else {  // harmonic
    t.x = read_axis(o.required("x"), o.path("x"));
    t.y = read_axis(o.required("y"), o.path("y"));
  }
  o.finish();
  return t;
}

const std::vector<std::string> kTrackingControllers = {"approximate_linearization", "cascaded",
                                                       "error_model", "dynamic_feedback"};
const std::vector<std::string> kPostureControllers = {"smooth_time_varying", "polar",
                                                      "dynamic_feedback"};

/// The optional initial compensator state xi(0) [m/s] of a dynamic-feedback controller.
std::optional<double> read_xi_0(Object& c, const std::string& type) {
  const json* xi = c.find("xi_0");
  if (xi == nullptr) return std::nullopt;
  if (type != "dynamic_feedback") fail(c.path("xi_0"), *xi, "applies to \"dynamic_feedback\" only");
  return real_value(*xi, c.path("xi_0"));
}

TrackingController read_tracking_controller(Object& c, std::optional<double>& xi_0) {
  const std::string type = choice(c.required("type"), c.path("type"), kTrackingControllers);
  const json* gains = c.find("gains");
  const std::string gpath = c.path("gains");
  if (const json* variant = c.find("variant"); variant != nullptr && type != "cascaded") {
    fail(c.path("variant"), *variant, "applies to \"cascaded\" only");
  }
  xi_0 = read_xi_0(c, type);
  TrackingController controller;
  if (type == "approximate_linearization") {
    using G = tracking::ApproximateLinearizationGains;
    controller = read_gains<G>(gains, gpath, {{"zeta", &G::zeta}, {"b", &G::b}});
  } else if (type == "cascaded") {
    using G = tracking::CascadedGains;
    auto g = read_gains<G>(gains, gpath, {{"c_1", &G::c_1}, {"c_2", &G::c_2}, {"c_3", &G::c_3}});
    if (const json* variant = c.find("variant")) {
      g.use_sin_e3 = choice(*variant, c.path("variant"), {"eq22", "eq23"}) == "eq23";
    }
    controller = g;
  } else if (type == "error_model") {
    using G = tracking::ErrorModelGains;
    controller =
        read_gains<G>(gains, gpath, {{"K_x", &G::K_x}, {"K_y", &G::K_y}, {"K_theta", &G::K_theta}});
  } else {
    using G = tracking::DynamicFeedbackGains;
    controller = read_gains<G>(gains, gpath,
                               {{"k_p1", &G::k_p1},
                                {"k_p2", &G::k_p2},
                                {"k_d1", &G::k_d1},
                                {"k_d2", &G::k_d2},
                                {"xi_min", &G::xi_min}});
  }
  c.finish();
  return controller;
}

PostureController read_posture_controller(Object& c) {
  const std::string type = choice(c.required("type"), c.path("type"), kPostureControllers);
  const json* gains = c.find("gains");
  const std::string gpath = c.path("gains");
  if (const json* variant = c.find("variant")) {
    fail(c.path("variant"), *variant, "applies to \"cascaded\" only");
  }
  PostureController controller;
  if (type == "smooth_time_varying") {
    using G = posture::SmoothTimeVaryingGains;
    controller = read_gains<G>(
        gains, gpath,
        {{"k_1", &G::k_1}, {"k_3", &G::k_3}, {"k_4", &G::k_4}, {"k_5", &G::k_5}, {"k_6", &G::k_6}});
  } else if (type == "polar") {
    using G = posture::PolarGains;
    controller =
        read_gains<G>(gains, gpath, {{"k_1", &G::k_1}, {"k_2", &G::k_2}, {"k_3", &G::k_3}});
  } else {
    using G = posture::DynamicFeedbackPostureGains;
    controller = read_gains<G>(gains, gpath,
                               {{"k_p1", &G::k_p1},
                                {"k_d1", &G::k_d1},
                                {"k_p2", &G::k_p2},
                                {"k_d2", &G::k_d2},
                                {"xi_min", &G::xi_min},
                                {"xi_0", &G::xi_0}});
  }
  c.finish();
  return controller;
}

/// "limits": {"v_max": .., "omega_max": ..}, both optional (their rule, > 0,
/// is InputLimits::validate()).
InputLimits read_limits(const json& j, const std::string& path) {
  Object o(j, path);
  InputLimits limits;
  if (const json* v = o.find("v_max")) limits.v_max = real_value(*v, o.path("v_max"));
  if (const json* w = o.find("omega_max")) limits.omega_max = real_value(*w, o.path("omega_max"));
  o.finish();
  return limits;
}

LeaderSpec read_leader(const json& j, const std::string& path) {
  Object o(j, path);
  LeaderSpec leader;
  if (const json* name = o.find("name")) leader.name = robot_name(*name, o.path("name"));
  leader.initial_pose = read_pose(o.required("initial_pose"), o.path("initial_pose"));
  if (const json* limits = o.find("limits")) {
    leader.limits = read_limits(*limits, o.path("limits"));
    check_rules(leader.limits, o.path("limits"));
  }
  const json* trajectory = o.find("trajectory");
  const json* goal = o.find("goal");
  if (trajectory != nullptr && goal != nullptr) {
    fail(path,
         "give either \"trajectory\" (tracking) or \"goal\" (posture stabilization), not both");
  }
  if (trajectory == nullptr && goal == nullptr) {
    fail(path, "needs \"trajectory\" (tracking) or \"goal\" (posture stabilization)");
  }
  Object controller(o.required("controller"), o.path("controller"));
  if (trajectory != nullptr) {
    TrackingTask task;
    Object t(*trajectory, o.path("trajectory"));
    task.trajectory = read_trajectory(t, task.direction);
    task.controller = read_tracking_controller(controller, task.xi_0);
    leader.task = task;
  } else {
    PostureTask task;
    task.goal = read_pose(*goal, o.path("goal"));
    task.controller = read_posture_controller(controller);
    leader.task = task;
  }
  o.finish();
  return leader;
}

// ---------------------------------------------------------------------------
// Followers: the JSON's shape here; the rules of the values are validate()'s
// (common/scenario_validation.cpp), called once the follower is read.

SbcLaw read_sbc(Object& c) {
  SbcLaw law;
  law.leader = string_value(c.required("leader"), c.path("leader"));
  if (const json* tj = c.find("target")) {
    Object t(*tj, c.path("target"));
    law.target.d = t.real("d", law.target.d);
    law.target.l_d = t.real("l_d", law.target.l_d);
    law.target.phi_d = t.real("phi_d", law.target.phi_d);
    t.finish();
  }
  using G = formation::SbcGains;
  law.gains =
      read_gain_fields<G>(c.find("gains"), c.path("gains"), {{"k_1", &G::k_1}, {"k_2", &G::k_2}});
  return law;
}

SscLaw read_ssc(Object& c) {
  SscLaw law;
  law.leader_1 = string_value(c.required("leader_1"), c.path("leader_1"));
  law.leader_2 = string_value(c.required("leader_2"), c.path("leader_2"));
  if (const json* tj = c.find("target")) {
    Object t(*tj, c.path("target"));
    law.target.d = t.real("d", law.target.d);
    law.target.l_1d = t.real("l_1d", law.target.l_1d);
    law.target.l_2d = t.real("l_2d", law.target.l_2d);
    law.target.min_sin = t.real("min_sin", law.target.min_sin);
    if (const json* p = t.find("phi_1d")) law.phi_1d = real_value(*p, t.path("phi_1d"));
    if (const json* p = t.find("phi_2d")) law.phi_2d = real_value(*p, t.path("phi_2d"));
    t.finish();
  }
  using G = formation::SscGains;
  law.gains =
      read_gain_fields<G>(c.find("gains"), c.path("gains"), {{"k_1", &G::k_1}, {"k_2", &G::k_2}});
  return law;
}

std::vector<ScheduleEntry> read_schedule(const json& j, const std::string& path) {
  if (!j.is_array()) fail(path, j, "must be an array");
  std::vector<ScheduleEntry> schedule;
  for (std::size_t i = 0; i < j.size(); ++i) {
    Object o(j[i], index_path(path, i));
    ScheduleEntry e;
    e.t = real_value(o.required("t"), o.path("t"));
    if (const json* v = o.find("l_d")) e.l_d = real_value(*v, o.path("l_d"));
    if (const json* v = o.find("phi_d")) e.phi_d = real_value(*v, o.path("phi_d"));
    if (const json* v = o.find("l_1d")) e.l_1d = real_value(*v, o.path("l_1d"));
    if (const json* v = o.find("l_2d")) e.l_2d = real_value(*v, o.path("l_2d"));
    o.finish();
    schedule.push_back(e);
  }
  return schedule;
}

// ---------------------------------------------------------------------------
// The formation graph

void check_graph(const Scenario& s) {
  std::map<std::string, std::string> where;  // robot name -> path of its name
  where[s.leader.name] = "leader.name";
  for (std::size_t i = 0; i < s.followers.size(); ++i) {
    const std::string path = index_path("followers", i) + ".name";
    const auto [it, inserted] = where.emplace(s.followers[i].name, path);
    if (!inserted)
      fail(path, json(s.followers[i].name), "duplicate robot name (also " + it->second + ")");
  }
  std::map<std::string, std::size_t> index;
  for (std::size_t i = 0; i < s.followers.size(); ++i) index[s.followers[i].name] = i;

  for (std::size_t i = 0; i < s.followers.size(); ++i) {
    const auto& f = s.followers[i];
    const bool is_sbc = std::holds_alternative<SbcLaw>(f.law);
    const auto leaders = leaders_of(f);
    for (std::size_t n = 0; n < leaders.size(); ++n) {
      const std::string field = is_sbc ? "leader" : (n == 0 ? "leader_1" : "leader_2");
      const std::string path = index_path("followers", i) + ".controller." + field;
      if (leaders[n] == f.name) fail(path, json(leaders[n]), "a robot cannot follow itself");
      if (where.count(leaders[n]) == 0) fail(path, json(leaders[n]), "no such robot");
    }
  }

  // Depth-first search for a cycle among followers (the leader follows no one).
  enum class Mark { kNew, kOnPath, kDone };
  std::vector<Mark> mark(s.followers.size(), Mark::kNew);
  std::vector<std::size_t> stack;
  std::function<void(std::size_t)> visit = [&](std::size_t i) {
    mark[i] = Mark::kOnPath;
    stack.push_back(i);
    for (const auto& name : leaders_of(s.followers[i])) {
      const auto it = index.find(name);
      if (it == index.end()) continue;  // the leader
      const std::size_t j = it->second;
      if (mark[j] == Mark::kOnPath) {
        std::string cycle;
        const auto from = std::find(stack.begin(), stack.end(), j);
        for (auto k = from; k != stack.end(); ++k) cycle += s.followers[*k].name + " -> ";
        cycle += s.followers[j].name;
        fail(index_path("followers", i), "formation graph has a cycle " + cycle);
      }
      if (mark[j] == Mark::kNew) visit(j);
    }
    stack.pop_back();
    mark[i] = Mark::kDone;
  };
  for (std::size_t i = 0; i < s.followers.size(); ++i) {
    if (mark[i] == Mark::kNew) visit(i);
  }
}

// ---------------------------------------------------------------------------
// Links (common/link/link_spec.hpp)

/// A probability in [0, 1).
double probability(const json& value, const std::string& path) {
  return checked(
      value, path, [](double x) { return x >= 0.0 && x < 1.0; }, "must be in [0, 1)");
}

double non_negative(const json& value, const std::string& path) {
  return checked(
      value, path, [](double x) { return x >= 0.0; }, "must be >= 0");
}

std::uint64_t read_seed(const json& value, const std::string& path) {
  if (value.is_number_unsigned()) return value.get<std::uint64_t>();
  if (!value.is_number_integer() || value.get<long long>() < 0) {
    fail(path, value, "must be an integer >= 0");
  }
  return static_cast<std::uint64_t>(value.get<long long>());
}

const std::vector<std::string> kLinkModels = {"ideal", "faults", "bluetooth-br"};
const std::vector<std::string> kPacketNames = {"DM1", "DH1", "DM3", "DH3", "DM5", "DH5"};

LinkSpec read_link(const json& j, const std::string& path) {
  Object o(j, path);
  const std::string model = choice(o.required("model"), o.path("model"), kLinkModels);
  LinkSpec link;
  if (model == "faults") {
    FaultsLinkSpec f;
    if (const json* v = o.find("seed")) f.seed = read_seed(*v, o.path("seed"));
    if (const json* v = o.find("loss_down")) f.loss_down = probability(*v, o.path("loss_down"));
    if (const json* v = o.find("loss_up")) f.loss_up = probability(*v, o.path("loss_up"));
    if (const json* v = o.find("delay")) f.delay = non_negative(*v, o.path("delay"));
    if (const json* v = o.find("jitter")) f.jitter = non_negative(*v, o.path("jitter"));
    if (const json* v = o.find("bandwidth")) f.bandwidth = positive(*v, o.path("bandwidth"));
    if (const json* v = o.find("disconnects")) {
      const std::string dpath = o.path("disconnects");
      if (!v->is_array()) fail(dpath, *v, "must be an array");
      for (std::size_t i = 0; i < v->size(); ++i) {
        Object d((*v)[i], index_path(dpath, i));
        TimeInterval interval;
        interval.from = non_negative(d.required("from"), d.path("from"));
        const json& to = d.required("to");
        interval.to = real_value(to, d.path("to"));
        if (interval.to <= interval.from) fail(d.path("to"), to, "must be > from");
        if (!f.disconnects.empty() && interval.from < f.disconnects.back().to) {
          fail(d.path("from"), d.required("from"),
               "must be >= the previous interval's to (sorted, disjoint)");
        }
        d.finish();
        f.disconnects.push_back(interval);
      }
    }
    link = f;
  } else if (model == "bluetooth-br") {
    BluetoothLinkSpec b;
    if (const json* v = o.find("seed")) b.seed = read_seed(*v, o.path("seed"));
    if (const json* v = o.find("packet_error_rate")) {
      b.packet_error_rate = probability(*v, o.path("packet_error_rate"));
    }
    if (const json* v = o.find("packets")) {
      const std::string ppath = o.path("packets");
      if (!v->is_array() || v->empty()) fail(ppath, *v, "must be a non-empty array");
      b.packets.clear();
      for (std::size_t i = 0; i < v->size(); ++i) {
        const std::string name = choice((*v)[i], index_path(ppath, i), kPacketNames);
        const auto at = std::find(kPacketNames.begin(), kPacketNames.end(), name);
        b.packets.push_back(static_cast<BtPacket>(at - kPacketNames.begin()));
      }
    }
    if (const json* v = o.find("policy")) {
      b.policy = choice(*v, o.path("policy"), {"fit", "largest"}) == "fit"
                     ? BtPacketPolicy::kFit
                     : BtPacketPolicy::kLargest;
    }
    link = b;
  }
  o.finish();
  return link;
}

StalePolicy read_stale_policy(const json& value, const std::string& path) {
  const std::string name = choice(value, path, {"hold", "brake", "extrapolate"});
  if (name == "hold") return StalePolicy::kHold;
  if (name == "brake") return StalePolicy::kBrake;
  return StalePolicy::kExtrapolate;
}

/// At most 7 followers on bluetooth-br links: a piconet's active slaves.
void check_piconet(const Scenario& s);

/// A sensing follower's rate in whole steps of dt; sensing in lockstep only.
void check_sensing(const Scenario& s) {
  for (std::size_t i = 0; i < s.followers.size(); ++i) {
    const auto& sensing = s.followers[i].sensing;
    if (!sensing) continue;
    const std::string path = index_path("followers", i) + ".sensing";
    try {
      sensing->check_rate(s.dt);
    } catch (const std::invalid_argument& e) {
      throw ScenarioError::of_field(path, e.what());
    }
    if (senses(s.followers[i]) && s.clock.mode == ClockSpec::Mode::kRealtime) {
      fail(path + ".mode", estimation::sensing_mode_name(sensing->mode),
           "a realtime run does not sense yet (lockstep only)");
    }
  }
}

/// "sensing": {"mode": .., "rate_hz": .., "range_sigma": .., "bearing_sigma": ..,
/// "heading_sigma": .., "seed": .., "accel_sigma": .., "angular_accel_sigma": ..}
/// (common/estimation/sensing_spec.hpp); the rules are validate()'s.
estimation::SensingSpec read_sensing(const json& j, const std::string& path) {
  Object o(j, path);
  estimation::SensingSpec s;
  if (const json* v = o.find("mode")) {
    const std::string mode = choice(*v, o.path("mode"), {"communicated", "observed", "fused"});
    s.mode = mode == "observed" ? estimation::SensingMode::kObserved
             : mode == "fused"  ? estimation::SensingMode::kFused
                                : estimation::SensingMode::kCommunicated;
  }
  if (const json* v = o.find("rate_hz")) s.rate_hz = real_value(*v, o.path("rate_hz"));
  s.range_sigma = o.real("range_sigma", s.range_sigma);
  s.bearing_sigma = o.real("bearing_sigma", s.bearing_sigma);
  if (const json* v = o.find("heading_sigma")) {
    s.heading_sigma = real_value(*v, o.path("heading_sigma"));
  }
  if (const json* v = o.find("seed")) s.seed = read_seed(*v, o.path("seed"));
  s.accel_sigma = o.real("accel_sigma", s.accel_sigma);
  s.angular_accel_sigma = o.real("angular_accel_sigma", s.angular_accel_sigma);
  o.finish();
  return s;
}

FollowerSpec read_follower(const json& j, const std::string& path) {
  Object o(j, path);
  FollowerSpec f;
  f.name = string_value(o.required("name"), o.path("name"));
  f.initial_pose = read_pose(o.required("initial_pose"), o.path("initial_pose"));
  {
    Object c(o.required("controller"), o.path("controller"));
    const std::string type = choice(c.required("type"), c.path("type"), {"sbc", "ssc"});
    if (type == "sbc") {
      f.law = read_sbc(c);
    } else {
      f.law = read_ssc(c);
    }
    c.finish();
  }
  if (const json* schedule = o.find("schedule")) {
    f.schedule = read_schedule(*schedule, o.path("schedule"));
  }
  if (const json* via = o.find("via")) {
    if (!via->is_string() || via->get<std::string>().empty()) {
      fail(o.path("via"), *via, "must be a non-empty string (a local adapter such as \"hci1\")");
    }
    f.via = via->get<std::string>();
  }
  if (const json* limits = o.find("limits")) f.limits = read_limits(*limits, o.path("limits"));
  if (const json* link = o.find("link")) f.link = read_link(*link, o.path("link"));
  if (const json* v = o.find("stale_policy")) {
    f.stale_policy = read_stale_policy(*v, o.path("stale_policy"));
  }
  if (const json* v = o.find("stale_after")) f.stale_after = positive(*v, o.path("stale_after"));
  if (const json* v = o.find("sensing")) f.sensing = read_sensing(*v, o.path("sensing"));
  o.finish();
  validate(f, path);
  return f;
}

void check_piconet(const Scenario& s) {
  std::size_t slaves = 0;
  for (std::size_t i = 0; i < s.followers.size(); ++i) {
    const LinkSpec& link = s.followers[i].link.value_or(s.link);
    if (!std::holds_alternative<BluetoothLinkSpec>(link)) continue;
    if (++slaves > 7) {
      fail(index_path("followers", i),
           "an eighth follower on a bluetooth-br link: a piconet has at most 7 active slaves");
    }
  }
}

ClockSpec read_clock(const json& j, const std::string& path) {
  Object o(j, path);
  ClockSpec c;
  if (const json* mode = o.find("mode")) {
    c.mode = choice(*mode, o.path("mode"), {"lockstep", "realtime"}) == "lockstep"
                 ? ClockSpec::Mode::kLockstep
                 : ClockSpec::Mode::kRealtime;
  }
  if (const json* v = o.find("rate_hz")) c.rate_hz = positive(*v, o.path("rate_hz"));
  if (const json* v = o.find("stale_after")) c.stale_after = positive(*v, o.path("stale_after"));
  o.finish();
  return c;
}

TransportSpec read_transport(const json& j, const std::string& path) {
  Object o(j, path);
  TransportSpec t;
  if (const json* v = o.find("listen")) {
    const std::string listen = v->is_string() ? v->get<std::string>() : "";
    if (listen.rfind("tcp://", 0) != 0 && listen.rfind("rfcomm://", 0) != 0) {
      fail(o.path("listen"), *v,
           "must be an endpoint URI tcp://HOST:PORT or rfcomm://ADAPTER/CHANNEL");
    }
    t.listen = listen;
  }
  if (const json* v = o.find("max_followers")) {
    if (!v->is_number_integer() || v->get<long long>() < 1 || v->get<long long>() > 100000) {
      fail(o.path("max_followers"), *v, "must be an integer >= 1");
    }
    t.max_followers = static_cast<int>(v->get<long long>());
    if (t.listen.rfind("rfcomm://", 0) == 0 && t.max_followers > 7) {
      fail(o.path("max_followers"), *v, "must be <= 7 with rfcomm (a piconet has 7 active slaves)");
    }
  }
  if (const json* v = o.find("join_timeout")) t.join_timeout = positive(*v, o.path("join_timeout"));
  if (const json* v = o.find("rejoin_within")) {
    t.rejoin_within = checked(
        *v, o.path("rejoin_within"), [](double x) { return x >= 0.0 && x <= 86400.0; },
        "must be >= 0 and <= 86400 (s)");
  }
  if (const json* v = o.find("key_file")) {
    if (!v->is_string() || v->get<std::string>().empty() || v->get<std::string>().size() > 4096) {
      fail(o.path("key_file"), *v, "must be the path of a key file (a non-empty string)");
    }
    t.key_file = v->get<std::string>();
  }
  if (const json* v = o.find("insecure_listen")) {
    if (!v->is_boolean()) fail(o.path("insecure_listen"), *v, "must be true or false");
    t.insecure_listen = v->get<bool>();
  }
  o.finish();
  return t;
}

}  // namespace

// ---------------------------------------------------------------------------
// The expression reader

namespace {

class ExpressionReader {
 public:
  explicit ExpressionReader(std::string_view text) : s_(text) {}

  double parse() {
    const double value = sum();
    skip_space();
    if (i_ != s_.size()) error("an operator or the end");
    return value;
  }

 private:
  [[noreturn]] void error(const std::string& expected) const {
    std::string found = i_ < s_.size() ? std::string("'") + s_[i_] + "'" : "the end";
    throw std::invalid_argument("bad expression: expected " + expected + " at offset " +
                                std::to_string(i_) + ", found " + found);
  }

  void skip_space() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\t')) ++i_;
  }

  bool accept(char c) {
    skip_space();
    if (i_ < s_.size() && s_[i_] == c) {
      ++i_;
      return true;
    }
    return false;
  }

  double sum() {
    double value = product();
    for (;;) {
      if (accept('+')) {
        value += product();
      } else if (accept('-')) {
        value -= product();
      } else {
        return value;
      }
    }
  }

  double product() {
    double value = unary();
    for (;;) {
      if (accept('*')) {
        value *= unary();
      } else if (accept('/')) {
        skip_space();
        const std::size_t at = i_;
        const double divisor = unary();
        if (divisor == 0.0) {
          throw std::invalid_argument("bad expression: division by zero at offset " +
                                      std::to_string(at));
        }
        value /= divisor;
      } else {
        return value;
      }
    }
  }

  double unary() {
    if (accept('-')) return -unary();
    if (accept('+')) return unary();
    return primary();
  }

  double primary() {
    skip_space();
    if (accept('(')) {
      const double value = sum();
      if (!accept(')')) error("')'");
      return value;
    }
    if (s_.substr(i_, 2) == "pi") {
      const std::size_t end = i_ + 2;
      if (end == s_.size() || !std::isalnum(static_cast<unsigned char>(s_[end]))) {
        i_ = end;
        return std::numbers::pi;
      }
    }
    if (i_ < s_.size() && (std::isdigit(static_cast<unsigned char>(s_[i_])) || s_[i_] == '.')) {
      double value = 0.0;
      const auto [end, ec] = std::from_chars(s_.data() + i_, s_.data() + s_.size(), value);
      if (ec != std::errc()) error("a number");
      i_ = static_cast<std::size_t>(end - s_.data());
      return value;
    }
    error("a number, pi or '('");
  }

  std::string_view s_;
  std::size_t i_ = 0;
};

}  // namespace

double parse_real_expression(std::string_view text) {
  const double value = ExpressionReader(text).parse();
  if (!std::isfinite(value)) throw std::invalid_argument("bad expression: result is not finite");
  return value;
}

// ---------------------------------------------------------------------------
// Leadership (scenarios/README.md, "Leadership")

namespace {

/// The robot names of the scenario, and whether each is its leader.
std::set<std::string> robot_names(const Scenario& s) {
  std::set<std::string> names{s.leader.name};
  for (const auto& f : s.followers) names.insert(f.name);
  return names;
}

/// A remapped robot's law: {"controller": {...}} read as a follower's, and
/// held to validate()'s rules with the robot's own name and pose.
std::variant<SbcLaw, SscLaw> read_remap_law(const json& j, const std::string& path,
                                            const std::string& robot) {
  Object o(j, path);
  FollowerSpec f;
  f.name = robot;
  {
    Object c(o.required("controller"), o.path("controller"));
    const std::string type = choice(c.required("type"), c.path("type"), {"sbc", "ssc"});
    if (type == "sbc") {
      f.law = read_sbc(c);
    } else {
      f.law = read_ssc(c);
    }
    c.finish();
  }
  o.finish();
  validate(f, path);
  return f.law;
}

SuccessorSpec read_successor(const json& j, const std::string& path,
                             const std::set<std::string>& names) {
  SuccessorSpec s;
  if (j.is_string()) {
    s.robot = j.get<std::string>();
    if (names.count(s.robot) == 0) fail(path, j, "no such robot");
    return s;
  }
  Object o(j, path);
  const json& robot = o.required("robot");
  s.robot = string_value(robot, o.path("robot"));
  if (names.count(s.robot) == 0) fail(o.path("robot"), robot, "no such robot");
  if (const json* remap = o.find("remap")) {
    const std::string rpath = o.path("remap");
    if (!remap->is_object()) fail(rpath, *remap, "must be an object of robot name -> {controller}");
    for (const auto& [name, law] : remap->items()) {
      const std::string lpath = join_path(rpath, name);
      if (names.count(name) == 0) fail(lpath, json(name), "no such robot");
      if (name == s.robot) {
        fail(lpath, json(name), "the new master follows no one (it takes the leader's task)");
      }
      SuccessorSpec::Remap r{name, read_remap_law(law, lpath, name)};
      const bool sbc = std::holds_alternative<SbcLaw>(r.law);
      const auto leaders = sbc ? std::vector<std::string>{std::get<SbcLaw>(r.law).leader}
                               : std::vector<std::string>{std::get<SscLaw>(r.law).leader_1,
                                                          std::get<SscLaw>(r.law).leader_2};
      for (std::size_t n = 0; n < leaders.size(); ++n) {
        const std::string field =
            lpath + ".controller." + (sbc ? "leader" : (n == 0 ? "leader_1" : "leader_2"));
        if (names.count(leaders[n]) == 0) fail(field, json(leaders[n]), "no such robot");
        if (leaders[n] == name) fail(field, json(leaders[n]), "a robot cannot follow itself");
      }
      s.remap.push_back(std::move(r));
    }
  }
  if (const json* link = o.find("link")) s.link = read_link(*link, o.path("link"));
  o.finish();
  return s;
}

/// An event time: >= 0, <= duration, after the previous one.
double event_time(const json& value, const std::string& path, double previous, double duration) {
  const double t = non_negative(value, path);
  if (t > duration) fail(path, value, "must be <= duration (" + format_double(duration) + " s)");
  if (t <= previous) {
    fail(path, value, "must be after the previous entry's t (" + format_double(previous) + " s)");
  }
  return t;
}

LeadershipSpec read_leadership(const json& j, const Scenario& scenario) {
  const std::string path = "leadership";
  Object o(j, path);
  LeadershipSpec l;
  const std::set<std::string> names = robot_names(scenario);
  {
    const json& line = o.required("succession");
    const std::string lpath = o.path("succession");
    if (!line.is_array() || line.empty()) {
      fail(lpath, line, "must be a non-empty array of robot names (the line of succession)");
    }
    std::map<std::string, std::string> seen;
    for (std::size_t i = 0; i < line.size(); ++i) {
      const std::string epath = index_path(lpath, i);
      SuccessorSpec s = read_successor(line[i], epath, names);
      const auto [it, inserted] = seen.emplace(s.robot, epath);
      if (!inserted) fail(epath, json(s.robot), "already in the line (" + it->second + ")");
      l.succession.push_back(std::move(s));
    }
  }
  std::set<std::string> in_line;
  for (const auto& s : l.succession) in_line.insert(s.robot);
  if (const json* changes = o.find("changes")) {
    const std::string cpath = o.path("changes");
    if (!changes->is_array()) fail(cpath, *changes, "must be an array");
    double previous = -1.0;
    for (std::size_t i = 0; i < changes->size(); ++i) {
      Object c((*changes)[i], index_path(cpath, i));
      LeadershipChange change;
      change.t = event_time(c.required("t"), c.path("t"), previous, scenario.duration);
      previous = change.t;
      if (const json* to = c.find("to")) {
        change.to = string_value(*to, c.path("to"));
        if (in_line.count(change.to) == 0) {
          fail(c.path("to"), *to,
               "not in leadership.succession (only a robot in the line can take over)");
        }
      }
      c.finish();
      l.changes.push_back(change);
    }
  }
  if (const json* losses = o.find("losses")) {
    const std::string lpath = o.path("losses");
    if (!losses->is_array()) fail(lpath, *losses, "must be an array");
    double previous = -1.0;
    for (std::size_t i = 0; i < losses->size(); ++i) {
      Object c((*losses)[i], index_path(lpath, i));
      const double t = event_time(c.required("t"), c.path("t"), previous, scenario.duration);
      previous = t;
      c.finish();
      l.losses.push_back(t);
    }
  }
  if (const json* v = o.find("lost_after")) {
    l.lost_after = checked(
        *v, o.path("lost_after"), [](double x) { return x > 0.0 && x <= 86400.0; },
        "must be > 0 and <= 86400 (s)");
  }
  if (const json* v = o.find("old_master")) {
    l.old_master = choice(*v, o.path("old_master"), {"follow", "stop"}) == "follow"
                       ? LeadershipSpec::OldMaster::kFollow
                       : LeadershipSpec::OldMaster::kStop;
  }
  if (const json* v = o.find("keep")) {
    l.keep = choice(*v, o.path("keep"), {"geometry", "targets"}) == "geometry"
                 ? LeadershipSpec::Keep::kGeometry
                 : LeadershipSpec::Keep::kTargets;
  }
  if (const json* v = o.find("reference")) {
    l.reference = choice(*v, o.path("reference"), {"shifted", "same"}) == "shifted"
                      ? LeadershipSpec::Reference::kShifted
                      : LeadershipSpec::Reference::kSame;
  }
  if (const json* v = o.find("page_time")) {
    l.page_time = checked(
        *v, o.path("page_time"), [](double x) { return x >= 0.0 && x <= 86400.0; },
        "must be >= 0 and <= 86400 (s)");
  }
  if (const json* v = o.find("wait_for_robots")) {
    if (!v->is_boolean()) fail(o.path("wait_for_robots"), *v, "must be true or false");
    l.wait_for_robots = v->get<bool>();
  }
  if (const json* v = o.find("report_window")) {
    l.report_window = positive(*v, o.path("report_window"));
  }
  o.finish();
  for (std::size_t i = 0; i < scenario.followers.size(); ++i) {
    if (senses(scenario.followers[i])) {
      fail(index_path("followers", i) + ".sensing.mode",
           json(estimation::sensing_mode_name(scenario.followers[i].sensing->mode)),
           "a run with leadership does not sense yet (communicated only)");
    }
  }
  return l;
}

}  // namespace

// ---------------------------------------------------------------------------
// Public entry points

Scenario scenario_from_json(const json& j) {
  Object o(j, "");
  Scenario s;
  s.name = o.string("name", "scenario");
  s.description = o.string("description", "");
  s.duration = positive(o.required("duration"), "duration");
  if (const json* dt = o.find("dt")) {
    s.dt = positive(*dt, "dt");
    if (s.dt > s.duration) fail("dt", *dt, "must be <= duration");
  }
  if (s.dt > s.duration) fail("dt", s.dt, "must be <= duration");
  if (const json* c = o.find("clock")) s.clock = read_clock(*c, "clock");
  if (const json* t = o.find("transport")) s.transport = read_transport(*t, "transport");
  s.leader = read_leader(o.required("leader"), "leader");
  if (const json* followers = o.find("followers")) {
    if (!followers->is_array()) fail("followers", *followers, "must be an array");
    for (std::size_t i = 0; i < followers->size(); ++i) {
      s.followers.push_back(read_follower((*followers)[i], index_path("followers", i)));
    }
  }
  if (const json* link = o.find("link")) s.link = read_link(*link, "link");
  if (const json* v = o.find("stale_policy"))
    s.stale_policy = read_stale_policy(*v, "stale_policy");
  if (const json* v = o.find("stale_after")) s.stale_after = positive(*v, "stale_after");
  const json* leadership = o.find("leadership");
  o.finish();
  check_graph(s);
  check_piconet(s);
  check_sensing(s);
  if (leadership != nullptr) s.leadership = read_leadership(*leadership, s);
  return s;
}

Scenario load_scenario(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw ScenarioError(file.string(), ": cannot be read");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::parse_error& e) {
    throw ScenarioError(file.string(), std::string(": not valid JSON: ") + e.what());
  }
  if (j.is_object() && !j.contains("name")) j["name"] = file.stem().string();
  Scenario s = scenario_from_json(j);
  if (!s.transport.key_file.empty() && std::filesystem::path(s.transport.key_file).is_relative()) {
    s.transport.key_file = (file.parent_path() / s.transport.key_file).lexically_normal().string();
  }
  return s;
}

json to_json(const InputLimits& limits) {
  json out = json::object();
  if (limits.v_max) out["v_max"] = *limits.v_max;
  if (limits.omega_max) out["omega_max"] = *limits.omega_max;
  return out;
}

}  // namespace piconet
