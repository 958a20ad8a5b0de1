#pragma once
// The models of every leader-follower link of one run, and the order in time
// in which the frames offered to them arrive: the arithmetic that the
// simulated-time user (LinkSchedule, link_schedule.hpp: simulate() and the
// lockstep leader) and the wall-clock user (net::RealtimeLinks,
// net/realtime_link.hpp: the realtime leader) share. Times are seconds on the
// user's clock: simulated time in lockstep, the wall clock since the run's
// start in realtime. Nothing here reads a clock or sleeps.
//
// Link i is follower i's. Under `faults` a frame's fate is known when it is
// offered (FaultsLink: lost, or its arrival time); under `bluetooth-br` every
// such link is a slave of ONE piconet (BluetoothPiconet, poll order = the
// followers' order), whose turns deliver frames; under `ideal` a frame
// arrives when it is offered.
//
// Use: offer() frames at non-decreasing times t; next_by(t) before offering at
// t (or after) gives, one event at a time, what arrives by t: an event is
// either one frame of a fixed-arrival link (faults, ideal; ties in the order
// offered) or one piconet turn (every frame it completes); the fixed-arrival
// frame first when both are due at the same time.

#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <queue>
#include <vector>

#include "common/link/bluetooth_piconet.hpp"
#include "common/link/faults_link.hpp"
#include "common/link/link_spec.hpp"
#include "common/scenario.hpp"

namespace piconet::link {

inline constexpr std::size_t kFrameHeader = 4;  ///< acl/PROTOCOL.md section 1

/// Per follower link, over the run.
struct LinkStats {
  long messages = 0;       ///< offered, both ways (relays included)
  long lost = 0;           ///< never arrived
  long resent = 0;         ///< packets sent again (bluetooth-br ARQ)
  double busy_time = 0.0;  ///< time the link carried this link's bytes [s]
};

/// Each follower's link spec: its own, else the scenario's.
std::vector<LinkSpec> link_specs(const Scenario& scenario);

class LinkModels {
 public:
  /// One spec per follower link; link i's generator is seeded with
  /// link_seed(spec seed, i).
  explicit LinkModels(std::vector<LinkSpec> specs);

  std::size_t size() const { return specs_.size(); }
  const LinkSpec& spec(std::size_t i) const { return specs_[i]; }
  bool ideal(std::size_t i) const { return std::holds_alternative<IdealLink>(specs_[i]); }
  /// Whether every link is ideal.
  bool all_ideal() const { return all_ideal_; }

  /// Offers a frame of `frame_bytes` (the 4-byte header included) on link i
  /// in direction `way` at time t; `id` names it in the arrivals. Returns
  /// false when it is lost already (faults: a loss draw, a disconnect); it
  /// then never arrives.
  bool offer(std::size_t i, Way way, double t, std::size_t frame_bytes, std::uint64_t id);

  struct Arrival {
    std::uint64_t id;
    double time;  ///< when it arrives [s]
  };
  /// When the next event is due [s]; +inf when nothing is in flight.
  double next_time() const;
  /// The next event's arrivals when it is due by t, else nothing (see the
  /// header comment); a piconet turn may complete no frame (a lost packet).
  /// Returns false when no event is due by t.
  bool next_by(double t, std::vector<Arrival>& arrivals);

  /// Link i's statistics (the piconet's resends and busy time included).
  LinkStats stats(std::size_t i) const;

 private:
  struct Pending {
    double arrival;
    std::uint64_t id;
    std::uint64_t order;  ///< ties: the order offered
    bool operator>(const Pending& o) const {
      return arrival != o.arrival ? arrival > o.arrival : order > o.order;
    }
  };

  std::vector<LinkSpec> specs_;
  bool all_ideal_ = true;
  std::vector<std::optional<FaultsLink>> faults_;
  std::vector<std::optional<std::size_t>> slave_;  ///< link -> piconet slave
  std::unique_ptr<BluetoothPiconet> piconet_;
  std::vector<LinkStats> stats_;
  std::uint64_t offered_ = 0;
  std::priority_queue<Pending, std::vector<Pending>, std::greater<>> pending_;
};

}  // namespace piconet::link
