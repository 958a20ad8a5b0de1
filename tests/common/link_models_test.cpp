// LinkModels (common/link/link_models.hpp): the order in time of the frames
// offered to a run's links, driven by a clock of the test's own (plain
// seconds): the arithmetic that the lockstep schedule and the wall-clock
// layer share.
#include "common/link/link_models.hpp"

#include <limits>
#include <vector>

#include <gtest/gtest.h>

namespace piconet::link {
namespace {

std::vector<LinkModels::Arrival> all_by(LinkModels& m, double t) {
  std::vector<LinkModels::Arrival> out, event;
  while (m.next_by(t, event)) out.insert(out.end(), event.begin(), event.end());
  return out;
}

FaultsLinkSpec delayed(double delay) {
  FaultsLinkSpec f;
  f.delay = delay;
  return f;
}

TEST(LinkModels, NothingInFlightIsNeverDue) {
  LinkModels m({IdealLink{}, delayed(0.01)});
  EXPECT_EQ(m.next_time(), std::numeric_limits<double>::infinity());
  std::vector<LinkModels::Arrival> a;
  EXPECT_FALSE(m.next_by(1e9, a));
  EXPECT_FALSE(m.all_ideal());
  EXPECT_TRUE(LinkModels({IdealLink{}}).all_ideal());
}

TEST(LinkModels, FixedArrivalsComeInTimeOrderTiesInOfferOrder) {
  LinkModels m({IdealLink{}, delayed(0.010), delayed(0.005)});
  ASSERT_TRUE(m.offer(1, Way::kDown, 1.000, 100, 10));  // at 1.010
  ASSERT_TRUE(m.offer(2, Way::kDown, 1.000, 100, 11));  // at 1.005
  ASSERT_TRUE(m.offer(0, Way::kUp, 1.005, 100, 12));    // at 1.005, offered later
  EXPECT_DOUBLE_EQ(m.next_time(), 1.005);
  EXPECT_TRUE(all_by(m, 1.004).empty());
  const auto a = all_by(m, 1.010);
  ASSERT_EQ(a.size(), 3u);
  EXPECT_EQ(a[0].id, 11u);
  EXPECT_EQ(a[1].id, 12u);
  EXPECT_EQ(a[2].id, 10u);
  EXPECT_DOUBLE_EQ(a[2].time, 1.010);
  EXPECT_EQ(m.stats(1).messages, 1);
}

TEST(LinkModels, ALostFrameIsSaidSoAtOnceAndCounted) {
  FaultsLinkSpec f;
  f.disconnects = {{0.0, 1.0}};
  LinkModels m({f});
  EXPECT_FALSE(m.offer(0, Way::kDown, 0.5, 100, 1));
  EXPECT_TRUE(m.offer(0, Way::kDown, 1.5, 100, 2));
  EXPECT_EQ(m.stats(0).lost, 1);
  EXPECT_EQ(m.stats(0).messages, 2);
}

// Two slaves: frames queued at t = 0 are carried in turns from slot 0; the
// first turn (slave 0, DH1 down, NULL up) ends at slot 2 with its frame
// (1 + 4 + 5 = 10 bytes: one DH1); a turn's arrivals come as one event.
TEST(LinkModels, PiconetTurnsDeliverOnTheSlotGrid) {
  LinkModels m({BluetoothLinkSpec{}, IdealLink{}, BluetoothLinkSpec{}});
  ASSERT_TRUE(m.offer(0, Way::kDown, 0.0, 1, 1));
  ASSERT_TRUE(m.offer(2, Way::kUp, 0.0, 1, 2));
  EXPECT_DOUBLE_EQ(m.next_time(), 2 * kSlot);
  std::vector<LinkModels::Arrival> event;
  EXPECT_FALSE(m.next_by(2 * kSlot - 1e-9, event));
  ASSERT_TRUE(m.next_by(2 * kSlot, event));
  ASSERT_EQ(event.size(), 1u);
  EXPECT_EQ(event[0].id, 1u);
  EXPECT_DOUBLE_EQ(event[0].time, 1 * kSlot);  // the end of the DH1 in slot 0
  // Slave 1 (link 2): POLL in slot 2, its DH1 in slot 3.
  ASSERT_TRUE(m.next_by(1.0, event));
  ASSERT_EQ(event.size(), 1u);
  EXPECT_EQ(event[0].id, 2u);
  EXPECT_DOUBLE_EQ(event[0].time, 4 * kSlot);
  EXPECT_EQ(m.stats(2).messages, 1);
  EXPECT_NEAR(m.stats(2).busy_time, kSlot, 1e-15);
}

}  // namespace
}  // namespace piconet::link
