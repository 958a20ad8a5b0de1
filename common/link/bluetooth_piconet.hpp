#pragma once
// The `bluetooth-br` link model: the timing of the leader's Bluetooth BR/EDR
// piconet (Bluetooth Core Specification, baseband chapter), in simulated time.
//
// - Time is cut into 625 us slots from t = 0; slot n starts at n * 625 us.
// - The master (the leader) serves its slaves (the followers on bluetooth-br
//   links) in turn, in a fixed poll order: the followers' scenario order.
//   A turn for slave s starts in an even slot: the master sends one packet
//   addressed to s (data if s's downlink queue holds a frame sent by the
//   turn's start, else a 1-slot POLL); s answers in the slot right after the
//   master's packet with one packet (data if its uplink queue holds a frame
//   sent by then, else a 1-slot NULL). A slave never sends unaddressed.
// - A data packet takes 1, 3 or 5 slots (DM1/DH1 17/27 bytes, DM3/DH3
//   121/183, DM5/DH5 224/339): the type from the link's allowed types and its
//   policy (BtPacketPolicy). A frame of B bytes is B + 4 (L2CAP basic header:
//   length, channel id) + 5 (RFCOMM UIH frame: address, control, length 2
//   bytes, FCS; we count the 2-byte length form) bytes of baseband payload,
//   cut into as many packets as it needs, one per turn and direction.
// - A data packet is lost with the link's packet_error_rate (one draw from the
//   slave's std::mt19937_64 per data packet sent); ARQ sends it again in the
//   slave's next turn. POLL and NULL packets are never lost.
// - A frame arrives at the end of the slot in which its last packet ends.
// - Idle turns (POLL + NULL, 2 slots) continue while nothing is queued.
//
// The turn's length depends on what is queued at its start, not on the loss
// draws, so next_event_time() can say when the next turn ends before the
// turn is committed with run_turn().

#include <cstddef>
#include <cstdint>
#include <deque>
#include <limits>
#include <random>
#include <vector>

#include "common/link/faults_link.hpp"
#include "common/link/link_spec.hpp"

namespace piconet::link {

inline constexpr double kSlot = 625e-6;  ///< [s], Core Specification baseband chapter
inline constexpr std::size_t kL2capHeader = 4;
inline constexpr std::size_t kRfcommHeader = 5;

/// The packets a frame of `bytes` (before the L2CAP and RFCOMM headers) takes
/// under the spec's types and policy, in order.
std::vector<BtPacket> packets_for(const BluetoothLinkSpec& spec, std::size_t bytes);

class BluetoothPiconet {
 public:
  /// One spec per slave, in poll order; `seeds` the generators' seeds.
  BluetoothPiconet(std::vector<BluetoothLinkSpec> slaves, std::vector<std::uint64_t> seeds);

  std::size_t slaves() const { return slaves_.size(); }
  /// Queues a frame of `bytes` (before L2CAP and RFCOMM) sent at `sent` [s].
  void send(std::size_t slave, Way way, double sent, std::size_t bytes, std::uint64_t id);

  /// When the next turn ends [s]; +inf when nothing is queued.
  double next_event_time() const;
  struct Arrival {
    std::uint64_t id;
    std::size_t slave;
    Way way;
    double time;
  };
  /// Commits the next turn; the frames it completed.
  std::vector<Arrival> run_turn();

  struct Stats {
    long packets = 0;     ///< data packets sent, both ways
    long lost = 0;        ///< of them lost (each is sent again)
    long busy_slots = 0;  ///< slots its data packets took
  };
  const Stats& stats(std::size_t slave) const { return slaves_[slave].stats; }
  /// The slot the next turn starts in (for tests).
  std::int64_t slot() const { return slot_; }

 private:
  struct Frame {
    std::uint64_t id;
    double sent;
    std::size_t left;  ///< baseband payload bytes not yet received
  };
  struct Slave {
    BluetoothLinkSpec spec;
    std::mt19937_64 engine;
    std::deque<Frame> queue[2];
    Stats stats;
  };
  struct Turn {
    std::int64_t start = 0;
    std::size_t cursor = 0;
    int down_slots = 1;
    int up_slots = 1;
    bool down_data = false;
    bool up_data = false;
  };
  /// The next turn from the committed cursor, without drawing; false when
  /// nothing is queued.
  bool plan(Turn& turn) const;
  /// Whether `s`'s queue in `way` holds a frame sent by slot `at`.
  bool ready(const Slave& s, Way way, std::int64_t at) const;
  BtPacket next_packet(const Slave& s, Way way) const;

  std::vector<Slave> slaves_;
  std::int64_t slot_ = 0;   ///< start of the next turn
  std::size_t cursor_ = 0;  ///< the slave it polls
};

}  // namespace piconet::link
