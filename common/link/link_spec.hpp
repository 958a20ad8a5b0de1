#pragma once
// What a scenario says about its links (scenarios/README.md, "link"): the
// model of each leader-follower link and what a follower does when the
// states it is given grow old. The models themselves: faults_link.hpp,
// bluetooth_piconet.hpp; their use in a run: link_schedule.hpp.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

namespace piconet {

/// A message arrives when it is sent, always (today's behaviour).
struct IdealLink {};

/// A closed-open interval of simulated time [from, to) [s].
struct TimeInterval {
  double from = 0.0;
  double to = 0.0;
};

/// Seeded faults on one link (common/link/faults_link.hpp).
struct FaultsLinkSpec {
  std::uint64_t seed = 1;
  double loss_down = 0.0;           ///< probability a leader -> follower message is lost, [0, 1)
  double loss_up = 0.0;             ///< probability a follower -> leader message is lost, [0, 1)
  double delay = 0.0;               ///< fixed one-way delay [s], >= 0
  double jitter = 0.0;              ///< extra delay uniform in [0, jitter) [s], >= 0
  std::optional<double> bandwidth;  ///< bytes/s each direction; none = unlimited
  std::vector<TimeInterval> disconnects;  ///< sorted, disjoint
};

/// Bluetooth BR baseband packet types (Core Specification, baseband chapter).
enum class BtPacket { kDM1, kDH1, kDM3, kDH3, kDM5, kDH5 };
struct BtPacketInfo {
  const char* name;
  int slots;    ///< 625 us slots the packet occupies
  int payload;  ///< user payload bytes it carries at most
};
BtPacketInfo packet_info(BtPacket type);

/// How the baseband picks a packet for the bytes left of a frame.
enum class BtPacketPolicy {
  kFit,      ///< the largest allowed type while the rest does not fit, then the
             ///< one of fewest slots that holds the rest (ties: more payload)
  kLargest,  ///< always the allowed type of the largest payload
};

/// One slave's link of the leader's Bluetooth BR piconet
/// (common/link/bluetooth_piconet.hpp).
struct BluetoothLinkSpec {
  std::uint64_t seed = 1;
  double packet_error_rate = 0.0;  ///< probability a data packet is lost (and resent), [0, 1)
  std::vector<BtPacket> packets = {BtPacket::kDH1, BtPacket::kDH3, BtPacket::kDH5};
  BtPacketPolicy policy = BtPacketPolicy::kFit;
};

using LinkSpec = std::variant<IdealLink, FaultsLinkSpec, BluetoothLinkSpec>;

/// "ideal", "faults", "bluetooth-br".
std::string link_model_name(const LinkSpec& link);

/// What a follower does at t_k when the oldest state it holds of a robot it
/// follows is older than stale_after.
enum class StalePolicy {
  kHold,         ///< keep the input of its previous step
  kBrake,        ///< (v, omega) = (0, 0)
  kExtrapolate,  ///< the law on each followed state dead-reckoned to t_k
};
std::string stale_policy_name(StalePolicy policy);

/// What a follower did at t_k under a link model (the trace's stale_action):
/// the first three are its StalePolicy's.
enum class StaleAction {
  kHold,         ///< "hold": some followed state older than stale_after
  kBrake,        ///< "brake": likewise
  kExtrapolate,  ///< "extrapolate": likewise
  kFresh,        ///< "fresh": every followed state at most stale_after old
  kWaiting,      ///< "waiting": no state received yet of some followed robot
};
std::string stale_action_name(StaleAction action);
StaleAction stale_action_of(StalePolicy policy);

}  // namespace piconet
