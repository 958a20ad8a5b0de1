// The piconet-formation ontology: every content and message round-trips with
// bit-identical doubles; every refusal names the field and the reason.
#include "acl/ontology.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <bit>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "acl/codec.hpp"
#include "acl/number.hpp"
#include "common/unicycle.hpp"
#include "ontology_test_support.hpp"
#include "random_count.hpp"

namespace piconet::acl::ontology {
namespace {

using ::testing::HasSubstr;

using test::random_count;

using test::bits;

/// Finite doubles of every kind: random bit patterns, subnormals, zeros of
/// both signs, the extremes and ordinary metre-sized values.
class RandomDoubles {
 public:
  explicit RandomDoubles(std::uint64_t seed) : rng_(seed) {}
  double operator()() {
    switch (rng_() % 8) {
      case 0:
        return -0.0;
      case 1:  // subnormal
        return std::bit_cast<double>(((rng_() & 1) << 63) | (rng_() & ((1ull << 52) - 1)));
      case 2: {
        const double extremes[] = {DBL_MAX,  -DBL_MAX, DBL_MIN,
                                   -DBL_MIN, 0.0,      std::numeric_limits<double>::denorm_min()};
        return extremes[rng_() % 6];
      }
      case 3:
      case 4:
        return std::uniform_real_distribution<double>(-10.0, 10.0)(rng_);
      default:
        for (;;) {
          const double d = std::bit_cast<double>(rng_());
          if (std::isfinite(d)) return d;
        }
    }
  }
  std::mt19937_64& rng() { return rng_; }
  std::uint64_t u() { return rng_(); }

