#include "common/leadership/master_watch.hpp"

#include <algorithm>
#include <utility>

namespace piconet::leadership {

using nlohmann::json;

std::optional<std::size_t> change_successor(const LeadershipSpec& spec,
                                            const LeadershipChange& change,
                                            const std::string& master,
                                            const std::set<std::string>& formation,
                                            bool master_lost, std::string* why) {
  const auto skip = [&](const char* reason) -> std::optional<std::size_t> {
    if (why) *why = reason;
    return std::nullopt;
  };
  if (master_lost) return skip("the master is lost");
  if (change.to == master) return skip("already the master");
  const auto j = next_in_line(spec, master, change.to, formation);
  if (!j) return skip("no one left in line");
  return j;
}

json period_entry(const Scenario& run, const std::string& master, long first, long end,
                  const json& links) {
  json entry = {{"robot", master},
                {"from", run.time(first)},
                {"to", run.time(std::max(first, end - 1))},
                {"steps", end - first}};
  if (!links.is_null()) entry["links"] = links;
  return entry;
}

std::vector<TraceRow> standing_rows(const Scenario& run, const Pose& pose, long first, long end,
                                    const std::string& master, std::optional<long> lost_from) {
  std::vector<TraceRow> rows;
  for (long k = first; k < end; ++k) {
    TraceRow row;
    row.k = k;
    row.t = run.time(k);
    row.pose = pose;
    row.master = lost_from && k >= *lost_from ? kNoMaster : master;
    rows.push_back(std::move(row));
  }
  return rows;
}

MasterWatch::MasterWatch(const Scenario& run, const Scenario& formation, long first,
                         bool after_handover, ScheduleIndex schedule, std::set<std::string> out)
    : run_(run),
      spec_(*run.leadership),
      master_(formation.leader.name),
      first_(first),
      out_(std::move(out)),
      schedule_(schedule),
      after_handover_(after_handover) {
  formation_.insert(master_);
  for (const auto& f : formation.followers) formation_.insert(f.name);
  const double t0 = run.time(first);
  const std::size_t n = formation.followers.size();
  // After a handover the new master pages its robots one after the other.
  connected_.assign(n, t0);
  if (after_handover) {
    for (std::size_t i = 0; i < n; ++i) {
      connected_[i] += static_cast<double>(i + 1) * spec_.page_time;
    }
  }
  heard_ = connected_;  // a robot not yet paged has not heard
  held_before_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    held_before_[i].assign(leaders_of(formation.followers[i]).size(), -1);
  }
  // With wait_for_robots the new master stands still until it has paged
  // its last robot.
  const double wait = after_handover ? wait_of(spec_, formation) : 0.0;
  waits_ = wait > 0.0;
  moves_from_ = t0 + wait;
}

void MasterWatch::page(link::LockstepLinks& links) const {
  if (!after_handover_ || !(spec_.page_time > 0.0)) return;
  for (std::size_t i = 0; i < connected_.size(); ++i) links.connect_from(i, connected_[i]);
}

std::optional<Due> MasterWatch::before_step(long k) {
  const double t = run_.time(k);
  for (; schedule_.next_loss < spec_.losses.size() && spec_.losses[schedule_.next_loss] <= t;
       ++schedule_.next_loss) {
    if (!lost_from_) {  // a loss while the master is lost already finds no master
      lost_from_ = k;
      lost_at_ = spec_.losses[schedule_.next_loss];
    }
  }
  for (;
       schedule_.next_change < spec_.changes.size() && spec_.changes[schedule_.next_change].t <= t;
       ++schedule_.next_change) {
    const LeadershipChange& change = spec_.changes[schedule_.next_change];
    std::string why;
    const auto j =
        change_successor(spec_, change, master_, formation_, lost_from_.has_value(), &why);
    if (!j) {
      skipped_.push_back({{"t", change.t},
                          {"to", change.to.empty() ? json(nullptr) : json(change.to)},
                          {"why", why}});
      continue;
    }
    Due due{Handover{*j, spec_.old_master == LeadershipSpec::OldMaster::kFollow, out_, k},
            HandoverRecord{t, k, master_, spec_.succession[*j].robot, "scheduled", {}, {}}};
    if (!due.handover.old_master_follows) due.handover.out.insert(master_);
    ++schedule_.next_change;
    return due;
  }
  return std::nullopt;
}

bool MasterWatch::halted(long k) const {
  return (lost_from_ && k >= *lost_from_) || (waits_ && run_.time(k) < moves_from_);
}

std::optional<Due> MasterWatch::after_step(long k, const link::LockstepLinks& links) {
  // The silence check: no follower has received anything new from the
  // master (a newer state of some robot it follows: the master's own or one
  // it relayed) for longer than lost_after. What counts is when it arrived
  // (t_k), not how old it is: a slow link is not a silent one. A robot the
  // new master has not paged yet does not count.
  const double t = run_.time(k);
  bool silent = !orphaned_;
  bool anyone = false;
  double last_heard = run_.time(first_);
  for (std::size_t i = 0; i < held_before_.size(); ++i) {
    const auto& now = links.use(i).held;
    if (now != held_before_[i]) heard_[i] = t;
    held_before_[i] = now;
    if (t < connected_[i]) continue;
    anyone = true;
    last_heard = std::max(last_heard, heard_[i]);
    if (!(t - heard_[i] > spec_.lost_after)) silent = false;
  }
  if (!(silent && anyone)) return std::nullopt;
  std::set<std::string> remaining = formation_;
  remaining.erase(master_);
  constexpr std::size_t kNone = static_cast<std::size_t>(-1);  // no successor
  const std::size_t j =
      k < run_.steps() ? next_in_line(spec_, master_, "", remaining).value_or(kNone) : kNone;
  HandoverRecord lost{run_.time(k + 1), k + 1,     master_, "", lost_from_ ? "lost" : "silent",
                      lost_at_,         last_heard};
  if (j != kNone) {
    lost.to = spec_.succession[j].robot;
    Due due{Handover{j, false, out_, k + 1}, lost};
    due.handover.out.insert(master_);
    return due;
  }
  // No one left to take over (or the run ends): the formation goes on
  // without a master.
  orphaned_ = true;
  if (!lost_from_) lost_from_ = k + 1;
  orphaned_records_.push_back(lost);
  return std::nullopt;
}

const std::string& MasterWatch::master_at(long k) const {
  return lost_from_ && k >= *lost_from_ ? kNoMaster : master_;
}

const std::string& MasterWatch::master() const { return master_; }

}  // namespace piconet::leadership
