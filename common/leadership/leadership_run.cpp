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
#include "common/leadership/master_watch.hpp"
#include "common/link/lockstep_links.hpp"
#include "common/recorder.hpp"
#include "common/robot_model.hpp"

namespace piconet::leadership {
namespace {

using nlohmann::json;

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

  Scenario current = scenario;
  ScheduleIndex schedule;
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
    MasterWatch watch(scenario, current, first, first > 0 || !handovers.empty(), schedule, out);
    watch.page(links);
    std::optional<Due> due;
    std::vector<formation::RobotState> state(1 + count);
    std::vector<formation::RobotState> used;
    std::vector<formation::RobotState> truth;
    long end = first;  // one past the last step recorded
    for (long kk = first; kk <= n; ++kk) {
      const double t = scenario.time(kk);
      due = watch.before_step(kk);
      if (due) break;
      watch.halted(kk) ? leader.halt() : leader.resume();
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
      if (watch.lost_from() && kk >= *watch.lost_from()) {
        links.starve(kk, act);
      } else {
        links.step(kk, state[0], act);
      }
      end = kk + 1;
      due = watch.after_step(kk, links);
      if (kk < n) {
        leader.advance();
        for (auto& f : followers) f.advance();
      }
      if (due) break;
    }
    handovers.insert(handovers.end(), watch.orphaned().begin(), watch.orphaned().end());
    skipped.insert(skipped.end(), watch.skipped().begin(), watch.skipped().end());
    schedule = watch.schedule();

    // This formation's rows, with the master column; the rows of the robots
    // that are out, standing still.
    std::vector<RobotRun> runs = recorder.take_runs();
    for (auto& run : runs) {
      auto& to = rows[index.at(run.name)];
      for (auto& row : run.rows) {
        row.master = watch.master_at(row.k);
        to.push_back(std::move(row));
      }
    }
    for (const auto& name : out) {
      auto standing =
          standing_rows(scenario, poses.at(name), first, end, master, watch.lost_from());
      auto& to = rows[index.at(name)];
      to.insert(to.end(), std::make_move_iterator(standing.begin()),
                std::make_move_iterator(standing.end()));
    }
    {
      const RunSummary s = recorder.summary("lockstep");
      collisions.insert(collisions.end(), s.collisions.begin(), s.collisions.end());
    }
    masters.push_back(
        period_entry(scenario, master, first, end,
                     link::has_link_model(current) ? links.summary() : json(nullptr)));

    poses[master] = leader.pose();
    for (const auto& f : followers) poses[f.name()] = f.pose();
    if (!due) break;
    handovers.push_back(due->record);
    current = handover_formation(scenario, current, due->handover, poses);
    out = due->handover.out;
    k = due->handover.k;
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
    if (change_successor(spec, spec.changes[c], old_master, old_formation, false)) {
      index.next_change = c + 1;
      return index;
    }
  }
  return index;
}

}  // namespace piconet::leadership
