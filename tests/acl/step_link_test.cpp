// A lockstep step under a link model (acl/PROTOCOL.md section 11): its
// `:link` round-trips through the general and the hot path alike, and every
// rule of it is checked where it arrives, naming the field.
#include <gtest/gtest.h>

#include <string>

#include "acl/bounds.hpp"
#include "acl/codec.hpp"
#include "acl/ontology.hpp"

namespace piconet::acl::ontology {
namespace {

Step linked_step() {
  Step s;
  s.k = 12;
  s.t = 12 * 0.01;
  s.sent = 1797100200.1234567;
  s.robots = {{"leader", {0.11997120165906365, 0.0071993088082999, 0.1}, {1.0, 0.02}},
              {"f1", {-1.8125617458318004, 0.95, -0.08}, {1.3, -0.41}}};
  s.link = StepLink{StaleAction::kExtrapolate, {11, 10}};
  return s;
}

Envelope step_envelope() {
  Envelope e;
  e.sender.name = "leader";
  e.receivers = {AgentIdentifier{"f2", {}, {}, {}}};
  e.conversation_id = "formation-f2";
  e.reply_with = "step-12";
  return e;
}

TEST(StepLink, RoundTripsThroughBothPaths) {
  for (const StaleAction a :
       {StaleAction::kFresh, StaleAction::kHold, StaleAction::kBrake, StaleAction::kExtrapolate}) {
    Step s = linked_step();
    s.link->action = a;
    const std::string text = encode_content(Content{s});
    EXPECT_NE(text.find(" :link (link :action " + std::string(to_string(a)) + " :held (11 10))"),
              std::string::npos)
        << text;
    EXPECT_EQ(std::get<Step>(decode_content(text)), s);
    const std::string body = encode(step_envelope(), Content{s});
    const auto fast = decode_canonical(body);
    ASSERT_TRUE(fast) << body;
    EXPECT_EQ(std::get<Step>(fast->content), s);
    EXPECT_EQ(std::get<Step>(decode_message(parse_message(body)).content), s);
  }
  Step waiting = linked_step();
  waiting.robots.clear();
  waiting.link = StepLink{StaleAction::kWaiting, {}};
  const std::string body = encode(step_envelope(), Content{waiting});
  EXPECT_NE(body.find(":robots () :link (link :action waiting :held ())"), std::string::npos);
  ASSERT_TRUE(decode_canonical(body));
  EXPECT_EQ(std::get<Step>(decode_canonical(body)->content), waiting);
  // Without a model the step is as before.
  Step plain = linked_step();
  plain.link.reset();
  EXPECT_EQ(encode_content(Content{plain}).find(":link"), std::string::npos);
}

TEST(StepLink, BadFormsNameTheField) {
  const auto error = [](const std::string& link) {
    try {
      decode_content("(step :k 1 :t 0.01 :sent 0 :robots () :link " + link + ")");
    } catch (const OntologyError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error("(link :action panic :held ())").rfind("step.link.action: expected one of", 0),
            0u);
  EXPECT_EQ(error("(link :action fresh :held (1 -2))"), "step.link.held[1]: -2 must be >= 0");
  EXPECT_EQ(error("(link :action fresh :held 3)").rfind("step.link.held: expected a list", 0), 0u);
  EXPECT_EQ(error("(link :action fresh)"), "step.link: missing :held");
}

TEST(StepLink, CheckStepHoldsItsRules) {
  Step s = linked_step();
  EXPECT_EQ(check_step(s, 100, 0.01), "");
  s.link->held = {13, 10};
  EXPECT_EQ(check_step(s, 100, 0.01), "step.link.held[0] = 13: must be within 0..12");
  s.link->held = {11};
  EXPECT_EQ(check_step(s, 100, 0.01),
            "step.link.held = 1 entries: must be one per robot of step.robots (2)");
  s.link = StepLink{StaleAction::kWaiting, {11, 10}};
  EXPECT_EQ(check_step(s, 100, 0.01),
            "step.link.action = waiting: step.robots must be empty, has 2");
  s.robots.clear();
  s.link->held.clear();
  EXPECT_EQ(check_step(s, 100, 0.01), "");
  s.link->action = StaleAction::kBrake;
  EXPECT_EQ(check_step(s, 100, 0.01), "step.link.action = brake: step.robots must not be empty");
}

}  // namespace
}  // namespace piconet::acl::ontology
