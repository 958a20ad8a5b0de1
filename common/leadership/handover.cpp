#include "common/leadership/handover.hpp"

#include <algorithm>
#include <functional>
#include <utility>
#include <vector>

#include "common/formation/relative.hpp"

namespace piconet::leadership {
namespace {

const FollowerSpec* own_spec(const Scenario& scenario, const std::string& name) {
  for (const auto& f : scenario.followers) {
    if (f.name == name) return &f;
  }
  return nullptr;  // the scenario's leader
}

double castor_offset(const std::variant<SbcLaw, SscLaw>& law) {
  if (const auto* sbc = std::get_if<SbcLaw>(&law)) return sbc->target.d;
  return std::get<SscLaw>(law).target.d;
}

/// SBC on `leader` at the follower's separation and bearing of now (Eq. 6),
/// the separation at least 2 d.
SbcLaw kept_geometry(const std::string& leader, const Pose& leader_pose, const Pose& follower,
                     double d, formation::SbcGains gains) {
  const formation::SeparationBearing now = formation::separation_bearing(leader_pose, follower, d);
  SbcLaw law;
  law.leader = leader;
  law.target.d = d;
  law.target.l_d = std::max(now.l, 2.0 * d);
  law.target.phi_d = now.phi;
  law.gains = gains;
  return law;
}

std::string path_of(std::size_t successor) {
  return "leadership.succession[" + std::to_string(successor) + "]";
}

}  // namespace

std::optional<std::size_t> next_in_line(const LeadershipSpec& spec, const std::string& master,
                                        const std::string& preferred,
                                        const std::set<std::string>& formation) {
  const auto& line = spec.succession;
  auto place = [&](const std::string& name) -> std::size_t {
    for (std::size_t j = 0; j < line.size(); ++j) {
      if (line[j].robot == name) return j;
    }
    return line.size();
  };
  auto available = [&](std::size_t j) {
    return line[j].robot != master && formation.count(line[j].robot) > 0;
  };
  std::size_t from = 0;
  if (!preferred.empty()) {
    from = place(preferred);
  } else if (const std::size_t m = place(master); m < line.size()) {
    from = m + 1;
  }
  for (std::size_t j = from; j < line.size(); ++j) {
    if (available(j)) return j;
  }
  return std::nullopt;
}

std::variant<TrackingTask, PostureTask> shifted_task(
    const std::variant<TrackingTask, PostureTask>& task, Point delta, double delay) {
  auto out = task;
  if (auto* tracking = std::get_if<TrackingTask>(&out)) {
    for (HarmonicAxis* axis : {&tracking->trajectory.x, &tracking->trajectory.y}) {
      axis->offset -= axis->rate * delay;
      axis->phase -= axis->frequency * delay;
    }
    tracking->trajectory.x.offset += delta.x;
    tracking->trajectory.y.offset += delta.y;
  } else {
    auto& posture = std::get<PostureTask>(out);
    posture.goal.x += delta.x;
    posture.goal.y += delta.y;
  }
  return out;
}

double wait_of(const LeadershipSpec& spec, const Scenario& formation) {
  if (!spec.wait_for_robots) return 0.0;
  return spec.page_time * static_cast<double>(formation.followers.size());
}

Scenario handover_formation(const Scenario& scenario, const Scenario& current,
                            const Handover& handover, const std::map<std::string, Pose>& poses) {
  const LeadershipSpec& spec = *scenario.leadership;
  const SuccessorSpec& entry = spec.succession.at(handover.successor);
  const std::string path = path_of(handover.successor);
  const std::string& s = entry.robot;
  const std::string& m = current.leader.name;
  const Pose& p_s = poses.at(s);
  const Pose& p_m = poses.at(m);

  const FollowerSpec* s_current = nullptr;
  for (const auto& f : current.followers) {
    if (f.name == s) s_current = &f;
  }
  if (s_current == nullptr) {
    throw ScenarioError(path, ": " + s + " is not in the formation (it cannot take over)");
  }

  Scenario next = current;
  next.leader.name = s;
  next.leader.initial_pose = p_s;
  const FollowerSpec* s_own = own_spec(scenario, s);
  next.leader.limits = s_own ? s_own->limits : scenario.leader.limits;
  next.leader.task = spec.reference == LeadershipSpec::Reference::kShifted
                         ? shifted_task(current.leader.task, Point{p_s.x - p_m.x, p_s.y - p_m.y})
                         : current.leader.task;
  if (auto* tracking = std::get_if<TrackingTask>(&next.leader.task)) tracking->xi_0.reset();

  auto remap_of = [&](const std::string& name) -> const SuccessorSpec::Remap* {
    for (const auto& r : entry.remap) {
      if (r.robot == name) return &r;
    }
    return nullptr;
  };

  next.followers.clear();
  std::vector<const FollowerSpec*> staying;
  FollowerSpec old_master;
  if (handover.old_master_follows && handover.out.count(m) == 0) {
    const FollowerSpec* own = own_spec(scenario, m);
    if (own != nullptr) {
      old_master = *own;
    } else {
      old_master.name = m;
      old_master.limits = scenario.leader.limits;
    }
    const double d = own ? castor_offset(own->law) : castor_offset(s_current->law);
    old_master.law = kept_geometry(s, p_s, p_m, d, formation::SbcGains{});
    old_master.schedule.clear();
    staying.push_back(&old_master);
  }
  for (const auto& f : current.followers) {
    if (f.name != s && handover.out.count(f.name) == 0) staying.push_back(&f);
  }
  const bool m_stays = !staying.empty() && staying.front() == &old_master;

  for (const FollowerSpec* from : staying) {
    FollowerSpec f = *from;
    f.initial_pose = poses.at(f.name);
    if (entry.link) f.link = entry.link;
    if (const auto* r = remap_of(f.name)) {
      f.law = r->law;
      f.schedule.clear();
    } else if (from != &old_master) {
      const bool geometry = spec.keep == LeadershipSpec::Keep::kGeometry;
      if (auto* sbc = std::get_if<SbcLaw>(&f.law)) {
        if (sbc->leader == m) {
          if (geometry) {
            f.law = kept_geometry(s, p_s, f.initial_pose, sbc->target.d, sbc->gains);
            f.schedule.clear();
          } else {
            sbc->leader = s;
          }
        }
      } else {
        auto& ssc = std::get<SscLaw>(f.law);
        const bool first = ssc.leader_1 == m;
        const bool second = ssc.leader_2 == m;
        // Keeping the geometry: the separation from S of now, and the
        // bearing that picks the formation point.
        const formation::SeparationBearing now =
            formation::separation_bearing(p_s, f.initial_pose, ssc.target.d);
        if (first && ssc.leader_2 != s) {
          ssc.leader_1 = s;
          if (geometry) {
            ssc.target.l_1d = std::max(now.l, 2.0 * ssc.target.d);
            if (ssc.phi_1d) ssc.phi_1d = now.phi;
            f.schedule.clear();
          }
        }
        if (second && ssc.leader_1 != s) {
          ssc.leader_2 = s;
          if (geometry) {
            ssc.target.l_2d = std::max(now.l, 2.0 * ssc.target.d);
            if (ssc.phi_2d) ssc.phi_2d = now.phi;
            f.schedule.clear();
          }
        }
        if ((first && ssc.leader_2 == s) || (second && ssc.leader_1 == s)) {
          if (!m_stays) {
            // Both of its robots would be S: SBC on S at the separation its
            // law gave S and its bearing of now.
            const double l = first ? ssc.target.l_2d : ssc.target.l_1d;
            SbcLaw sbc = kept_geometry(s, p_s, f.initial_pose, ssc.target.d,
                                       formation::SbcGains{ssc.gains.k_1, ssc.gains.k_2});
            if (!geometry) sbc.target.l_d = l;
            f.law = sbc;
            f.schedule.clear();
          }  // else M stays in its place: it follows S now
        }
      }
    }
    next.followers.push_back(std::move(f));
  }

  if (const double wait = wait_of(spec, next); wait > 0.0) {
    const Point none{0.0, 0.0};
    next.leader.task = shifted_task(next.leader.task, none, wait);
  }

  // Every robot followed is in the new formation, and no cycle.
  std::map<std::string, std::size_t> index;
  for (std::size_t i = 0; i < next.followers.size(); ++i) index[next.followers[i].name] = i;
  for (const auto& f : next.followers) {
    for (const auto& name : leaders_of(f)) {
      if (name != s && index.count(name) == 0) {
        throw ScenarioError(path, ": after the handover to " + s + ", " + f.name +
                                      " would follow " + name + ", which is not in the formation");
      }
      if (name == f.name) {
        throw ScenarioError(
            path, ": after the handover to " + s + ", " + f.name + " would follow itself");
      }
    }
  }
  enum class Mark { kNew, kOnPath, kDone };
  std::vector<Mark> mark(next.followers.size(), Mark::kNew);
  std::function<void(std::size_t)> visit = [&](std::size_t i) {
    mark[i] = Mark::kOnPath;
    for (const auto& name : leaders_of(next.followers[i])) {
      const auto it = index.find(name);
      if (it == index.end()) continue;  // the master
      if (mark[it->second] == Mark::kOnPath) {
        throw ScenarioError(path, ": after the handover to " + s +
                                      ", the formation graph has a cycle through " +
                                      next.followers[i].name + " and " + name);
      }
      if (mark[it->second] == Mark::kNew) visit(it->second);
    }
    mark[i] = Mark::kDone;
  };
  for (std::size_t i = 0; i < next.followers.size(); ++i) {
    if (mark[i] == Mark::kNew) visit(i);
  }
  return next;
}

}  // namespace piconet::leadership