 private:
  std::mt19937_64 rng_;
};

std::string random_name(std::mt19937_64& rng) {
  const char* names[] = {"leader",     "f1",  "follower_2", "robot-3", "pi.4",
                         "with space", "3pi", "a(b)",       "quote\"d"};
  return names[rng() % 9];
}

RobotReport random_robot(RandomDoubles& r) {
  return RobotReport{random_name(r.rng()), Pose{r(), r(), r()}, Twist{r(), r()}};
}

void expect_same(const Pose& a, const Pose& b, const std::string& where) {
  EXPECT_EQ(bits(a.x), bits(b.x)) << where << ".x";
  EXPECT_EQ(bits(a.y), bits(b.y)) << where << ".y";
  EXPECT_EQ(bits(a.theta), bits(b.theta)) << where << ".theta";
}

void expect_same(const RobotReport& a, const RobotReport& b, const std::string& where) {
  EXPECT_EQ(a.name, b.name) << where;
  expect_same(a.pose, b.pose, where);
  EXPECT_EQ(bits(a.twist.v), bits(b.twist.v)) << where << ".v";
  EXPECT_EQ(bits(a.twist.omega), bits(b.twist.omega)) << where << ".omega";
}

void expect_same_optional(const std::optional<double>& a, const std::optional<double>& b,
                          const std::string& where) {
  ASSERT_EQ(a.has_value(), b.has_value()) << where;
  if (a) {
    EXPECT_EQ(bits(*a), bits(*b)) << where;
  }
}

void expect_same(const Step& a, const Step& b) {
  EXPECT_EQ(a.k, b.k);
  EXPECT_EQ(bits(a.t), bits(b.t));
  EXPECT_EQ(bits(a.sent), bits(b.sent));
  ASSERT_EQ(a.robots.size(), b.robots.size());
  for (std::size_t i = 0; i < a.robots.size(); ++i) {
    expect_same(a.robots[i], b.robots[i], "robots[" + std::to_string(i) + "]");
  }
}

void expect_same(const StepReply& a, const StepReply& b) {
  EXPECT_EQ(a.k, b.k);
  EXPECT_EQ(bits(a.t), bits(b.t));
  EXPECT_EQ(bits(a.sent), bits(b.sent));
  EXPECT_EQ(a.status, b.status);
  expect_same(a.robot, b.robot, "robot");
  ASSERT_EQ(a.commanded.has_value(), b.commanded.has_value());
  if (a.commanded) {
    EXPECT_EQ(bits(a.commanded->v), bits(b.commanded->v));
    EXPECT_EQ(bits(a.commanded->omega), bits(b.commanded->omega));
  }
}

void expect_same(const Assignment& a, const Assignment& b) {
  EXPECT_EQ(a.follower.name, b.follower.name);
  EXPECT_EQ(bits(a.dt), bits(b.dt));
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(bits(a.duration), bits(b.duration));
  EXPECT_EQ(a.clock.mode, b.clock.mode);
  EXPECT_EQ(bits(a.clock.rate_hz), bits(b.clock.rate_hz));
  EXPECT_EQ(bits(a.clock.stale_after), bits(b.clock.stale_after));
  expect_same(a.follower.initial_pose, b.follower.initial_pose, "initial_pose");
  ASSERT_EQ(a.follower.law.index(), b.follower.law.index());
  if (const auto* sa = std::get_if<SbcLaw>(&a.follower.law)) {
    const auto& sb = std::get<SbcLaw>(b.follower.law);
    EXPECT_EQ(sa->leader, sb.leader);
    EXPECT_EQ(bits(sa->target.l_d), bits(sb.target.l_d));
    EXPECT_EQ(bits(sa->target.phi_d), bits(sb.target.phi_d));
    EXPECT_EQ(bits(sa->target.d), bits(sb.target.d));
    EXPECT_EQ(bits(sa->gains.k_1), bits(sb.gains.k_1));
    EXPECT_EQ(bits(sa->gains.k_2), bits(sb.gains.k_2));
  } else {
    const auto& ca = std::get<SscLaw>(a.follower.law);
    const auto& cb = std::get<SscLaw>(b.follower.law);
    EXPECT_EQ(ca.leader_1, cb.leader_1);
    EXPECT_EQ(ca.leader_2, cb.leader_2);
    EXPECT_EQ(bits(ca.target.l_1d), bits(cb.target.l_1d));
    EXPECT_EQ(bits(ca.target.l_2d), bits(cb.target.l_2d));
    EXPECT_EQ(bits(ca.target.d), bits(cb.target.d));
    EXPECT_EQ(bits(ca.target.min_sin), bits(cb.target.min_sin));
    EXPECT_EQ(bits(ca.gains.k_1), bits(cb.gains.k_1));
    EXPECT_EQ(bits(ca.gains.k_2), bits(cb.gains.k_2));
    expect_same_optional(ca.phi_1d, cb.phi_1d, "phi_1d");
    expect_same_optional(ca.phi_2d, cb.phi_2d, "phi_2d");
  }
  ASSERT_EQ(a.follower.schedule.size(), b.follower.schedule.size());
  for (std::size_t i = 0; i < a.follower.schedule.size(); ++i) {
    const auto& ea = a.follower.schedule[i];
    const auto& eb = b.follower.schedule[i];
    EXPECT_EQ(bits(ea.t), bits(eb.t));
    expect_same_optional(ea.l_d, eb.l_d, "l_d");
    expect_same_optional(ea.phi_d, eb.phi_d, "phi_d");
    expect_same_optional(ea.l_1d, eb.l_1d, "l_1d");
    expect_same_optional(ea.l_2d, eb.l_2d, "l_2d");
  }
  EXPECT_EQ(a.follower.via, b.follower.via);
  expect_same_optional(a.follower.limits.v_max, b.follower.limits.v_max, "v_max");
  expect_same_optional(a.follower.limits.omega_max, b.follower.limits.omega_max, "omega_max");
}

std::optional<double> maybe(RandomDoubles& r) {
  return r.u() % 2 ? std::optional<double>(r()) : std::nullopt;
}

Assignment random_assignment(RandomDoubles& r) {
  Assignment a;
  a.follower.name = random_name(r.rng());
  a.follower.initial_pose = Pose{r(), r(), r()};
  if (r.u() % 2) {
    SbcLaw law;
    law.leader = random_name(r.rng());
    law.target = {r(), r(), r()};
    law.gains = {r(), r()};
    a.follower.law = law;
  } else {
    SscLaw law;
    law.leader_1 = random_name(r.rng());
    law.leader_2 = random_name(r.rng());
    law.target = {r(), r(), r(), r()};
    law.gains = {r(), r()};
    law.phi_1d = maybe(r);
    law.phi_2d = maybe(r);
    a.follower.law = law;
  }
  const std::size_t n = r.u() % 4;
  for (std::size_t i = 0; i < n; ++i) {
    a.follower.schedule.push_back(ScheduleEntry{r(), maybe(r), maybe(r), maybe(r), maybe(r)});
  }
  a.follower.via = r.u() % 2 ? "hci1" : "";
  if (r.u() % 2) a.follower.limits.v_max = std::abs(r()) + DBL_MIN;  // > 0
  if (r.u() % 2) a.follower.limits.omega_max = std::abs(r()) + DBL_MIN;
  a.dt = std::abs(r()) + DBL_MIN;  // > 0
  a.steps = static_cast<std::int64_t>(r.u() % 1000000);
  a.duration = r();
  a.clock.mode = r.u() % 2 ? ClockSpec::Mode::kRealtime : ClockSpec::Mode::kLockstep;
  a.clock.rate_hz = r();
  a.clock.stale_after = r();
  return a;
}

Step random_step(RandomDoubles& r) {
  Step s;
  s.k = static_cast<std::int64_t>(r.u() >> 1);
  s.t = r();
  s.sent = r();
  const std::size_t n = r.u() % 8;
  for (std::size_t i = 0; i < n; ++i) s.robots.push_back(random_robot(r));
  return s;
}

StepReply random_reply(RandomDoubles& r) {
  StepReply s;
  s.k = static_cast<std::int64_t>(r.u() % 100000);
  s.t = r();
  s.sent = r();
  s.status = r.u() % 2 ? FollowerStatus::kBraking : FollowerStatus::kTracking;
  s.robot = random_robot(r);
  if (r.u() % 2) s.commanded = Twist{r(), r()};
  return s;
}

/// Content -> text -> content, and the same through a whole message:
/// make_message -> encode_message -> parse_message -> decode_message.
template <typename T>
T round_trip(const T& content, Envelope* envelope_out = nullptr) {
  const std::string text = encode_content(content);
  // The writer's text is the codec's canonical form of the same expression.
  EXPECT_EQ(encode_expression(parse_expression(text)), text);
  const T via_text = std::get<T>(decode_content(text));
  Envelope env;
  env.sender = AgentIdentifier{"leader", {"tcp://127.0.0.1:5555"}, {}, {}};
  env.receivers = {AgentIdentifier{"f1", {}, {}, {}}};
  env.conversation_id = "piconet-f1-1";
  env.reply_with = "step-7";
  env.in_reply_to = "join-f1";
  const Message m = make_message(env, content);
  const std::string wire = encode_message(m);
  const Message parsed = parse_message(wire);
  EXPECT_EQ(parsed, m) << wire;
  const Received received = decode_message(parsed);
  EXPECT_EQ(received.envelope, env);
  if (envelope_out) *envelope_out = received.envelope;
  const T via_message = std::get<T>(received.content);
  // Both paths must give the same content: compare the canonical texts.
  EXPECT_EQ(encode_content(via_text), encode_content(via_message));
  return via_message;
}

TEST(Ontology, StepRoundTripsBitIdentical) {
  RandomDoubles r(11);
  for (int i = 0, n = random_count(100); i < n; ++i) {
    const Step s = random_step(r);
    expect_same(round_trip(s), s);
  }
}

TEST(Ontology, StepReplyRoundTripsBitIdentical) {
  RandomDoubles r(12);
  for (int i = 0, n = random_count(100); i < n; ++i) {
    const StepReply s = random_reply(r);
    expect_same(round_trip(s), s);
  }
}

TEST(Ontology, AssignmentRoundTripsBitIdentical) {
  RandomDoubles r(13);
  for (int i = 0, n = random_count(100); i < n; ++i) {
    const Assignment a = random_assignment(r);
    expect_same(round_trip(a), a);
  }
}

TEST(Ontology, JoinRefusalCancelNotUnderstoodRoundTrip) {
  EXPECT_EQ(round_trip(Join{"f1", 1, {}, {}}), (Join{"f1", 1, {}, {}}));
  // A rejoin's pose (PROTOCOL.md section 5, "Rejoining") travels bit for bit.
  const Join with_pose{"f1", 1, Pose{-1.8125617458318004, 0.1, -3.0000000000000004}, {}};
  EXPECT_EQ(round_trip(with_pose), with_pose);
  EXPECT_EQ(encode_content(with_pose),
            "(join :robot f1 :version 1 :pose (pose :x -1.8125617458318004 :y 0.1 :theta "
            "-3.0000000000000004))");
  EXPECT_EQ(round_trip(Join{"robot with spaces", 1, {}, {}}),
            (Join{"robot with spaces", 1, {}, {}}));
  // Other versions travel (a later version may negotiate) and decode as content.
  EXPECT_EQ(std::get<Join>(decode_content(encode_content(Join{"f1", 7, {}, {}}))),
            (Join{"f1", 7, {}, {}}));
  for (auto reason :
       {RefuseReason::kUnknownRobot, RefuseReason::kDuplicateRobot, RefuseReason::kPiconetFull,
        RefuseReason::kBadOntology, RefuseReason::kBadProtocol, RefuseReason::kBadParameters}) {
    const Refusal r{reason, "why \"quoted\" \\ and\nnewline"};
    EXPECT_EQ(round_trip(r), r);
  }
  for (auto reason : {CancelReason::kRunComplete, CancelReason::kShutdown, CancelReason::kPeerLost,
                      CancelReason::kError}) {
    EXPECT_EQ(round_trip(Cancellation{reason, "done"}), (Cancellation{reason, "done"}));
  }
  for (auto reason : {NotUnderstoodReason::kBadMessage, NotUnderstoodReason::kBadOntology,
                      NotUnderstoodReason::kBadProtocol, NotUnderstoodReason::kBadContent,
                      NotUnderstoodReason::kUnexpected}) {
    EXPECT_EQ(round_trip(NotUnderstood{reason, ""}), (NotUnderstood{reason, ""}));
  }
}

TEST(Ontology, ReasonWords) {
  EXPECT_EQ(to_string(RefuseReason::kUnknownRobot), "unknown-robot");
  EXPECT_EQ(to_string(RefuseReason::kDuplicateRobot), "duplicate-robot");
  EXPECT_EQ(to_string(RefuseReason::kPiconetFull), "piconet-full");
  EXPECT_EQ(to_string(RefuseReason::kBadOntology), "bad-ontology");
  EXPECT_EQ(to_string(RefuseReason::kBadProtocol), "bad-protocol");
  EXPECT_EQ(to_string(RefuseReason::kBadParameters), "bad-parameters");
  EXPECT_EQ(to_string(CancelReason::kPeerLost), "peer-lost");
  EXPECT_EQ(to_string(NotUnderstoodReason::kUnexpected), "unexpected");
  EXPECT_EQ(to_string(FollowerStatus::kBraking), "braking");
}

TEST(Ontology, PerformativeFollowsTheContent) {
  EXPECT_EQ(performative_of(Join{}), Performative::kSubscribe);
  EXPECT_EQ(performative_of(Assignment{}), Performative::kAgree);
  EXPECT_EQ(performative_of(Refusal{}), Performative::kRefuse);
  EXPECT_EQ(performative_of(Step{}), Performative::kInform);
  EXPECT_EQ(performative_of(StepReply{}), Performative::kInform);
  EXPECT_EQ(performative_of(Cancellation{}), Performative::kCancel);
  EXPECT_EQ(performative_of(NotUnderstood{}), Performative::kNotUnderstood);
}

TEST(Ontology, StepTextFollowsTheGrammar) {
  // Written by hand from the grammar in ontology.hpp.
  Step s{12, 0.12, 1.5, {RobotReport{"leader", Pose{1.0, 2.0, 0.5}, Twist{0.25, -0.125}}}, {}, {}};
  EXPECT_EQ(encode_content(s),
            "(step :k 12 :t 0.12 :sent 1.5 :robots ((robot :name leader :x 1 :y 2 :theta 0.5 "
            ":v 0.25 :omega -0.125)))");
  s.robots.clear();
  s.t = -0.0;
  EXPECT_EQ(encode_content(s), "(step :k 12 :t -0 :sent 1.5 :robots ())");
}

TEST(Ontology, MessageCarriesTheConversationParameters) {
  Envelope env;
  env.sender = AgentIdentifier{"f2", {}, {}, {}};  // anyone may send a step
  env.receivers = {AgentIdentifier{"f3", {}, {}, {}}};
  env.conversation_id = "c 1";  // not a word: travels as a string
  env.reply_with = step_reply_with(4);
  const Message m = make_message(env, Step{4, 0.04, 0.0, {}, {}, {}});
  EXPECT_EQ(m.performative, Performative::kInform);
  EXPECT_EQ(m.ontology, Expression::word("piconet-formation"));
  EXPECT_EQ(m.protocol, Expression::word("fipa-subscribe"));
  EXPECT_EQ(m.language, Expression::word("fipa-sl"));
  EXPECT_EQ(m.conversation_id, Expression::string("c 1"));
  EXPECT_EQ(m.reply_with, Expression::word("step-4"));
  EXPECT_FALSE(m.in_reply_to.has_value());
  EXPECT_EQ(m.sender->name, "f2");
  const Received r = decode_message(parse_message(encode_message(m)));
  EXPECT_EQ(r.envelope, env);
  EXPECT_EQ(join_reply_with("f1"), "join-f1");
}

TEST(Ontology, RefusesNanAndInfinity) {
  Step s{1, 0.01, 0.0, {RobotReport{"leader", Pose{}, Twist{}}}, {}, {}};
  s.robots[0].pose.x = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW((void)encode_content(s), NumberError);
  StepReply r;
  r.robot.name = "f1";
  r.robot.twist.v = std::numeric_limits<double>::infinity();
  EXPECT_THROW((void)make_message(Envelope{}, r), NumberError);
  Assignment a;
  a.follower.name = "f1";
  a.clock.rate_hz = -std::numeric_limits<double>::infinity();
  EXPECT_THROW((void)encode_content(a), NumberError);
  std::string out = "kept";
  EXPECT_THROW(encode_content(s, out), NumberError);
  EXPECT_EQ(out, "kept");  // nothing half-written
}

using test::expect_content_error;

const char* kRobot = "(robot :name a :x 1 :y 2 :theta 3 :v 4 :omega 5)";

TEST(Ontology, ContentErrorsNameTheFieldAndTheReason) {
  const std::string robots = std::string("(") + kRobot + " " + kRobot;
  expect_content_error("(step :k 1 :t 0 :sent 0 :robots " + robots +
                           " (robot :name c :x foo :y 2 :theta 3 :v 4 :omega 5)))",
                       "step.robots[2].x: expected a number, got word foo");
  expect_content_error("(step :k 1 :t 0 :sent 0 :robots (" + std::string(kRobot) +
                           " (robot :name c :y 2 :theta 3 :v 4 :omega 5)))",
                       "step.robots[1]: missing :x");
  expect_content_error(
      "(step :k 1 :t 0 :sent 0 :robots ((robot :name c :x nan :y 2 :theta 3 "
      ":v 4 :omega 5)))",
      "step.robots[0].x: expected a number, got word nan");
  expect_content_error("(step :k 1 :t 1e999 :sent 0 :robots ())",
                       "step.t: number \"1e999\" at byte 0: magnitude outside the range of a "
                       "double (overflow or underflow)");
  expect_content_error("(step :k 1.5 :t 0 :sent 0 :robots ())",
                       "step.k: expected an integer, got number 1.5");
  expect_content_error("(step :k -1 :t 0 :sent 0 :robots ())", "step.k: -1 must be >= 0");
  expect_content_error("(step :k 99999999999999999999 :t 0 :sent 0 :robots ())",
                       "step.k: 99999999999999999999 is out of the range of int64");
  expect_content_error("(step :k 1 :t 0 :t 1 :sent 0 :robots ())", "step.t: given twice");
  expect_content_error("(step :k 1 :t 0 :sent 0 :robots x)",
                       "step.robots: expected a list, got word x");
  expect_content_error("(step :k 1 :t 0 :sent 0 :robots ((pose :x 1)))",
                       "step.robots[0]: expected (robot ...), got a list (pose ...)");
  expect_content_error("(step :k 1 :t 0 :sent)",
                       "step: expected :keyword value pairs after step, got 5 items");
  expect_content_error("(step k 1 :t 0)", "step: expected a :keyword at item 1, got word k");
  expect_content_error(
      "(state :k 1 :t 0 :sent 0 :status sleeping :robot " + std::string(kRobot) + ")",
      "state.status: expected one of tracking, braking, got word sleeping");
  expect_content_error("(state :k 1 :t 0 :sent 0 :status tracking :robot " + std::string(kRobot) +
                           " :commanded (twist :v 1))",
                       "state.commanded: missing :omega");
  expect_content_error("(state :k 1 :t 0 :sent 0 :status tracking :robot " + std::string(kRobot) +
                           " :commanded (pose :v 1 :omega 2))",
                       "state.commanded: expected (twist ...), got a list (pose ...)");
  expect_content_error("(join :robot (1 2) :version 1)",
                       "join.robot: expected a name (word or string), got a list of 2 items");
  expect_content_error("(join :robot \"\" :version 1)", "join.robot: the name is empty");
  expect_content_error("(join :robot f1 :version 0)", "join.version: 0 must be >= 1");
  expect_content_error("(refusal :reason full)",
                       "refusal.reason: expected one of unknown-robot, duplicate-robot, "
                       "piconet-full, bad-ontology, bad-protocol, bad-parameters, got word full");
  expect_content_error("(end :text \"x\")", "end: missing :reason");
  expect_content_error("(hello :k 1)",
                       "content: unknown content (hello ...): expected join, assignment, "
                       "refusal, step, state, handover, end or error");
  expect_content_error(
      "42",
      "content: expected (join ...), (assignment ...), (refusal ...), (step "
      "...), (state ...), (handover ...), (end ...) or (error ...), got number 42");
}

TEST(Ontology, AssignmentErrorsNameTheField) {
  const std::string head =
      "(assignment :robot f1 :dt 0.01 :steps 10 :duration 0.1 "
      ":clock (clock :mode lockstep :rate-hz 50 :stale-after 0.2) "
      ":initial-pose (pose :x 0 :y 0 :theta 0) ";
  const std::string law = ":law (sbc :leader leader :l-d 2 :phi-d 1 :d 1 :k-1 1 :k-2 1) ";
  // A good one first, so that each error below is the only thing wrong.
  const auto good = std::get<Assignment>(decode_content(head + law + ":schedule ())"));
  EXPECT_EQ(std::get<SbcLaw>(good.follower.law).leader, "leader");
  expect_content_error(head + law + ":schedule ((change :t 1 :phi-d x)))",
                       "assignment.schedule[0].phi-d: expected a number, got word x");
  expect_content_error(head + ":law (pid :k 1) :schedule ())",
                       "assignment.law: expected (sbc ...) or (ssc ...), got a list (pid ...)");
  expect_content_error(head +
                           ":law (ssc :leader-1 a :leader-2 b :l-1d 2 :l-2d 2 :d 1 :k-1 1 :k-2 "
                           "1) :schedule ())",
                       "assignment.law: missing :min-sin");
  expect_content_error(
      "(assignment :robot f1 :dt 0 :steps 10 :duration 0.1 :clock (clock :mode lockstep "
      ":rate-hz 50 :stale-after 0.2) :initial-pose (pose :x 0 :y 0 :theta 0) " +
          law + ":schedule ())",
      "assignment.dt: 0 must be > 0");
  expect_content_error(
      "(assignment :robot f1 :dt 0.01 :steps 10 :duration 0.1 :clock (clock :mode "
      "sometimes :rate-hz 50 :stale-after 0.2) :initial-pose (pose :x 0 :y 0 :theta 0) " +
          law + ":schedule ())",
      "assignment.clock.mode: expected one of lockstep, realtime, got word sometimes");
  const auto limited =
      std::get<Assignment>(decode_content(head + law + ":schedule () :v-max 1.5 :omega-max 2)"));
  EXPECT_EQ(limited.follower.limits, (InputLimits{1.5, 2.0}));
}

// The follower's own fields are read for form only: their rules are
// validate()'s (common/scenario.hpp), the scenario file's, which the follower
// applies to what it is sent. A leader that sends k_1 = -2, d = 0, a limit of
// -1 or a schedule entry of the other law is refused by it, with the
// scenario file's field names under "agree".
TEST(Ontology, AssignmentRulesAreTheScenarioRules) {
  const std::string head =
      "(assignment :robot f1 :dt 0.01 :steps 10 :duration 0.1 "
      ":clock (clock :mode lockstep :rate-hz 50 :stale-after 0.2) "
      ":initial-pose (pose :x 0 :y 0 :theta 0) ";
  const auto rule_broken = [](const std::string& text) {
    const auto a = std::get<Assignment>(decode_content(text));  // decodes: the form is fine
    try {
      validate(a.follower, "agree");
    } catch (const ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string sbc = ":law (sbc :leader leader :l-d 2 :phi-d 1 :d 1 :k-1 1 :k-2 1) ";
  EXPECT_EQ(rule_broken(head + sbc + ":schedule ())"), "");
  EXPECT_EQ(rule_broken(head + ":law (sbc :leader leader :l-d 2 :phi-d 1 :d 1 :k-1 -2 :k-2 1) " +
                        ":schedule ())"),
            "agree.controller.gains.k_1 = -2: must be > 0");
  EXPECT_EQ(rule_broken(head + ":law (sbc :leader leader :l-d 2 :phi-d 1 :d 0 :k-1 1 :k-2 1) " +
                        ":schedule ())"),
            "agree.controller.target.d = 0: must be > 0");
  EXPECT_EQ(rule_broken(head + sbc + ":schedule ((change :t 1 :l-1d 3)))"),
            "agree.schedule[0].l_1d = 3: applies to \"ssc\" followers only");
  EXPECT_EQ(rule_broken(head + sbc + ":schedule () :v-max -1)"),
            "agree.limits.v_max = -1: must be > 0");
  EXPECT_EQ(rule_broken(head + sbc + ":schedule () :omega-max 0)"),
            "agree.limits.omega_max = 0: must be > 0");
  EXPECT_EQ(
      rule_broken(head + ":law (ssc :leader-1 a :leader-2 a :l-1d 2 :l-2d 2 :d 1 :min-sin 0.001 "
                         ":k-1 1 :k-2 1) :schedule ())"),
      "agree.controller.leader_2 = \"a\": must differ from leader_1");
}

TEST(Ontology, KeysAreCaseInsensitiveAndUnknownKeysIgnored) {
  const auto s = std::get<Step>(
      decode_content("(STEP :K 3 :T 0.03 :Sent 2 :future-field (anything 1 2) :robots ())"));
  EXPECT_EQ(s.k, 3);
  EXPECT_EQ(bits(s.t), bits(0.03));
}

TEST(Ontology, AStateThatStillCarriesNextIsReadAsIfItHadNone) {
  // :next (the pose at t_k+1) left the protocol: a reply from an older
  // follower that still sends it is read like any unknown key, ignored
  // whatever its value, by the general path; the canonical reader declines it.
  Envelope e;
  e.sender.name = "f2";
  e.receivers = {AgentIdentifier{"leader", {}, {}, {}}};
  e.conversation_id = "formation-f2";
  e.in_reply_to = "step-12";
  StepReply reply;
  reply.k = 12;
  reply.t = 0.12;
  reply.sent = 1797100200.25;
  reply.robot = RobotReport{"f2", Pose{1.5, -2.0, 0.25}, Twist{0.5, 0.125}};
  const std::string body = encode(e, reply);
  const auto close = body.find(")\" :language");
  ASSERT_NE(close, std::string::npos) << body;
  for (const std::string next :
       {" :next (pose :x 1.5 :y -1.75 :theta 0.5)", " :next (pose :x \\\"not a number\\\")"}) {
    std::string with_next = body;
    with_next.insert(close, next);
    SCOPED_TRACE(with_next);
    EXPECT_FALSE(decode_canonical(with_next).has_value());
    const Received r = decode_message(parse_message(with_next));
    EXPECT_EQ(std::get<StepReply>(r.content), reply);
    EXPECT_EQ(r.envelope, e);
  }
}

TEST(Ontology, ContentThatIsNotAnExpression) {
  try {
    (void)decode_content("(step :k 1");
    FAIL();
  } catch (const OntologyError& e) {
    EXPECT_EQ(e.kind(), OntologyError::Kind::kContent);
    EXPECT_EQ(e.path(), "content");
    EXPECT_THAT(e.what(), HasSubstr("content: not an expression: "));
  }
}

Message good_message() {
  Envelope env;
  env.sender = AgentIdentifier{"leader", {}, {}, {}};
  env.receivers = {AgentIdentifier{"f1", {}, {}, {}}};
  env.conversation_id = "c1";
  return make_message(env, Step{0, 0.0, 0.0, {}, {}, {}});
}

void expect_message_error(const Message& m, OntologyError::Kind kind, const std::string& what) {
  try {
    (void)decode_message(m);
    ADD_FAILURE() << "decoded " << encode_message(m);
  } catch (const OntologyError& e) {
    EXPECT_EQ(e.kind(), kind) << e.what();
    EXPECT_EQ(std::string(e.what()), what);
  }
}

TEST(Ontology, MessageErrorsSayWhatAnAnswerShouldSay) {
  using K = OntologyError::Kind;
  Message m = good_message();
  m.ontology = Expression::word("weather");
  expect_message_error(m, K::kOntology, ":ontology: expected piconet-formation, got word weather");
  m = good_message();
  m.ontology.reset();
  expect_message_error(m, K::kOntology, ":ontology: missing; expected piconet-formation");
  m = good_message();
  m.protocol = Expression::word("fipa-request");
  expect_message_error(m, K::kProtocol,
                       ":protocol: expected fipa-subscribe, got word fipa-request");
  m = good_message();
  m.language.reset();
  expect_message_error(m, K::kProtocol, ":language: missing; expected fipa-sl");
  m = good_message();
  m.performative = Performative::kRequest;
  expect_message_error(m, K::kPerformative,
                       "performative: request is not used in the piconet-formation "
                       "conversation (subscribe, agree, refuse, inform, cancel, "
                       "not-understood)");
  m = good_message();
  m.performative = Performative::kAgree;
  expect_message_error(m, K::kPerformative,
                       "performative: agree can not carry this content (inform carries it)");
  m = good_message();
  m.sender.reset();
  expect_message_error(m, K::kEnvelope, ":sender: missing");
  m = good_message();
  m.receivers.clear();
  expect_message_error(m, K::kEnvelope, ":receiver: missing");
  m = good_message();
  m.conversation_id.reset();
  expect_message_error(m, K::kEnvelope, ":conversation-id: missing");
  m = good_message();
  m.in_reply_to = Expression::list({});
  expect_message_error(m, K::kEnvelope,
                       ":in-reply-to: expected a word or string, got an empty list");
  m = good_message();
  m.performative = Performative::kSubscribe;
  m.content = encode_content(Join{"f1", 2, {}, {}});
  expect_message_error(m, K::kProtocol,
                       "join.version: 2 is not supported: this end speaks version 1");
  m = good_message();
  m.content.reset();
  expect_message_error(m, K::kContent, "content: missing");
  m = good_message();
  m.content = "(step :k x :t 0 :sent 0 :robots ())";
  expect_message_error(m, K::kContent, "step.k: expected an integer, got word x");
}

TEST(Ontology, NameExpressionUsesWordsOnlyWhenSafe) {
  EXPECT_EQ(name_expression("f1").kind, Expression::Kind::kWord);
  EXPECT_EQ(name_expression("robot_2-b.c").kind, Expression::Kind::kWord);
  for (const char* s : {"", "2f", "-f", "#f", "@f", "a b", "a(b", "a\"b", "\xc3\xa9t\xc3\xa9"}) {
    EXPECT_EQ(name_expression(s).kind, Expression::Kind::kString) << s;
  }
}

/// The examples of section 4 of acl/PROTOCOL.md, each with the length its
/// heading gives ("### inform (state) (434 bytes)").
struct DocumentExample {
  std::string heading;
  std::size_t stated_bytes = 0;
  std::string line;
};

std::vector<DocumentExample> protocol_document_examples() {
  const auto doc = std::filesystem::path(PICONET_PROTOCOL_DOC);
  std::ifstream in(doc);
  EXPECT_TRUE(in) << "cannot open " << doc;
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();
  const auto begin = text.find("\n## 4.");
  const auto end = text.find("\n## 5.");
  EXPECT_NE(begin, std::string::npos);
  EXPECT_NE(end, std::string::npos);
  if (begin == std::string::npos || end == std::string::npos) return {};
  std::istringstream section(text.substr(begin, end - begin));
  std::vector<DocumentExample> examples;
  std::string line, heading;
  bool in_block = false;
  while (std::getline(section, line)) {
    if (line.starts_with("### ")) heading = line;
    if (line.starts_with("```")) {
      in_block = !in_block;
      continue;
    }
    if (!in_block) continue;
    DocumentExample e{heading, 0, line};
    const auto open = heading.rfind(" (");
    if (open != std::string::npos)
      e.stated_bytes = std::strtoull(heading.c_str() + open + 2, nullptr, 10);
    examples.push_back(std::move(e));
  }
  return examples;
}

TEST(Ontology, ProtocolDocumentExamplesAreWhatTheEncoderWrites) {
  // Every example of section 4 of acl/PROTOCOL.md decodes, encoding what it
  // decodes to gives back the example byte for byte, and its heading states
  // its length.
  const auto examples = protocol_document_examples();
  for (const auto& e : examples) {
    SCOPED_TRACE(e.line);
    const Received r = decode_message(parse_message(e.line));
    EXPECT_EQ(encode_message(make_message(r.envelope, r.content)), e.line);
    EXPECT_EQ(e.stated_bytes, e.line.size()) << e.heading;
  }
  EXPECT_EQ(examples.size(), 14u);
}

TEST(Ontology, ProtocolDocumentBrakingExampleFollowsTheStateExample) {
  // The braking state is sent without :in-reply-to, for the last step acted
  // on, with the pose that step's input reached: the arc of its pose and
  // input over the examples' dt (0.01 s, as in their agree).
  const auto examples = protocol_document_examples();
  const DocumentExample* tracking = nullptr;
  const DocumentExample* braking = nullptr;
  for (const auto& e : examples) {
    if (e.heading.starts_with("### inform (state)")) tracking = &e;
    if (e.heading.starts_with("### inform (state, braking)")) braking = &e;
  }
  ASSERT_TRUE(tracking && braking);
  const Received t = decode_message(parse_message(tracking->line));
  const Received b = decode_message(parse_message(braking->line));
  const auto& state = std::get<StepReply>(t.content);
  const auto& brake = std::get<StepReply>(b.content);
  EXPECT_EQ(t.envelope.in_reply_to, step_reply_with(state.k));
  EXPECT_EQ(b.envelope.in_reply_to, "");
  EXPECT_EQ(b.envelope.reply_with, "");
  EXPECT_EQ(brake.status, FollowerStatus::kBraking);
  EXPECT_EQ(brake.k, state.k);
  EXPECT_EQ(bits(brake.t), bits(state.t));
  EXPECT_EQ(brake.robot.pose, integrate(state.robot.pose, state.robot.twist, 0.01));
  EXPECT_EQ(brake.robot.twist, Twist{});
  EXPECT_FALSE(brake.commanded.has_value());
}

// ------------------------------------------------------------ the hot path

/// Envelopes of every shape: safe and unsafe names, several receivers, a
/// sender with addresses, any of the optional parameters left out.
/// Agent names: words (an agent-identifier's :name must be one), safe or
/// not (the writer goes the general way for those).
std::string random_agent(std::mt19937_64& rng) {
  const char* names[] = {"leader", "f1",        "follower_2", "robot-3",
                         "pi.4",   "f@piconet", "rob\xc3\xa9"};
  return names[rng() % 7];
}

Envelope random_envelope(std::mt19937_64& rng) {
  Envelope e;
  e.sender.name = random_agent(rng);
  if (rng() % 5 == 0) e.sender.addresses = {"tcp://127.0.0.1:5555"};
  const std::size_t receivers = 1 + rng() % 3;
  for (std::size_t i = 0; i < receivers; ++i) {
    e.receivers.push_back(AgentIdentifier{random_agent(rng), {}, {}, {}});
  }
  e.conversation_id = rng() % 6 == 0 ? "formation of f1" : "formation-" + random_agent(rng);
  if (rng() % 2) e.reply_with = "step-" + std::to_string(rng() % 100000);
  if (rng() % 2) e.in_reply_to = rng() % 4 ? "step-12" : "in reply";
  return e;
}

Content random_content(RandomDoubles& r) {
  switch (r.u() % 6) {
    case 0:
    case 1:
      return random_step(r);
    case 2:
    case 3:
      return random_reply(r);
    case 4:
      return random_assignment(r);
    default:
      return Cancellation{CancelReason::kRunComplete, "2000 steps \"done\""};
  }
}

/// Would the canonical reader take this message? Names and ids safe words,
/// the sender a bare name, the content a step or a state.
bool is_canonical(const Envelope& e, const Content& c) {
  bool names = is_safe_word(e.sender.name) && e.sender.addresses.empty() &&
               is_safe_word(e.conversation_id) &&
               (e.reply_with.empty() || is_safe_word(e.reply_with)) &&
               (e.in_reply_to.empty() || is_safe_word(e.in_reply_to));
  for (const auto& a : e.receivers) names = names && is_safe_word(a.name);
  if (const auto* s = std::get_if<Step>(&c)) {
    for (const auto& robot : s->robots) names = names && is_safe_word(robot.name);
    return names;
  }
  if (const auto* s = std::get_if<StepReply>(&c)) return names && is_safe_word(s->robot.name);
  return false;
}

/// decode_canonical gave `fast` for `body`: it must be what the general
/// path gives, to the bit.
void expect_general_agrees(const std::string& body, const Received& fast) {
  Received general;
  try {
    general = decode_message(parse_message(body));
  } catch (const std::exception& e) {
    ADD_FAILURE() << "decode_canonical took what the general path refuses (" << e.what()
                  << "): " << body;
    return;
  }
  EXPECT_EQ(fast.envelope, general.envelope) << body;
  ASSERT_EQ(fast.content.index(), general.content.index()) << body;
  if (const auto* s = std::get_if<Step>(&fast.content)) {
    expect_same(*s, std::get<Step>(general.content));
  } else {
    expect_same(std::get<StepReply>(fast.content), std::get<StepReply>(general.content));
  }
}

TEST(HotPath, EncodeWritesWhatTheGeneralPathWrites) {
  RandomDoubles r(41);
  for (int i = 0, n = random_count(2000); i < n; ++i) {
    const Envelope e = random_envelope(r.rng());
    const Content c = random_content(r);
    std::string out = "kept:";
    encode(e, c, out);
    const std::string general = encode_message(make_message(e, c));
    EXPECT_EQ(out, "kept:" + general);
    // The same with the content encoded beforehand.
    std::string pre = "kept:";
    encode(e, performative_of(c), encode_content(c), pre);
    EXPECT_EQ(pre, "kept:" + general);
  }
}

TEST(HotPath, EncodeThrowsWhatTheGeneralPathThrowsAndAppendsNothing) {
  Envelope e;
  e.sender.name = "leader";
  e.receivers = {AgentIdentifier{"f1", {}, {}, {}}};
  e.conversation_id = "formation-f1";
  Step s;
  s.robots = {RobotReport{"leader", Pose{std::nan(""), 0.0, 0.0}, Twist{}}};
  std::string out = "kept";
  EXPECT_THROW(encode(e, s, out), NumberError);
  EXPECT_EQ(out, "kept");
  EXPECT_THROW(encode_message(make_message(e, s)), NumberError);
}

TEST(HotPath, DecodeCanonicalReadsEveryStepAndStateTheWriterWrites) {
  RandomDoubles r(43);
  int taken = 0;
  const int n = random_count(3000);
  for (int i = 0; i < n; ++i) {
    Envelope e = random_envelope(r.rng());
    Content c = r.u() % 2 ? Content{random_step(r)} : Content{random_reply(r)};
    if (i % 2 == 0) {
      // Every other one with safe names throughout: the canonical reader must take it.
      e = Envelope{AgentIdentifier{"f1", {}, {}, {}},
                   {AgentIdentifier{"leader", {}, {}, {}}},
                   "formation-f1",
                   e.reply_with,
                   e.in_reply_to == "in reply" ? "" : e.in_reply_to};
      if (auto* s = std::get_if<Step>(&c)) {
        for (auto& robot : s->robots) robot.name = is_safe_word(robot.name) ? robot.name : "f2";
      } else {
        std::get<StepReply>(c).robot.name = "f1";
      }
      EXPECT_TRUE(is_canonical(e, c));
    }
    const std::string body = encode(e, c);
    const std::optional<Received> fast = decode_canonical(body);
    if (is_canonical(e, c)) {
      ASSERT_TRUE(fast.has_value()) << body;
      ++taken;
    }
    if (fast) expect_general_agrees(body, *fast);
  }
  EXPECT_GE(taken, n / 2);
}

TEST(HotPath, DecodeCanonicalLeavesEverythingElseToTheGeneralPath) {
  Envelope e;
  e.sender.name = "f2";
  e.receivers = {AgentIdentifier{"leader", {}, {}, {}}};
  e.conversation_id = "formation-f2";
  e.in_reply_to = "step-12";
  StepReply reply;
  reply.k = 12;
  reply.t = 0.12;
  reply.sent = 1797100200.25;
  reply.robot = RobotReport{"f2", Pose{1.5, -2.0, 0.25}, Twist{0.5, 0.125}};
  reply.commanded = Twist{0.75, 0.1875};
  const std::string body = encode(e, reply);
  ASSERT_TRUE(decode_canonical(body).has_value()) << body;
  EXPECT_EQ(std::get<StepReply>(decode_canonical(body)->content), reply);

  const auto replaced = [&](std::string_view from, std::string_view to) {
    std::string b = body;
    const auto at = b.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return b.replace(at, from.size(), to);
  };
  // Spellings the general path takes and the canonical reader leaves to it.
  for (const std::string& other :
       {replaced("(inform", "(INFORM"), replaced(":status tracking", ":status TRACKING"),
        replaced(":k 12", ":k  12"), replaced(" :t", "\t:t"), body + " ",
        replaced("(twist :v", "(twist  :v"), replaced(":t 0.12", ":t 0.12 :extra 1"),
        replaced(":conversation-id formation-f2", ":conversation-id \"formation-f2\""),
        replaced(" :in-reply-to step-12", " :in-reply-to step-12 :X-note 1"),
        replaced(":v 0.5 ", ":v +0.5 "), replaced(":v 0.5 ", ":v .5 "),
        replaced(":v 0.5 ", ":v 5.e-1 "), replaced(":k 12", ":k +12")}) {
    EXPECT_FALSE(decode_canonical(other).has_value()) << other;
    EXPECT_NO_THROW(decode_message(parse_message(other))) << other;
  }
  // Errors: the general path names them; the canonical reader only declines.
  for (const std::string& bad :
       {replaced(":k 12", ":k 1.5"), replaced(":k 12", ":k -3"), replaced(":t 0.12", ":t 1e999"),
        replaced(":t 0.12", ":t x"), replaced(":status tracking", ":status resting"),
        replaced("fipa-sl", "fipa-sl2"), replaced(":v 0.5 ", ""), body.substr(0, body.size() - 1),
        replaced(":omega 0.125)", ":omega 0.125"), replaced("(inform", "(request")}) {
    EXPECT_FALSE(decode_canonical(bad).has_value()) << bad;
    EXPECT_ANY_THROW(decode_message(parse_message(bad))) << bad;
  }
  // Contents other than step and state.
  EXPECT_FALSE(decode_canonical(encode(e, Join{"f2", 1, {}, {}})).has_value());
  EXPECT_FALSE(
      decode_canonical(encode(e, Cancellation{CancelReason::kShutdown, "bye"})).has_value());
}

TEST(HotPath, DecodeCanonicalAgreesWithTheGeneralPathOnMutatedText) {
  RandomDoubles r(47);
  std::mt19937_64& rng = r.rng();
  const std::string alphabet = " ()\":+-.e0123456789abknrstxyz";
  int taken = 0;
  for (int i = 0, n = random_count(20000); i < n; ++i) {
    Envelope e;
    e.sender.name = "f1";
    e.receivers = {AgentIdentifier{"leader", {}, {}, {}}};
    e.conversation_id = "formation-f1";
    e.reply_with = "step-3";
    Step s;
    s.k = 3;
    s.t = 0.03;
    s.sent = r();
    s.robots = {RobotReport{"leader", Pose{r(), r(), r()}, Twist{r(), r()}}};
    const Content c = rng() % 2 ? Content{s} : Content{random_reply(r)};
    std::string body = encode(e, c);
    for (std::size_t m = 0, edits = 1 + rng() % 3; m < edits && !body.empty(); ++m) {
      const std::size_t at = rng() % body.size();
      const char ch = alphabet[rng() % alphabet.size()];
      switch (rng() % 3) {
        case 0:
          body[at] = ch;
          break;
        case 1:
          body.insert(body.begin() + static_cast<std::ptrdiff_t>(at), ch);
          break;
        default:
          body.erase(at, 1);
      }
    }
    if (const auto fast = decode_canonical(body)) {
      ++taken;
      expect_general_agrees(body, *fast);
    }
  }
  // Some mutants are still canonical (a digit for a digit), so the comparison
  // above is not vacuous; a handful of cases may find none.
  if (random_count(20000) >= 1000) {
    EXPECT_GT(taken, 0);
  }
}

}  // namespace
}  // namespace piconet::acl::ontology
