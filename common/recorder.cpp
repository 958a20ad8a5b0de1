#include "common/recorder.hpp"

#include <algorithm>
#include <cassert>
#include <map>

#include "common/formation/collision.hpp"

namespace piconet {

Recorder::Recorder(const Scenario& scenario, RowRetention retention)
    : Recorder(scenario, 0, retention) {}

Recorder::Recorder(const Scenario& scenario, long first_step, RowRetention retention)
    : scenario_(scenario.name),
      dt_(scenario.dt),
      duration_(scenario.duration),
      steps_(scenario.steps()),
      first_step_(first_step),
      retention_(retention) {
  const std::size_t count = 1 + scenario.followers.size();
  runs_.resize(count);
  recorded_.resize(count, 0);
  limits_.resize(count);
  stats_.resize(count);
  ideal_.resize(count);
  runs_[0] = {scenario.leader.name, controller_name(scenario.leader), {}};
  limits_[0] = scenario.leader.limits;
  ideal_[0] = scenario.leader.initial_pose;
  std::map<std::string, std::size_t> index;
  index[scenario.leader.name] = 0;
  for (std::size_t i = 0; i < scenario.followers.size(); ++i) {
    const FollowerSpec& f = scenario.followers[i];
    runs_[1 + i] = {f.name, controller_name(f), {}};
    limits_[1 + i] = f.limits;
    ideal_[1 + i] = f.initial_pose;
    index[f.name] = 1 + i;
  }
  inputs_.resize(scenario.followers.size());
  for (std::size_t i = 0; i < scenario.followers.size(); ++i) {
    for (const auto& name : piconet::leaders_of(scenario.followers[i])) {
      inputs_[i].push_back(index.at(name));
    }
  }
  const auto rows = static_cast<std::size_t>(std::max(steps_ - first_step_, 0L)) + 1;
  if (retention_ == RowRetention::kAll) {
    for (auto& r : runs_) r.rows.reserve(rows);
  }
  leader_ideal_.reserve(rows);
}

void Recorder::record_leader(const LeaderModel& leader) {
  if (retention_ == RowRetention::kNewest) runs_[0].rows.clear();
  runs_[0].rows.push_back(leader.row());
  if (!master_.empty()) runs_[0].rows.back().master = master_;
  ++recorded_[0];
  stats_[0].add(runs_[0].rows.back());
  if (sink_) sink_->row(0, runs_[0].rows.back());
  leader_ideal_.push_back(leader.desired_pose());
  ideal_[0] = leader.desired_pose();
}

Pose Recorder::ideal_of(std::size_t robot, long k) const {
  if (robot != 0) return ideal_[robot];
  assert(!leader_ideal_.empty());
  const auto last = static_cast<long>(leader_ideal_.size()) - 1;
  return leader_ideal_[static_cast<std::size_t>(std::clamp(k - first_step_, 0L, last))];
}

void Recorder::record_follower(std::size_t i, const FollowerModel& follower,
                               std::span<const formation::RobotState> given,
                               const LinkColumns& link) {
  const std::vector<std::size_t>& inputs = inputs_[i];
  assert(given.size() == inputs.size());
  const long k = follower.step();
  given_ideal_.clear();
  for (const std::size_t j : inputs) given_ideal_.push_back(ideal_of(j, k));
  RobotRun& run = runs_[1 + i];
  FollowerModel::Record record = follower.record(given_ideal_);
  if (retention_ == RowRetention::kNewest) run.rows.clear();
  run.rows.push_back(std::move(record.row));
  ++recorded_[1 + i];
  TraceRow& row = run.rows.back();
  row.data_age = link.data_age;
  row.stale_action = link.stale_action;
  if (!master_.empty()) row.master = master_;
  stats_[1 + i].add(row);
  if (sink_) sink_->row(1 + i, row);
  ideal_[1 + i] = record.ideal_pose;
  const double t = static_cast<double>(k) * dt_;
  for (std::size_t n = 0; n < inputs.size(); ++n) {
    const auto v = formation::check_collision_at(runs_[inputs[n]].name, given[n].pose, run.name,
                                                 record.castor, follower.d());
    if (v && v->by > kCollisionTolerance) {
      collisions_.add(k, t, v->robot_a, v->robot_b, v->l, v->limit);
    }
  }
}

RunSummary Recorder::summary(const std::string& clock) const {
  RunSummary s;
  s.scenario = scenario_;
  s.dt = dt_;
  s.duration = duration_;
  s.steps = steps_;
  s.clock = clock;
  for (std::size_t r = 0; r < runs_.size(); ++r) {
    s.robots.push_back(stats_[r].summary(runs_[r].name, runs_[r].controller, limits_[r]));
  }
  s.collisions = collisions_.records();
  return s;
}

std::vector<RobotTrace> Recorder::traces() const {
  std::vector<RobotTrace> out;
  for (const auto& r : runs_) out.push_back({r.name, r.rows});
  return out;
}

std::vector<RobotRun> Recorder::take_runs() { return std::move(runs_); }

}  // namespace piconet
