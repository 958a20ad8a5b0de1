// The 22 communicative acts of SC00037 and message equality.
#include "acl/message.hpp"

#include <gtest/gtest.h>

#include <set>
#include <string>

namespace piconet::acl {
namespace {

TEST(Performative, NamesAreTheTwentyTwoActsOfSC00037) {
  // Written out from SC00037 section 2, independently of the table in message.cpp.
  const std::set<std::string> expected{
      "accept-proposal",  "agree",     "cancel",          "cfp",       "confirm",
      "disconfirm",       "failure",   "inform",          "inform-if", "inform-ref",
      "not-understood",   "propagate", "propose",         "proxy",     "query-if",
      "query-ref",        "refuse",    "reject-proposal", "request",   "request-when",
      "request-whenever", "subscribe"};
  std::set<std::string> seen;
  for (int i = 0; i <= static_cast<int>(Performative::kSubscribe); ++i) {
    const auto p = static_cast<Performative>(i);
    const std::string name(to_string(p));
    seen.insert(name);
    EXPECT_EQ(performative_from_string(name), p) << name;
  }
  EXPECT_EQ(seen, expected);
  EXPECT_EQ(to_string(Performative::kCallForProposal), "cfp");
  EXPECT_EQ(to_string(Performative::kNotUnderstood), "not-understood");
}

TEST(Performative, LookupIsCaseInsensitiveAndExact) {
  EXPECT_EQ(performative_from_string("Not-Understood"), Performative::kNotUnderstood);
  EXPECT_EQ(performative_from_string("CFP"), Performative::kCallForProposal);
  for (const char* s : {"", "inform ", "informs", "info", "call-for-proposal", "not_understood",
                        "request-whenev"}) {
    EXPECT_FALSE(performative_from_string(s).has_value()) << s;
  }
}

TEST(Message, EqualityComparesEveryField) {
  Message a;
  a.sender = AgentIdentifier{"leader", {"tcp://h:1"}, {}, {}};
  a.content = "(step)";
  Message b = a;
  EXPECT_EQ(a, b);
  b.sender->addresses.clear();
  EXPECT_NE(a, b);
  b = a;
  b.user_params.emplace_back("X-a", Expression::word("b"));
  EXPECT_NE(a, b);
  b = a;
  b.performative = Performative::kAgree;
  EXPECT_NE(a, b);
}

}  // namespace
}  // namespace piconet::acl
