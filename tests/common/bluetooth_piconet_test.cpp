#include "common/link/bluetooth_piconet.hpp"

#include <gtest/gtest.h>

#include <vector>

namespace piconet::link {
namespace {

BluetoothPiconet piconet(std::size_t slaves, double per = 0.0, std::uint64_t seed = 1) {
  BluetoothLinkSpec spec;
  spec.packet_error_rate = per;
  std::vector<std::uint64_t> seeds;
  for (std::size_t i = 0; i < slaves; ++i) seeds.push_back(seed + i);
  return BluetoothPiconet(std::vector<BluetoothLinkSpec>(slaves, spec), seeds);
}

/// Runs turns until `id` arrives; its time.
double arrival(BluetoothPiconet& p, std::uint64_t id) {
  for (int n = 0; n < 10000; ++n) {
    for (const auto& a : p.run_turn()) {
      if (a.id == id) return a.time;
    }
  }
  return -1;
}

TEST(BluetoothPiconet, A420ByteFrameNeedsTwoDh5Packets) {
  BluetoothLinkSpec largest;
  largest.policy = BtPacketPolicy::kLargest;
  EXPECT_EQ(packets_for(largest, 420), (std::vector<BtPacket>{BtPacket::kDH5, BtPacket::kDH5}));
  // 420 + 4 + 5 = 429 bytes: DH5 (339) and the remaining 94 in a DH3.
  EXPECT_EQ(packets_for(BluetoothLinkSpec{}, 420),
            (std::vector<BtPacket>{BtPacket::kDH5, BtPacket::kDH3}));
  BluetoothLinkSpec dm;
  dm.packets = {BtPacket::kDM1, BtPacket::kDM3, BtPacket::kDM5};
  EXPECT_EQ(packets_for(dm, 420).size(), 2U);  // 224 + 205 (DM5 twice)
}

// README "Link models": seven slaves each with a step (424 bytes framed) down and a
// state (438) up: round 1 carries one DH5 each way per slave (7 x 10 slots),
// round 2 the rest in one DH3 each way (7 x 6 slots): 112 slots = 70 ms.
TEST(BluetoothPiconet, SevenSlaveRoundLengthIsTheReadmes) {
  BluetoothPiconet p = piconet(7);
  for (std::size_t s = 0; s < 7; ++s) {
    p.send(s, Way::kDown, 0.0, 424, 2 * s);
    p.send(s, Way::kUp, 0.0, 438, 2 * s + 1);
  }
  double last = 0;
  int turns = 0;
  while (std::isfinite(p.next_event_time())) {
    for (const auto& a : p.run_turn()) last = std::max(last, a.time);
    ++turns;
    if (turns == 7) {
      EXPECT_EQ(p.slot(), 70);
    }  // one round: 7 x (DH5 + DH5)
  }
  EXPECT_EQ(turns, 14);
  EXPECT_EQ(p.slot(), 112);
  EXPECT_DOUBLE_EQ(last, 112 * 625e-6);
}

TEST(BluetoothPiconet, SlaveAnswersOnlyAfterBeingPolled) {
  BluetoothPiconet p = piconet(3);
  p.send(2, Way::kUp, 0.0, 10, 9);  // 19 bytes: one DH1
  // Turns of slaves 0 and 1 are idle (POLL + NULL, 2 slots each); slave 2 is
  // polled in slot 4 and answers in slot 5.
  EXPECT_DOUBLE_EQ(arrival(p, 9), 6 * 625e-6);
}

TEST(BluetoothPiconet, LostPacketArrivesOneRoundLater) {
  // Find a seed whose first draw loses the packet and whose second does not.
  for (std::uint64_t seed = 1; seed < 100; ++seed) {
    BluetoothPiconet p = piconet(7, 0.5, seed);
    BluetoothPiconet q = piconet(7, 0.0, seed);
    p.send(0, Way::kDown, 0.0, 10, 1);
    q.send(0, Way::kDown, 0.0, 10, 1);
    const double a = arrival(p, 1);
    const double b = arrival(q, 1);
    EXPECT_DOUBLE_EQ(b, 625e-6);
    if (p.stats(0).lost == 1) {
      // the next turn of slave 0 follows 7 turns later: one data DH1 + NULL,
      // then six idle turns (2 slots each): the round is 14 slots.
      EXPECT_DOUBLE_EQ(a, b + 14 * 625e-6);
      return;
    }
  }
  FAIL() << "no seed lost the first packet";
}

TEST(BluetoothPiconet, SeedReproducesAndAnotherDiffers) {
  const auto run = [](std::uint64_t seed) {
    BluetoothPiconet p = piconet(3, 0.3, seed);
    std::vector<double> times;
    for (std::uint64_t i = 0; i < 60; ++i) {
      p.send(i % 3, Way::kDown, 0.001 * static_cast<double>(i), 400, i);
    }
    while (std::isfinite(p.next_event_time())) {
      for (const auto& a : p.run_turn()) times.push_back(a.time);
    }
    return times;
  };
  EXPECT_EQ(run(5), run(5));
  EXPECT_NE(run(5), run(6));
}

}  // namespace
}  // namespace piconet::link
