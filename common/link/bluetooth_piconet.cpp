#include "common/link/bluetooth_piconet.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "common/link/seeded_uniform.hpp"

namespace piconet::link {
namespace {

double slot_time(std::int64_t slot) { return static_cast<double>(slot) * kSlot; }

/// The allowed type for `left` bytes under the policy.
BtPacket pick(const BluetoothLinkSpec& spec, std::size_t left) {
  assert(!spec.packets.empty());
  BtPacket largest = spec.packets.front();
  for (const BtPacket p : spec.packets) {
    if (packet_info(p).payload > packet_info(largest).payload) largest = p;
  }
  if (spec.policy == BtPacketPolicy::kLargest) return largest;
  std::optional<BtPacket> best;
  for (const BtPacket p : spec.packets) {
    const auto info = packet_info(p);
    if (static_cast<std::size_t>(info.payload) < left) continue;
    if (!best || info.slots < packet_info(*best).slots ||
        (info.slots == packet_info(*best).slots && info.payload > packet_info(*best).payload)) {
      best = p;
    }
  }
  return best.value_or(largest);
}

}  // namespace

std::vector<BtPacket> packets_for(const BluetoothLinkSpec& spec, std::size_t bytes) {
  std::vector<BtPacket> out;
  std::size_t left = bytes + kL2capHeader + kRfcommHeader;
  while (left > 0) {
    const BtPacket p = pick(spec, left);
    out.push_back(p);
    left -= std::min(left, static_cast<std::size_t>(packet_info(p).payload));
  }
  return out;
}

BluetoothPiconet::BluetoothPiconet(std::vector<BluetoothLinkSpec> slaves,
                                   std::vector<std::uint64_t> seeds) {
  assert(slaves.size() == seeds.size() && !slaves.empty());
  for (std::size_t i = 0; i < slaves.size(); ++i) {
    slaves_.push_back(Slave{slaves[i], std::mt19937_64(seeds[i]), {}, {}});
  }
}

void BluetoothPiconet::send(std::size_t slave, Way way, double sent, std::size_t bytes,
                            std::uint64_t id) {
  slaves_[slave].queue[static_cast<std::size_t>(way)].push_back(
      {id, sent, bytes + kL2capHeader + kRfcommHeader});
}

bool BluetoothPiconet::ready(const Slave& s, Way way, std::int64_t at) const {
  const auto& q = s.queue[static_cast<std::size_t>(way)];
  return !q.empty() && q.front().sent <= slot_time(at);
}

BtPacket BluetoothPiconet::next_packet(const Slave& s, Way way) const {
  return pick(s.spec, s.queue[static_cast<std::size_t>(way)].front().left);
}

bool BluetoothPiconet::plan(Turn& turn) const {
  double first = std::numeric_limits<double>::infinity();
  for (const auto& s : slaves_) {
    for (const auto& q : s.queue) {
      if (!q.empty()) first = std::min(first, q.front().sent);
    }
  }
  if (!std::isfinite(first)) return false;
  const auto n = static_cast<std::int64_t>(slaves_.size());
  std::int64_t start = slot_;
  std::int64_t cursor = static_cast<std::int64_t>(cursor_);
  // Skip idle turns (2 slots each) while every queued frame is sent later.
  if (first > slot_time(start + 1)) {
    auto skip =
        static_cast<std::int64_t>(std::floor((first / kSlot - static_cast<double>(start)) / 2.0));
    skip = std::max<std::int64_t>(skip - 1, 0);
    start += 2 * skip;
    cursor = (cursor + skip) % n;
  }
  for (;;) {
    const Slave& s = slaves_[static_cast<std::size_t>(cursor)];
    turn.start = start;
    turn.cursor = static_cast<std::size_t>(cursor);
    turn.down_data = ready(s, Way::kDown, start);
    turn.down_slots = turn.down_data ? packet_info(next_packet(s, Way::kDown)).slots : 1;
    turn.up_data = ready(s, Way::kUp, start + turn.down_slots);
    turn.up_slots = turn.up_data ? packet_info(next_packet(s, Way::kUp)).slots : 1;
    if (turn.down_data || turn.up_data) return true;
    start += 2;
    cursor = (cursor + 1) % n;
  }
}

double BluetoothPiconet::next_event_time() const {
  Turn turn;
  if (!plan(turn)) return std::numeric_limits<double>::infinity();
  return slot_time(turn.start + turn.down_slots + turn.up_slots);
}

std::vector<BluetoothPiconet::Arrival> BluetoothPiconet::run_turn() {
  Turn turn;
  std::vector<Arrival> out;
  if (!plan(turn)) return out;
  Slave& s = slaves_[turn.cursor];
  const auto carry = [&](Way way, int slots, std::int64_t end) {
    auto& q = s.queue[static_cast<std::size_t>(way)];
    const BtPacket p = next_packet(s, way);
    ++s.stats.packets;
    s.stats.busy_slots += slots;
    if (uniform01(s.engine) < s.spec.packet_error_rate) {
      ++s.stats.lost;
      return;
    }
    Frame& f = q.front();
    f.left -= std::min(f.left, static_cast<std::size_t>(packet_info(p).payload));
    if (f.left == 0) {
      out.push_back({f.id, turn.cursor, way, slot_time(end)});
      q.pop_front();
    }
  };
  if (turn.down_data) carry(Way::kDown, turn.down_slots, turn.start + turn.down_slots);
  if (turn.up_data) {
    carry(Way::kUp, turn.up_slots, turn.start + turn.down_slots + turn.up_slots);
  }
  slot_ = turn.start + turn.down_slots + turn.up_slots;
  cursor_ = (turn.cursor + 1) % slaves_.size();
  return out;
}

}  // namespace piconet::link
