// The reply budget (leader/reply_budget.hpp, PROTOCOL.md section 9): the
// largest state a follower can send, recomputed by hand from PROTOCOL.md's
// example, and the budget's arithmetic.
#include "leader/reply_budget.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>

#include "acl/codec.hpp"

namespace piconet::leader {
namespace {

const acl::AgentIdentifier kF2{"f2", {}, {}, {}};
const acl::AgentIdentifier kLeader{"leader", {}, {}, {}};

/// PROTOCOL.md section 4's state of f2 with every number at its longest
/// text, :commanded added and k = steps = 2000: written out by hand.
std::string largest_f2_state_by_hand() {
  const std::string d = "-2.2250738585072014e-308";
  return "(inform :sender (agent-identifier :name f2) :receiver (set (agent-identifier :name "
         "leader)) :content \"(state :k 2000 :t " +
         d + " :sent " + d + " :status tracking :robot (robot :name f2 :x " + d + " :y " + d +
         " :theta " + d + " :v " + d + " :omega " + d + ") :commanded (twist :v " + d + " :omega " +
         d +
         "))\" :language fipa-sl :ontology piconet-formation :protocol fipa-subscribe "
         ":conversation-id formation-f2 :in-reply-to step-2000)";
}

TEST(LargestStateFrame, IsTheProtocolsExampleWithEveryNumberAtItsLongest) {
  const std::string by_hand = largest_f2_state_by_hand();
  // The figures PROTOCOL.md section 9 states.
  EXPECT_EQ(by_hand.size(), 570u);
  EXPECT_EQ(
      largest_state_frame(kF2, kLeader, "formation-f2", 2000, acl::Representation::kString, false),
      4 + by_hand.size());
  EXPECT_EQ(
      largest_state_frame(kF2, kLeader, "formation-f2", 2000, acl::Representation::kString, true),
      4 + by_hand.size() + 40);
  const std::string bit_efficient =
      acl::encode_as(acl::parse_message(by_hand), acl::Representation::kBitEfficient);
  EXPECT_EQ(largest_state_frame(kF2, kLeader, "formation-f2", 2000,
                                acl::Representation::kBitEfficient, false),
            4 + bit_efficient.size());
  // PROTOCOL.md section 4's own state of f2 (434 bytes) fits, with room.
  EXPECT_LT(4 + 434u, largest_state_frame(kF2, kLeader, "formation-f2", 2000,
                                          acl::Representation::kString, false));
}

TEST(LargestStateFrame, GrowsWithTheNamesAndTheConversation) {
  const std::size_t base =
      largest_state_frame(kF2, kLeader, "formation-f2", 2000, acl::Representation::kString, false);
  // The follower's name is written twice (:sender and the content's robot).
  const acl::AgentIdentifier longer{"f2-with-a-longer-name", {}, {}, {}};
  EXPECT_EQ(largest_state_frame(longer, kLeader, "formation-f2", 2000, acl::Representation::kString,
                                false),
            base + 2 * (longer.name.size() - 2));
  EXPECT_EQ(largest_state_frame(kF2, kLeader, "formation-f2-0123456789", 2000,
                                acl::Representation::kString, false),
            base + 11);
  // :k and :in-reply-to step-K: the run's last step.
  EXPECT_EQ(largest_state_frame(kF2, kLeader, "formation-f2", 2000000, acl::Representation::kString,
                                false),
            base + 2 * 3);
}

TEST(LargestStateFrame, NoDoubleHasALongerTextThanTheOneUsed) {
  // Shortest round-trip text (std::to_chars, as piconet writes) and 17
  // significant digits (%.17g, which other writers may use) of random bit
  // patterns and of the extremes: never more than 24 characters.
  std::mt19937_64 random(12);
  char buf[64];
  const auto longest = [&](double x) {
    const auto shortest = std::to_chars(buf, buf + sizeof buf, x);
    const std::size_t a = static_cast<std::size_t>(shortest.ptr - buf);
    const int b = std::snprintf(buf, sizeof buf, "%.17g", x);
    return std::max<std::size_t>(a, static_cast<std::size_t>(b));
  };
  EXPECT_EQ(longest(-2.2250738585072014e-308), 24u);
  for (int n = 0; n < 200000; ++n) {
    const double x = std::bit_cast<double>(random());
    if (!std::isfinite(x)) continue;
    ASSERT_LE(longest(x), 24u) << x;
  }
  for (const double x : {5e-324, -5e-324, 1.7976931348623157e308, -1.7976931348623157e308,
                         -1.2345678901234567e-100, 1e21, -1e22}) {
    EXPECT_LE(longest(x), 24u) << x;
  }
}

TEST(ReplyBudget, EachStepAddsItsBudgetAndAtMostTwoStepsAreHeld) {
  ReplyBudget b(1000, 2);
  EXPECT_EQ(b.per_step(), 1000u);
  EXPECT_EQ(b.left(), 2000u);  // full at join
  EXPECT_TRUE(b.spend(600));
  EXPECT_EQ(b.left(), 1400u);
  b.on_step_sent();
  EXPECT_EQ(b.left(), 2000u);  // capped at two steps' worth
  EXPECT_FALSE(b.spend(2001));
  EXPECT_EQ(b.left(), 2000u);  // a refused frame takes nothing
  EXPECT_TRUE(b.spend(2000));
  EXPECT_EQ(b.left(), 0u);
  EXPECT_FALSE(b.spend(1));
  b.on_step_sent();
  EXPECT_EQ(b.left(), 1000u);
  EXPECT_TRUE(b.spend(1000));
  // A follower answering one state a step never runs out.
  for (int k = 0; k < 1000; ++k) {
    b.on_step_sent();
    ASSERT_TRUE(b.spend(700)) << k;
  }
}

TEST(ReplyBudget, RealtimeHoldsOneSecondsWorthSoThatAStalledLinksRepliesPass) {
  EXPECT_EQ(held_steps(false, 50.0), 2u);
  EXPECT_EQ(held_steps(true, 50.0), 50u);
  EXPECT_EQ(held_steps(true, 0.5), 2u);
  EXPECT_EQ(held_steps(true, 99.5), 100u);
  // 50 Hz: the link stalls for a second, then hands over the 50 replies it
  // held at once; the next second's replies come one a step again.
  ReplyBudget b(1148, held_steps(true, 50.0));
  for (int k = 0; k < 50; ++k) b.on_step_sent();
  for (int n = 0; n < 50; ++n) ASSERT_TRUE(b.spend(574)) << n;
  for (int k = 0; k < 500; ++k) {
    b.on_step_sent();
    ASSERT_TRUE(b.spend(574)) << k;
  }
  // A padded 64 KiB state is over a second's worth at 50 Hz (57,400 bytes).
  EXPECT_FALSE(b.spend(65540));
}

}  // namespace
}  // namespace piconet::leader
