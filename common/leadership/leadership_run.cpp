#include "common/leadership/leadership_run.hpp"

#include <algorithm>
#include <cstddef>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/leadership/handover.hpp"
#include "common/link/lockstep_links.hpp"
#include "common/recorder.hpp"
#include "common/robot_model.hpp"

namespace piconet::leadership {
namespace {

using nlohmann::json;

/// No successor.
constexpr std::size_t kNone = static_cast<std::size_t>(-1);

/// Mean and max of the formation errors of every row with t in [from, to).
json window_stats(const std::vector<std::vector<TraceRow>>& rows, double from, double to) {
  double sum = 0.0;
  double max = 0.0;
  long count = 0;
  for (const auto& robot : rows) {
    for (const auto& r : robot) {
      if (r.t < from || r.t >= to || !r.formation_error) continue;
      sum += *r.formation_error;
      max = std::max(max, *r.formation_error);
      ++count;
    }
  }
  if (count == 0) return json{{"rows", 0}};
  return json{{"rows", count}, {"mean", sum / static_cast<double>(count)}, {"max", max}};
}

}  // namespace

SimulationResult simulate_leadership(const Scenario& scenario, const link::MessageSizer& sizer) {
  const LeadershipSpec& spec = *scenario.leadership;
  const long n = scenario.steps();
  const double dt = scenario.dt;

  // Robots in the scenario's order: the leader, then the followers.
  std::vector<std::string> names{scenario.leader.name};
  for (const auto& f : scenario.followers) names.push_back(f.name);
  std::map<std::string, std::size_t> index;
  for (std::size_t r = 0; r < names.size(); ++r) index[names[r]] = r;
  std::map<std::string, Pose> poses;
  poses[scenario.leader.name] = scenario.leader.initial_pose;
  for (const auto& f : scenario.followers) poses[f.name] = f.initial_pose;

  std::vector<std::vector<TraceRow>> rows(names.size());
  for (auto& r : rows) r.reserve(static_cast<std::size_t>(std::max(n, 0L)) + 1);
  std::set<std::string> out;
  std::vector<CollisionRecord> collisions;
  std::vector<HandoverRecord> handovers;
  json masters = json::array();
  json skipped = json::array();
  std::size_t next_change = 0;
  std::size_t next_loss = 0;

  Scenario current = scenario;
  long k = 0;
  while (k <= n) {
    const long first = k;
    const std::string master = current.leader.name;
    LeaderModel leader(current.leader, dt, first);
    const std::size_t count = current.followers.size();
    std::vector<FollowerModel> followers;
    for (const auto& f : current.followers) {
      followers.emplace_back(f, dt);
      followers.back().restart(first, f.initial_pose);
    }
    Recorder recorder(current, first);
    link::LockstepLinks links(current, sizer);
    // After a handover the new master pages its robots one after the other.
    std::vector<double> connected(current.followers.size(), scenario.time(first));
    if (first > 0 || !handovers.empty()) {
      for (std::size_t i = 0; i < connected.size(); ++i) {
        connected[i] += static_cast<double>(i + 1) * spec.page_time;
        if (spec.page_time > 0.0) links.connect_from(i, connected[i]);
      }
    }
    std::set<std::string> formation{master};
    for (const auto& f : current.followers) formation.insert(f.name);

    std::optional<long> lost_from;          // the step the master was lost (scheduled)
    std::optional<double> lost_at;          // that loss's time
    bool orphaned = false;                  // lost with no one to take over
    std::vector<double> heard = connected;  // a robot not yet paged has not heard
    // With wait_for_robots the new master stands still until it has paged
    // its last robot.
    const double wait = first > 0 || !handovers.empty() ? wait_of(spec, current) : 0.0;
    const double moves_from = scenario.time(first) + wait;
    if (wait > 0.0) leader.halt();
    std::vector<std::vector<long>> held_before(count);  // the held steps after the step before
    for (std::size_t i = 0; i < count; ++i) {
      held_before[i].assign(leaders_of(current.followers[i]).size(), -1);
    }
    std::optional<Handover> due;
    HandoverRecord record;
    std::vector<formation::RobotState> state(1 + count);
    std::vector<formation::RobotState> used;
    std::vector<formation::RobotState> truth;
    long end = first;  // one past the last step recorded
    for (long kk = first; kk <= n; ++kk) {
      const double t = scenario.time(kk);
      for (; next_loss < spec.losses.size() && spec.losses[next_loss] <= t; ++next_loss) {
        if (!lost_from) {  // a loss while the master is lost already finds no master
          lost_from = kk;
          lost_at = spec.losses[next_loss];
          leader.halt();
        }
      }
      for (; next_change < spec.changes.size() && spec.changes[next_change].t <= t; ++next_change) {
        const LeadershipChange& change = spec.changes[next_change];
        const bool already = change.to == master;
        const std::size_t j =
            lost_from || already ? kNone
                                 : next_in_line(spec, master, change.to, formation).value_or(kNone);
        if (j == kNone) {
          skipped.push_back({{"t", change.t},
                             {"to", change.to.empty() ? json(nullptr) : json(change.to)},
                             {"why", lost_from ? "the master is lost"
                                     : already ? "already the master"
                                               : "no one left in line"}});
          continue;
        }
        due = Handover{j, spec.old_master == LeadershipSpec::OldMaster::kFollow, out, kk};
        if (!due->old_master_follows) due->out.insert(master);
        record = {t, kk, master, spec.succession[j].robot, "scheduled", {}, {}};
        ++next_change;
        break;
      }
      if (due) break;

      if (wait > 0.0 && !lost_from && t >= moves_from) leader.resume();
      leader.compute(kk);
      state[0] = leader.state();
      recorder.record_leader(leader);
      const auto act = [&](std::size_t i, const link::LinkUse& use) {
        const auto& from = recorder.leaders_of(i);
        truth.clear();
        for (const std::size_t j : from) truth.push_back(state[j]);
        FollowerModel& f = followers[i];
        step_on_link(kk, t, scenario.dt, f, links, i, use, truth, used);
        recorder.record_follower(i, f, truth, LinkColumns{use.age, stale_action_name(use.action)});
        state[1 + i] = f.state();
        return state[1 + i];
      };
      if (lost_from) {
        links.starve(kk, act);
      } else {
        links.step(kk, state[0], act);
      }
      end = kk + 1;

      // The silence check: no follower has received anything new from the
      // master (a newer state of some robot it follows: the master's own or
      // one it relayed) for longer than lost_after. What counts is when it
      // arrived (t_k), not how old it is: a slow link is not a silent one.
      // A robot the new master has not paged yet does not count.
      bool silent = !orphaned;
      bool anyone = false;
      double last_heard = scenario.time(first);
      for (std::size_t i = 0; i < count; ++i) {
        const auto& now = links.use(i).held;
        if (now != held_before[i]) heard[i] = t;
        held_before[i] = now;
        if (t < connected[i]) continue;
        anyone = true;
        last_heard = std::max(last_heard, heard[i]);
        if (!(t - heard[i] > spec.lost_after)) silent = false;
      }
      silent = silent && anyone;
      if (silent) {
        const std::string why = lost_from ? "lost" : "silent";
        std::set<std::string> remaining = formation;
        remaining.erase(master);
        const std::size_t j =
            kk < n ? next_in_line(spec, master, "", remaining).value_or(kNone) : kNone;
        HandoverRecord lost{scenario.time(kk + 1), kk + 1, master, "", why, lost_at, last_heard};
        if (j != kNone) {
          due = Handover{j, false, out, kk + 1};
          due->out.insert(master);
          lost.to = spec.succession[j].robot;
          record = lost;
        } else {
          // No one left to take over (or the run ends): the formation goes
          // on without a master.
          orphaned = true;
          if (!lost_from) {
            lost_from = kk + 1;
            leader.halt();
          }
          handovers.push_back(lost);
        }
      }
      if (kk < n) {
        leader.advance();
        for (auto& f : followers) f.advance();
      }
      if (due) break;
    }

    // This formation's rows, with the master column; the rows of the robots
    // that are out, standing still.
    std::vector<RobotRun> runs = recorder.take_runs();
    for (auto& run : runs) {
      auto& to = rows[index.at(run.name)];
      for (auto& row : run.rows) {
        row.master = lost_from && row.k >= *lost_from ? kNoMaster : master;
        to.push_back(std::move(row));
      }
    }
    for (const auto& name : out) {
      for (long kk = first; kk < end; ++kk) {
        TraceRow row;
        row.k = kk;
        row.t = scenario.time(kk);
        row.pose = poses.at(name);
        row.master = lost_from && kk >= *lost_from ? kNoMaster : master;
        rows[index.at(name)].push_back(std::move(row));
      }
    }
    {
      const RunSummary s = recorder.summary("lockstep");
      collisions.insert(collisions.end(), s.collisions.begin(), s.collisions.end());
    }
    json period = {{"robot", master},
                   {"from", scenario.time(first)},
                   {"to", scenario.time(std::max(first, end - 1))},
                   {"steps", end - first}};
    if (link::has_link_model(current)) period["links"] = links.summary();
    masters.push_back(std::move(period));

    poses[master] = leader.pose();
    for (const auto& f : followers) poses[f.name()] = f.pose();
    if (!due) break;
    handovers.push_back(record);
    current = handover_formation(scenario, current, *due, poses);
    out = due->out;
    k = due->k;
  }

  return leadership_result(scenario, std::move(rows), std::move(masters), handovers,
                           std::move(skipped), std::move(collisions));
}

json HandoverRecord::to_json() const {
  json j = {{"t", t},
            {"k", k},
            {"from", from},
            {"to", to.empty() ? json(nullptr) : json(to)},
            {"why", why}};
  if (lost_at) j["lost_at"] = *lost_at;
  if (last_heard) j["last_heard"] = *last_heard;
  j["gap"] = why == "scheduled" ? 0.0 : t - last_heard.value_or(t);
  return j;
}

HandoverRecord HandoverRecord::from_json(const json& j) {
  HandoverRecord h;
  h.t = j.at("t").get<double>();
  h.k = j.at("k").get<long>();
  h.from = j.at("from").get<std::string>();
  if (!j.at("to").is_null()) h.to = j.at("to").get<std::string>();
  h.why = j.at("why").get<std::string>();
  if (j.contains("lost_at")) h.lost_at = j.at("lost_at").get<double>();
  if (j.contains("last_heard")) h.last_heard = j.at("last_heard").get<double>();
  return h;
}

SimulationResult leadership_result(const Scenario& scenario,
                                   std::vector<std::vector<TraceRow>> rows, json masters,
                                   const std::vector<HandoverRecord>& handovers, json skipped,
                                   std::vector<CollisionRecord> collisions) {
  const LeadershipSpec& spec = *scenario.leadership;
  std::vector<std::string> names{scenario.leader.name};
  std::vector<std::string> controllers{controller_name(scenario.leader)};
  std::vector<InputLimits> limits{scenario.leader.limits};
  for (const auto& f : scenario.followers) {
    names.push_back(f.name);
    controllers.push_back(controller_name(f));
    limits.push_back(f.limits);
  }
  SimulationResult result;
  RunSummary& s = result.summary;
  s.scenario = scenario.name;
  s.dt = scenario.dt;
  s.duration = scenario.duration;
  s.steps = scenario.steps();
  s.clock = "lockstep";
  for (std::size_t r = 0; r < names.size(); ++r) {
    RunningRobotSummary stats;
    for (const auto& row : rows[r]) stats.add(row);
    s.robots.push_back(stats.summary(names[r], controllers[r], limits[r]));
  }
  std::sort(collisions.begin(), collisions.end(),
            [](const CollisionRecord& a, const CollisionRecord& b) { return a.k < b.k; });
  s.collisions = collisions;

  json line = json::array();
  for (const auto& e : spec.succession) line.push_back(e.robot);
  json list = json::array();
  for (const auto& h : handovers) {
    json j = h.to_json();
    const double w = spec.report_window;
    j["formation_error"] = {{"window", w},
                            {"before", window_stats(rows, h.t - w, h.t)},
                            {"after", window_stats(rows, h.t, h.t + w)}};
    list.push_back(std::move(j));
  }
  s.extra["leadership"] = {{"succession", line},
                           {"lost_after", spec.lost_after},
                           {"masters", std::move(masters)},
                           {"handovers", list},
                           {"skipped_changes", std::move(skipped)}};

  for (std::size_t r = 0; r < names.size(); ++r) {
    result.robots.push_back({names[r], controllers[r], std::move(rows[r])});
  }
  return result;
}

ScheduleIndex resume_schedule(const Scenario& scenario, long k, bool scheduled,
                              const std::string& old_master,
                              const std::set<std::string>& old_formation) {
  const LeadershipSpec& spec = *scenario.leadership;
  ScheduleIndex index;
  // Everything due by t_{k-1} was acted on (or skipped) before step k.
  const auto due_by = [&](double t) { return k > 0 && t <= scenario.time(k - 1); };
  while (index.next_loss < spec.losses.size() && due_by(spec.losses[index.next_loss])) {
    ++index.next_loss;
  }
  while (index.next_change < spec.changes.size() && due_by(spec.changes[index.next_change].t)) {
    ++index.next_change;
  }
  if (!scheduled) return index;
  // At step k simulate_leadership() skips the changes no one can act on,
  // then makes the handover of the first it can.
  const double t = scenario.time(k);
  for (std::size_t c = index.next_change; c < spec.changes.size() && spec.changes[c].t <= t; ++c) {
    const LeadershipChange& change = spec.changes[c];
    if (change.to == old_master) continue;
    if (next_in_line(spec, old_master, change.to, old_formation)) {
      index.next_change = c + 1;
      return index;
    }
  }
  return index;
}

}  // namespace piconet::leadership
