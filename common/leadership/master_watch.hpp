#pragma once
// What a master's period decides step by step (common/leadership/
// leadership_run.hpp, "At each step k"): the losses and changes due before
// a step, the silence check after it, the paging and waiting of a master
// that took over. simulate_leadership() and the lockstep master of a piconet
// of processes (leader/lockstep_clock.hpp) both run their periods with it,
// so that they decide alike to the bit.

#include <cstddef>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/leadership/handover.hpp"
#include "common/leadership/leadership_run.hpp"
#include "common/link/lockstep_links.hpp"
#include "common/scenario.hpp"
#include "common/trace.hpp"

namespace piconet::leadership {

/// A handover a period makes: to whom (Handover) and its record.
struct Due {
  Handover handover;
  HandoverRecord record;
};

class MasterWatch {
 public:
  /// The period of `formation` (its leader the master) in the run `run`,
  /// from step `first`; after a handover (`after_handover`) the master pages
  /// its robots and may wait for them; `schedule` is the first change and
  /// loss still to act on; `out` the robots out of the formation.
  MasterWatch(const Scenario& run, const Scenario& formation, long first, bool after_handover,
              ScheduleIndex schedule, std::set<std::string> out);

  /// Connects each follower's link when its master pages it (page_time).
  void page(link::LockstepLinks& links) const;
  /// Before step k: the losses due (the master is lost from k), then the
  /// changes due (the skipped ones listed). A handover due makes step k the
  /// next formation's first: returned, and step k is not run here.
  std::optional<Due> before_step(long k);
  /// Whether the master stands still at step k (lost, or waiting for its
  /// robots): LeaderModel::halt(), else resume().
  bool halted(long k) const;
  /// After step k: the silence check on what each follower holds (`links`'
  /// use(i).held). A master silent for longer than lost_after hands over to
  /// the next in line from step k + 1 (returned), or with no one left is
  /// lost from step k + 1 (orphaned()).
  std::optional<Due> after_step(long k, const link::LockstepLinks& links);

  /// The step from which no robot is master (the master column's "-").
  std::optional<long> lost_from() const { return lost_from_; }
  /// The master of step k's rows ("-" from lost_from()).
  const std::string& master_at(long k) const;
  const std::string& master() const;
  const ScheduleIndex& schedule() const { return schedule_; }
  const nlohmann::json& skipped() const { return skipped_; }
  /// The losses with no one left to take over (summary.json's handovers).
  const std::vector<HandoverRecord>& orphaned() const { return orphaned_records_; }

 private:
  const Scenario& run_;
  const LeadershipSpec& spec_;
  std::string master_;
  long first_;
  std::set<std::string> formation_;  ///< the master and its followers
  std::set<std::string> out_;
  ScheduleIndex schedule_;
  bool after_handover_;
  std::vector<double> connected_;  ///< when each follower is paged [s]
  std::vector<double> heard_;      ///< when each last received something new [s]
  std::vector<std::vector<long>> held_before_;
  double moves_from_;  ///< the master stands still before (wait_for_robots)
  bool waits_;
  std::optional<long> lost_from_;
  std::optional<double> lost_at_;
  bool orphaned_ = false;
  std::vector<HandoverRecord> orphaned_records_;
  nlohmann::json skipped_ = nlohmann::json::array();
};

/// The successor a change at its time goes to, or none: the change is
/// skipped (`why` says why: the master is lost, already the master, no one
/// left in line). `master_lost`: the master is lost at that step.
std::optional<std::size_t> change_successor(const LeadershipSpec& spec,
                                            const LeadershipChange& change,
                                            const std::string& master,
                                            const std::set<std::string>& formation,
                                            bool master_lost, std::string* why = nullptr);

/// A period as summary.json's leadership.masters lists it (`links`: its
/// links' summary, under a link model; null otherwise).
nlohmann::json period_entry(const Scenario& run, const std::string& master, long first, long end,
                            const nlohmann::json& links);

/// The rows of a robot out of the formation standing at `pose` over steps
/// first .. end - 1, the master column `master` before `lost_from`, "-" from
/// it (MasterWatch::master_at()).
std::vector<TraceRow> standing_rows(const Scenario& run, const Pose& pose, long first, long end,
                                    const std::string& master, std::optional<long> lost_from);

}  // namespace piconet::leadership
