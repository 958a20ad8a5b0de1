// The contents of a handover of the master's role (acl/PROTOCOL.md section
// 15): join :listen, agree :succession, inform (handover ...), cancel
// :reason handover. Each round-trips with bit-identical doubles, its wire text
// is pinned (section 4's examples are these messages), and every malformed
// field is refused naming its path and the reason.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <bit>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "acl/bit_efficient.hpp"
#include "acl/codec.hpp"
#include "acl/number.hpp"
#include "acl/ontology.hpp"
#include "common/value_bounds.hpp"
#include "ontology_test_support.hpp"
#include "random_count.hpp"

namespace piconet::acl::ontology {
namespace {

using test::random_count;

using test::bits;

/// Finite doubles within +-bound of every kind: zeros of both signs,
/// subnormals, the bound itself, random bit patterns within it, ordinary values.
double bounded(std::mt19937_64& rng, double bound) {
  switch (rng() % 6) {
    case 0:
      return -0.0;
    case 1:
      return std::bit_cast<double>(((rng() & 1) << 63) | (rng() & ((1ull << 52) - 1)));
    case 2:
      return rng() % 2 ? bound : -bound;
    case 3:
      return std::uniform_real_distribution<double>(-10.0, 10.0)(rng);
    default:
      for (;;) {
        const double d = std::bit_cast<double>(rng());
        if (std::isfinite(d) && std::abs(d) <= bound) return d;
      }
  }
}

/// Names of every shape a name may have: safe words, and strings (a space,
/// a digit first, parentheses, a quote).
const std::vector<std::string> kNames = {"leader",     "f1",  "follower_2", "robot-3", "pi.4",
                                         "with space", "3pi", "a(b)",       "quote\"d"};

/// `n` distinct names.
std::vector<std::string> distinct_names(std::mt19937_64& rng, std::size_t n) {
  std::vector<std::string> names = kNames;
  std::shuffle(names.begin(), names.end(), rng);
  names.resize(std::min(n, names.size()));
  return names;
}

Handover random_handover(std::mt19937_64& rng) {
  Handover h;
  h.k = static_cast<std::int64_t>(rng() >> 1);
  const auto robots = distinct_names(rng, 1 + rng() % kNames.size());
  h.to = robots[rng() % robots.size()];
  h.endpoint = rng() % 2 ? "tcp://10.0.0.12:5601" : "rfcomm://hci0/3";
  h.why = static_cast<HandoverReason>(rng() % 3);
  h.out = distinct_names(rng, rng() % 4);
  for (const auto& name : robots) {
    h.robots.push_back(RobotReport{
        name,
        Pose{bounded(rng, kMaxCoordinate), bounded(rng, kMaxCoordinate), bounded(rng, kMaxHeading)},
        Twist{bounded(rng, kMaxSpeed), bounded(rng, kMaxTurnRate)}});
  }
  return h;
}

void expect_same(const Handover& a, const Handover& b) {
  EXPECT_EQ(a.k, b.k);
  EXPECT_EQ(a.to, b.to);
  EXPECT_EQ(a.endpoint, b.endpoint);
  EXPECT_EQ(a.why, b.why);
  EXPECT_EQ(a.out, b.out);
  ASSERT_EQ(a.robots.size(), b.robots.size());
  for (std::size_t i = 0; i < a.robots.size(); ++i) {
    EXPECT_EQ(a.robots[i].name, b.robots[i].name);
    EXPECT_EQ(bits(a.robots[i].pose.x), bits(b.robots[i].pose.x)) << i;
    EXPECT_EQ(bits(a.robots[i].pose.y), bits(b.robots[i].pose.y)) << i;
    EXPECT_EQ(bits(a.robots[i].pose.theta), bits(b.robots[i].pose.theta)) << i;
    EXPECT_EQ(bits(a.robots[i].twist.v), bits(b.robots[i].twist.v)) << i;
    EXPECT_EQ(bits(a.robots[i].twist.omega), bits(b.robots[i].twist.omega)) << i;
  }
}

void expect_same(const Succession& a, const Succession& b) {
  EXPECT_EQ(a.digest, b.digest);
  EXPECT_EQ(bits(a.lost_after), bits(b.lost_after));
  EXPECT_EQ(bits(a.deadline), bits(b.deadline));
  EXPECT_EQ(a.line, b.line);
}

Envelope envelope(const std::string& from, const std::string& to) {
  Envelope e;
  e.sender.name = from;
  e.receivers = {AgentIdentifier{to, {}, {}, {}}};
  e.conversation_id = "formation-" + (from == "leader" ? to : from);
  return e;
}

/// Content -> text -> content, and the same through a whole message; the
/// text of what comes back is the text sent (encode -> decode -> encode).
template <typename T>
T handover_round_trip(const T& content) {
  const std::string text = encode_content(content);
  EXPECT_EQ(encode_expression(parse_expression(text)), text);  // the canonical form
  const T via_text = std::get<T>(decode_content(text));
  EXPECT_EQ(encode_content(via_text), text);
  Envelope env = envelope("leader", "f1");
  env.reply_with = "step-7";
  const Message m = make_message(env, content);
  const std::string wire = encode_message(m);
  const Received r = decode_message(parse_message(wire));
  EXPECT_EQ(r.envelope, env);
  const T via_message = std::get<T>(r.content);
  EXPECT_EQ(encode_message(make_message(r.envelope, via_message)), wire);
  return via_message;
}

using test::expect_content_error;

// The three robots of PROTOCOL.md section 4 at t_12: leader and f1 as the
// step example has them, f2 as its state example.
const RobotReport kLeader12{"leader",
                            Pose{0.11997120165906365, 0.0071993088082999, 0.11995680552909628},
                            Twist{0.9998000199986667, 0.019997333493332}};
const RobotReport kF1At12{"f1", Pose{-1.8125617458318004, 0.9503376829407613, -0.08329513104203544},
                          Twist{1.3054018126245728, -0.4127691308291716}};
const RobotReport kF2At12{"f2", Pose{-1.3412170301196544, -1.9587310716003112, 0.10683149436418012},
                          Twist{1.2207744405436396, 0.3305185939917651}};

/// scenario_digest() of scenarios/examples/handover_three_robots.json.
const std::string kDigest = "aa073fb1520ac69192df83fcbc1d65edee0c3d497de713b8e01c4a2203256e2a";

Handover document_handover() {
  return Handover{12,
                  "f1",
                  "tcp://10.0.0.11:5601",
                  HandoverReason::kScheduled,
                  {},
                  {kLeader12, kF1At12, kF2At12}};
}

/// PROTOCOL.md section 4's SSC agree of f2, with a line of succession.
Assignment document_agree() {
  Assignment a;
  a.follower.name = "f2";
  a.dt = 0.01;
  a.steps = 2000;
  a.duration = 20.0;
  a.clock = ClockSpec{ClockSpec::Mode::kLockstep, 50.0, 0.2};
  a.follower.initial_pose = Pose{-1.5, -2.0, 0.0};
  SscLaw law;
  law.leader_1 = "leader";
  law.leader_2 = "f1";
  law.target.l_1d = 2.0;
  law.target.l_2d = 2.5;
  law.target.d = 0.3;
  law.target.min_sin = 0.001;
  law.gains = {1.0, 1.5};
  law.phi_1d = 2.0943951023931957;
  law.phi_2d = -2.0943951023931957;
  a.follower.law = law;
  a.follower.schedule = {ScheduleEntry{10.0, std::nullopt, std::nullopt, 1.5, std::nullopt}};
  a.succession = Succession{kDigest, 0.5, 10.0, {"f1"}, {{"f1", "tcp://10.0.0.11:5601"}}};
  return a;
}

// ------------------------------------------------- agree :succession :endpoints

TEST(Handover, TheCandidatesEndpointsRoundTripAndNameRobotsOfTheLine) {
  Assignment a = document_agree();
  a.succession->line = {"f1", "f2"};
  a.succession->endpoints = {{"f2", "rfcomm://hci0/3"}, {"f1", "tcp://10.0.0.11:5601"}};
  const std::string text = encode_content(a);
  EXPECT_THAT(text, ::testing::HasSubstr(
                        ":line (f1 f2) :endpoints ((endpoint :robot f2 :uri \"rfcomm://hci0/3\") "
                        "(endpoint :robot f1 :uri \"tcp://10.0.0.11:5601\"))"));
  const auto back = std::get<Assignment>(decode_content(text));
  ASSERT_TRUE(back.succession);
  EXPECT_EQ(back.succession->endpoints, a.succession->endpoints);
  EXPECT_EQ(*back.succession->endpoint_of("f2"), "rfcomm://hci0/3");
  EXPECT_EQ(back.succession->endpoint_of("leader"), nullptr);
  const auto error_of = [&](const std::string& from, const std::string& to) {
    std::string t = text;
    t.replace(t.find(from), from.size(), to);
    try {
      (void)decode_content(t);
    } catch (const OntologyError& e) {
      return std::string(e.what());
    }
    return std::string("decoded");
  };
  EXPECT_THAT(error_of("(endpoint :robot f2", "(endpoint :robot f9"),
              ::testing::HasSubstr("succession.endpoints[0].robot: f9 is not in the line"));
  EXPECT_THAT(error_of("(endpoint :robot f2", "(endpoint :robot f1"),
              ::testing::HasSubstr("succession.endpoints[1].robot: f1 is given twice"));
  EXPECT_THAT(error_of("\"rfcomm://hci0/3\"", "\"rfcomm://hci0 3\""),
              ::testing::HasSubstr("succession.endpoints[0].uri: byte 13 is 0x20"));
}

// ------------------------------------------------------------ join :listen

TEST(Handover, JoinListenRoundTrips) {
  const Join j{"f1", 1, std::nullopt, "tcp://10.0.0.11:5601"};
  EXPECT_EQ(handover_round_trip(j), j);
  EXPECT_EQ(encode_content(j), "(join :robot f1 :version 1 :listen \"tcp://10.0.0.11:5601\")");
  const Join both{"f1", 1, Pose{-1.8125617458318004, 0.1, -0.0}, "rfcomm://hci0/3"};
  const Join back = handover_round_trip(both);
  EXPECT_EQ(back, both);
  EXPECT_EQ(bits(back.pose->theta), bits(-0.0));
  EXPECT_EQ(encode_content(both),
            "(join :robot f1 :version 1 :pose (pose :x -1.8125617458318004 :y 0.1 :theta -0) "
            ":listen \"rfcomm://hci0/3\")");
  // The longest endpoint, and every printable byte.
  std::string printable;
  for (char c = '!'; c <= '~'; ++c) printable += c;
  for (const std::string& uri : {std::string(256, 'x'), printable}) {
    EXPECT_EQ(handover_round_trip(Join{"f1", 1, std::nullopt, uri}).listen, uri);
  }
  // A word is read as well as a string (as :via and :text are).
  EXPECT_EQ(std::get<Join>(decode_content("(join :robot f1 :version 1 :listen tcp:x)")).listen,
            "tcp:x");
  EXPECT_FALSE(std::get<Join>(decode_content("(join :robot f1 :version 1)")).listen.has_value());
}

TEST(Handover, JoinListenErrorsNameTheField) {
  const std::string head = "(join :robot f1 :version 1 :listen ";
  expect_content_error(head + "\"\")", "join.listen: the endpoint is empty");
  expect_content_error(head + "\"" + std::string(257, 'x') + "\")",
                       "join.listen: 257 bytes: an endpoint is at most 256");
  expect_content_error(
      head + "\"tcp://a b\")",
      "join.listen: byte 7 is 0x20: an endpoint is printable ASCII without spaces");
  expect_content_error(
      head + "#3\"a\tb)",
      "join.listen: byte 1 is 0x09: an endpoint is printable ASCII without spaces");
  expect_content_error(
      head + "\"tcp://\xc3\xa9\")",
      "join.listen: byte 6 is 0xc3: an endpoint is printable ASCII without spaces");
  expect_content_error(
      head + "#1\"\x7f)",
      "join.listen: byte 0 is 0x7f: an endpoint is printable ASCII without spaces");
  expect_content_error(head + "5601)", "join.listen: expected a string, got number 5601");
  expect_content_error(head + "(tcp))", "join.listen: expected a string, got a list (tcp ...)");
}

// ------------------------------------------------------ agree :succession

TEST(Handover, AgreeSuccessionRoundTripsBitIdentical) {
  std::mt19937_64 rng(61);
  for (int i = 0, n = random_count(200); i < n; ++i) {
    Assignment a = document_agree();
    Succession s;
    static constexpr char kHex[] = "0123456789abcdef";
    for (int d = 0; d < 64; ++d) s.digest += kHex[rng() % 16];
    // Any finite double > 0: subnormal, the largest, random bits.
    const auto positive = [&] {
      switch (rng() % 3) {
        case 0:
          return std::numeric_limits<double>::denorm_min();
        case 1:
          return DBL_MAX;
        default:
          for (;;) {
            const double d = std::bit_cast<double>(rng() >> 1);
            if (std::isfinite(d) && d > 0.0) return d;
          }
      }
    };
    s.lost_after = positive();
    s.deadline = positive();
    s.line = distinct_names(rng, 1 + rng() % kNames.size());
    a.succession = s;
    const Assignment back = handover_round_trip(a);
    ASSERT_TRUE(back.succession.has_value());
    expect_same(*back.succession, s);
  }
  // Without one, there is none.
  Assignment plain = document_agree();
  plain.succession.reset();
  EXPECT_FALSE(handover_round_trip(plain).succession.has_value());
  EXPECT_EQ(encode_content(plain).find("succession"), std::string::npos);
}

TEST(Handover, AgreeSuccessionComesAfterSensing) {
  Assignment a = document_agree();
  estimation::SensingSpec sensing;
  sensing.mode = estimation::SensingMode::kObserved;
  sensing.range_sigma = 0.01;
  sensing.bearing_sigma = 0.02;
  sensing.seed = 7;
  sensing.accel_sigma = 0.5;
  sensing.angular_accel_sigma = 0.25;
  a.follower.sensing = sensing;
  a.succession = Succession{kDigest, 0.25, 2.5, {"f1", "with space", "leader"}, {}};
  const std::string text = encode_content(a);
  EXPECT_THAT(text, ::testing::EndsWith(
                        ":angular-accel-sigma 0.25) :succession (succession :digest \"" + kDigest +
                        "\" :lost-after 0.25 :deadline 2.5 :line (f1 \"with space\" leader)))"));
  const Assignment back = handover_round_trip(a);
  ASSERT_TRUE(back.follower.sensing.has_value());
  EXPECT_EQ(back.follower.sensing->seed, 7u);
  expect_same(*back.succession, *a.succession);
}

TEST(Handover, AgreeSuccessionErrorsNameThePath) {
  const std::string head =
      "(assignment :robot f1 :dt 0.01 :steps 10 :duration 0.1 "
      ":clock (clock :mode lockstep :rate-hz 50 :stale-after 0.2) "
      ":initial-pose (pose :x 0 :y 0 :theta 0) "
      ":law (sbc :leader leader :l-d 2 :phi-d 1 :d 1 :k-1 1 :k-2 1) :schedule () :succession ";
  const auto with = [&](const std::string& digest, const std::string& lost_after,
                        const std::string& deadline, const std::string& line) {
    return head + "(succession :digest " + digest + " :lost-after " + lost_after + " :deadline " +
           deadline + " :line " + line + "))";
  };
  const std::string d = "\"" + kDigest + "\"";
  // A good one first, so that each error below is the only thing wrong.
  const auto good = std::get<Assignment>(decode_content(with(d, "0.5", "10", "(f1 f2)")));
  ASSERT_TRUE(good.succession.has_value());
  EXPECT_EQ(good.succession->line, (std::vector<std::string>{"f1", "f2"}));
  // A digest that starts with a letter may come as a word, and is read as one.
  EXPECT_EQ(
      std::get<Assignment>(decode_content(with(kDigest, "0.5", "10", "(f1)"))).succession->digest,
      kDigest);

  const std::string why =
      "assignment.succession.digest: expected 64 lowercase hex digits "
      "(SHA-256), got ";
  expect_content_error(with("\"abc\"", "0.5", "10", "(f1)"), why + "string \"abc\"");
  expect_content_error(with("\"" + kDigest + "0\"", "0.5", "10", "(f1)"),
                       why + "string \"" + kDigest.substr(0, 40) + "...\"");
  std::string upper = kDigest;
  upper[0] = 'A';
  expect_content_error(with("\"" + upper + "\"", "0.5", "10", "(f1)"),
                       why + "string \"" + upper.substr(0, 40) + "...\"");
  std::string not_hex = kDigest;
  not_hex[63] = 'g';
  expect_content_error(with("\"" + not_hex + "\"", "0.5", "10", "(f1)"),
                       why + "string \"" + not_hex.substr(0, 40) + "...\"");
  expect_content_error(with(std::string(64, '1'), "0.5", "10", "(f1)"),
                       "assignment.succession.digest: expected a string, got number " +
                           std::string(40, '1') + "...");
  expect_content_error(head + "(succession :lost-after 0.5 :deadline 10 :line (f1)))",
                       "assignment.succession: missing :digest");

  expect_content_error(with(d, "0", "10", "(f1)"),
                       "assignment.succession.lost-after: 0 must be > 0");
  expect_content_error(with(d, "-0", "10", "(f1)"),
                       "assignment.succession.lost-after: -0 must be > 0");
  expect_content_error(with(d, "-1.5", "10", "(f1)"),
                       "assignment.succession.lost-after: -1.5 must be > 0");
  expect_content_error(with(d, "inf", "10", "(f1)"),
                       "assignment.succession.lost-after: expected a number, got word inf");
  expect_content_error(with(d, "0.5", "0", "(f1)"),
                       "assignment.succession.deadline: 0 must be > 0");
  expect_content_error(with(d, "0.5", "1e999", "(f1)"),
                       "assignment.succession.deadline: number \"1e999\" at byte 0: magnitude "
                       "outside the range of a double (overflow or underflow)");

  expect_content_error(with(d, "0.5", "10", "()"),
                       "assignment.succession.line: must name 1 to 255 robots, names 0");
  std::string many = "(";
  for (int i = 0; i < 256; ++i) many += (i ? " r" : "r") + std::to_string(i);
  many += ")";
  expect_content_error(with(d, "0.5", "10", many),
                       "assignment.succession.line: must name 1 to 255 robots, names 256");
  expect_content_error(with(d, "0.5", "10", "(f1 f1)"),
                       "assignment.succession.line[1]: f1 is named twice (also line[0])");
  expect_content_error(with(d, "0.5", "10", "(f1 f2 \"f1\")"),
                       "assignment.succession.line[2]: f1 is named twice (also line[0])");
  expect_content_error(with(d, "0.5", "10", "(f1 \"\")"),
                       "assignment.succession.line[1]: the name is empty");
  expect_content_error(with(d, "0.5", "10", "(f1 7)"),
                       "assignment.succession.line[1]: expected a name (word or string), got "
                       "number 7");
  expect_content_error(with(d, "0.5", "10", "f1"),
                       "assignment.succession.line: expected a list, got word f1");
  expect_content_error(head + "(line :line (f1)))",
                       "assignment.succession: expected (succession ...), got a list (line ...)");
  // 255 names are fine.
  many = "(";
  for (int i = 0; i < 255; ++i) many += (i ? " r" : "r") + std::to_string(i);
  many += ")";
  EXPECT_EQ(
      std::get<Assignment>(decode_content(with(d, "0.5", "10", many))).succession->line.size(),
      255u);
}

// ---------------------------------------------------------- inform handover

TEST(Handover, HandoverRoundTripsBitIdentical) {
  std::mt19937_64 rng(62);
  for (int i = 0, n = random_count(300); i < n; ++i) {
    const Handover h = random_handover(rng);
    const Handover back = handover_round_trip(h);
    expect_same(back, h);
    EXPECT_EQ(back, h);
  }
}

TEST(Handover, HandoverWireTextIsPinned) {
  const Handover h = document_handover();
  EXPECT_EQ(encode_content(h),
            "(handover :k 12 :to f1 :endpoint \"tcp://10.0.0.11:5601\" :why scheduled :out () "
            ":robots ((robot :name leader :x 0.11997120165906365 :y 0.0071993088082999 :theta "
            "0.11995680552909628 :v 0.9998000199986667 :omega 0.019997333493332) (robot :name f1 "
            ":x -1.8125617458318004 :y 0.9503376829407613 :theta -0.08329513104203544 :v "
            "1.3054018126245728 :omega -0.4127691308291716) (robot :name f2 :x "
            "-1.3412170301196544 :y -1.9587310716003112 :theta 0.10683149436418012 :v "
            "1.2207744405436396 :omega 0.3305185939917651)))");
  // PROTOCOL.md section 4, "inform (handover)", byte for byte.
  EXPECT_EQ(
      encode_message(make_message(envelope("leader", "f2"), h)),
      "(inform :sender (agent-identifier :name leader) :receiver (set (agent-identifier :name "
      "f2)) :content #506\"(handover :k 12 :to f1 :endpoint \"tcp://10.0.0.11:5601\" :why "
      "scheduled :out () :robots ((robot :name leader :x 0.11997120165906365 :y "
      "0.0071993088082999 :theta 0.11995680552909628 :v 0.9998000199986667 :omega "
      "0.019997333493332) (robot :name f1 :x -1.8125617458318004 :y 0.9503376829407613 :theta "
      "-0.08329513104203544 :v 1.3054018126245728 :omega -0.4127691308291716) (robot :name f2 "
      ":x -1.3412170301196544 :y -1.9587310716003112 :theta 0.10683149436418012 :v "
      "1.2207744405436396 :omega 0.3305185939917651))) :language fipa-sl :ontology "
      "piconet-formation :protocol fipa-subscribe :conversation-id formation-f2)");
  // Every reason word, and a robot out.
  for (const auto why :
       {HandoverReason::kScheduled, HandoverReason::kLost, HandoverReason::kSilent}) {
    Handover o = h;
    o.why = why;
    o.out = {"leader", "a b"};
    EXPECT_THAT(encode_content(o), ::testing::HasSubstr(" :why " + std::string(to_string(why)) +
                                                        " :out (leader \"a b\") :robots ("));
    EXPECT_EQ(handover_round_trip(o), o);
  }
  EXPECT_EQ(to_string(HandoverReason::kScheduled), "scheduled");
  EXPECT_EQ(to_string(HandoverReason::kLost), "lost");
  EXPECT_EQ(to_string(HandoverReason::kSilent), "silent");
  EXPECT_EQ(performative_of(h), Performative::kInform);
}

TEST(Handover, AgreeWithSuccessionWireTextIsPinned) {
  // PROTOCOL.md section 4, "agree (with succession)", byte for byte.
  Envelope e = envelope("leader", "f2");
  e.in_reply_to = "join-f2";
  EXPECT_EQ(
      encode_message(make_message(e, document_agree())),
      "(agree :sender (agent-identifier :name leader) :receiver (set (agent-identifier :name "
      "f2)) :content #550\"(assignment :robot f2 :dt 0.01 :steps 2000 :duration 20 :clock "
      "(clock :mode lockstep :rate-hz 50 :stale-after 0.2) :initial-pose (pose :x -1.5 :y -2 "
      ":theta 0) :law (ssc :leader-1 leader :leader-2 f1 :l-1d 2 :l-2d 2.5 :d 0.3 :min-sin "
      "0.001 :k-1 1 :k-2 1.5 :phi-1d 2.0943951023931957 :phi-2d -2.0943951023931957) :schedule "
      "((change :t 10 :l-1d 1.5)) :succession (succession :digest "
      "\"aa073fb1520ac69192df83fcbc1d65edee0c3d497de713b8e01c4a2203256e2a\" :lost-after 0.5 "
      ":deadline 10 :line (f1) :endpoints ((endpoint :robot f1 :uri \"tcp://10.0.0.11:5601\"))))"
      " :language fipa-sl :ontology piconet-formation :protocol "
      "fipa-subscribe :conversation-id formation-f2 :in-reply-to join-f2)");
}

TEST(Handover, HandoverErrorsNameThePath) {
  const std::string robot = "(robot :name leader :x 1 :y 2 :theta 3 :v 4 :omega 5)";
  const auto with = [&](const std::string& k, const std::string& to, const std::string& endpoint,
                        const std::string& why, const std::string& out, const std::string& robots) {
    return "(handover :k " + k + " :to " + to + " :endpoint " + endpoint + " :why " + why +
           " :out " + out + " :robots " + robots + ")";
  };
  const std::string ep = "\"tcp://10.0.0.11:5601\"";
  const std::string robots = "(" + robot + ")";
  // A good one first.
  const auto good = std::get<Handover>(decode_content(with("0", "f1", ep, "lost", "()", robots)));
  EXPECT_EQ(good.why, HandoverReason::kLost);
  EXPECT_TRUE(good.out.empty());
  EXPECT_EQ(
      std::get<Handover>(decode_content(with("3", "f1", ep, "SILENT", "(leader)", robots))).why,
      HandoverReason::kSilent);

  expect_content_error(with("-1", "f1", ep, "lost", "()", robots), "handover.k: -1 must be >= 0");
  expect_content_error(with("1.5", "f1", ep, "lost", "()", robots),
                       "handover.k: expected an integer, got number 1.5");
  expect_content_error(
      "(handover :to f1 :endpoint " + ep + " :why lost :out () :robots " + robots + ")",
      "handover: missing :k");
  expect_content_error(with("1", "\"\"", ep, "lost", "()", robots),
                       "handover.to: the name is empty");
  expect_content_error(with("1", "(f1)", ep, "lost", "()", robots),
                       "handover.to: expected a name (word or string), got a list (f1 ...)");
  expect_content_error(with("1", "f1", "\"tcp://a b:1\"", "lost", "()", robots),
                       "handover.endpoint: byte 7 is 0x20: an endpoint is printable ASCII without "
                       "spaces");
  expect_content_error(with("1", "f1", "\"" + std::string(300, 'u') + "\"", "lost", "()", robots),
                       "handover.endpoint: 300 bytes: an endpoint is at most 256");
  expect_content_error(with("1", "f1", "\"\"", "lost", "()", robots),
                       "handover.endpoint: the endpoint is empty");
  expect_content_error(with("1", "f1", ep, "bored", "()", robots),
                       "handover.why: expected one of scheduled, lost, silent, got word bored");
  expect_content_error(
      with("1", "f1", ep, "\"lost\"", "()", robots),
      "handover.why: expected one of scheduled, lost, silent, got string \"lost\"");
  expect_content_error(with("1", "f1", ep, "lost", "leader", robots),
                       "handover.out: expected a list, got word leader");
  expect_content_error(with("1", "f1", ep, "lost", "(leader f2 leader)", robots),
                       "handover.out[2]: leader is named twice (also out[0])");
  expect_content_error(with("1", "f1", ep, "lost", "(leader 3)", robots),
                       "handover.out[1]: expected a name (word or string), got number 3");
  std::string many = "(";
  for (int i = 0; i < 256; ++i) many += (i ? " r" : "r") + std::to_string(i);
  many += ")";
  expect_content_error(with("1", "f1", ep, "lost", many, robots),
                       "handover.out: must name 0 to 255 robots, names 256");

  expect_content_error(with("1", "f1", ep, "lost", "()", "()"),
                       "handover.robots: must hold 1 to 255 robots, holds 0");
  std::string too_many = "(";
  for (int i = 0; i < 256; ++i) {
    too_many += (i ? " " : "") + std::string("(robot :name r") + std::to_string(i) +
                " :x 0 :y 0 :theta 0 :v 0 :omega 0)";
  }
  too_many += ")";
  expect_content_error(with("1", "f1", ep, "lost", "()", too_many),
                       "handover.robots: must hold 1 to 255 robots, holds 256");
  expect_content_error(with("1", "f1", ep, "lost", "()", "(" + robot + " " + robot + ")"),
                       "handover.robots[1].name: leader is given twice (also robots[0])");
  const auto third = [&](const std::string& r) {
    return with("1", "f1", ep, "lost", "()",
                "(" + robot + " (robot :name f1 :x 0 :y 0 :theta 0 :v 0 :omega 0) " + r + ")");
  };
  expect_content_error(third("(robot :name f2 :x foo :y 0 :theta 0 :v 0 :omega 0)"),
                       "handover.robots[2].x: expected a number, got word foo");
  expect_content_error(third("(robot :name f2 :x 0 :y 0 :theta 0 :v 0)"),
                       "handover.robots[2]: missing :omega");
  // The bounds of acl/bounds.hpp, as a state's robot has them.
  expect_content_error(
      third("(robot :name f2 :x 1000000.0000000001 :y 0 :theta 0 :v 0 :omega 0)"),
      "handover.robots[2].x: 1000000.0000000001 must be finite and within +-1e+06 m");
  // PROTOCOL.md section 4's example of the error.
  expect_content_error(third("(robot :name f2 :x 1e7 :y 0 :theta 0 :v 0 :omega 0)"),
                       "handover.robots[2].x: 1e+07 must be finite and within +-1e+06 m");
  expect_content_error(third("(robot :name f2 :x 0 :y -1.7e308 :theta 0 :v 0 :omega 0)"),
                       "handover.robots[2].y: -1.7e+308 must be finite and within +-1e+06 m");
  expect_content_error(third("(robot :name f2 :x 0 :y 0 :theta 101 :v 0 :omega 0)"),
                       "handover.robots[2].theta: 101 must be finite and within +-100 rad");
  expect_content_error(third("(robot :name f2 :x 0 :y 0 :theta 0 :v 1e5 :omega 0)"),
                       "handover.robots[2].v: 1e+05 must be finite and within +-10000 m/s");
  expect_content_error(third("(robot :name f2 :x 0 :y 0 :theta 0 :v 0 :omega -1e6)"),
                       "handover.robots[2].omega: -1e+06 must be finite and within +-1e+05 "
                       "rad/s");
  // At the bounds, fine.
  EXPECT_NO_THROW(
      decode_content(third("(robot :name f2 :x 1e6 :y -1e6 :theta -100 :v 1e4 :omega 1e5)")));
}

// ------------------------------------------------------- cancel :reason handover

TEST(Handover, CancelReasonHandover) {
  EXPECT_EQ(to_string(CancelReason::kHandover), "handover");
  const Cancellation c{CancelReason::kHandover, "f1 leads from step 12"};
  EXPECT_EQ(handover_round_trip(c), c);
  EXPECT_EQ(encode_content(c), "(end :reason handover :text \"f1 leads from step 12\")");
  EXPECT_EQ(std::get<Cancellation>(decode_content("(end :reason HANDOVER)")).reason,
            CancelReason::kHandover);
  expect_content_error("(end :reason hand-over)",
                       "end.reason: expected one of run-complete, shutdown, peer-lost, error, "
                       "handover, got word hand-over");
}

// ------------------------------------------------------------ whole messages

TEST(Handover, AHandoverIsReceivedAsAStepIs) {
  // inform from the master's side: decode_message takes it as it takes a
  // step; the hot path leaves it to the general path (its content holds the
  // endpoint's quotes, so it travels byte-length encoded) and does not
  // misread it.
  const Handover h = document_handover();
  const Envelope e = envelope("leader", "f2");
  const std::string body = encode(e, h);
  EXPECT_EQ(body, encode_message(make_message(e, h)));
  EXPECT_FALSE(decode_canonical(body).has_value());
  const Received r = decode_message(parse_message(body));
  EXPECT_EQ(r.envelope, e);
  EXPECT_EQ(std::get<Handover>(r.content), h);
  // With no quote inside (the endpoint a word) the content travels as a
  // plain "..." string, as a step does: still no step for the hot path.
  Message m = make_message(e, h);
  m.content =
      "(handover :k 12 :to f1 :endpoint tcp:x :why lost :out () :robots ((robot :name leader "
      ":x 0 :y 0 :theta 0 :v 0 :omega 0)))";
  const std::string plain = encode_message(m);
  ASSERT_EQ(plain.find('#'), std::string::npos) << plain;
  EXPECT_FALSE(decode_canonical(plain).has_value());
  EXPECT_EQ(std::get<Handover>(decode_message(parse_message(plain)).content).endpoint, "tcp:x");
  // A handover under another performative is refused.
  for (const Performative p :
       {Performative::kAgree, Performative::kCancel, Performative::kSubscribe}) {
    Message wrong = make_message(e, h);
    wrong.performative = p;
    try {
      (void)decode_message(wrong);
      ADD_FAILURE() << acl::to_string(p);
    } catch (const OntologyError& err) {
      EXPECT_EQ(err.kind(), OntologyError::Kind::kPerformative);
      EXPECT_EQ(std::string(err.what()), "performative: " + std::string(acl::to_string(p)) +
                                             " can not carry this content (inform carries it)");
    }
  }
}

TEST(Handover, AHandoverMessageRoundTripsInTheBitEfficientForm) {
  std::mt19937_64 rng(63);
  for (int i = 0, n = random_count(50); i < n; ++i) {
    const Handover h = i == 0 ? document_handover() : random_handover(rng);
    const Message m = make_message(envelope("leader", "f2"), h);
    const std::string bytes = encode_bit_efficient(m);
    EXPECT_TRUE(is_bit_efficient(bytes));
    const Message back = decode_bit_efficient(bytes);
    EXPECT_EQ(back, m);
    EXPECT_EQ(encode_bit_efficient(back), bytes);
    const Received r = decode_message(decode_any(bytes));
    expect_same(std::get<Handover>(r.content), h);
    if (i == 0) {
      EXPECT_LT(bytes.size(), encode_message(m).size());
    }
  }
}

}  // namespace
}  // namespace piconet::acl::ontology
