// The bit-efficient codec (FIPA SC00069): every message the project sends
// round-trips, and so does every message the string codec reads (string ->
// Message -> bit-efficient -> Message -> string gives the string back); the
// test vectors of acl/PROTOCOL.md section 12 are what the encoder writes;
// doubles come back bit for bit; malformed input is refused at the byte
// that breaks the rule.
#include "acl/bit_efficient.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <bit>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "acl/codec.hpp"
#include "acl/message_size.hpp"
#include "acl/number.hpp"
#include "acl/ontology.hpp"
#include "common/link/link_schedule.hpp"
#include "random_count.hpp"

namespace piconet::acl {
namespace {

using ::testing::HasSubstr;

std::string from_hex(std::string_view hex) {
  std::string out;
  unsigned value = 0;
  int nibbles = 0;
  for (const char c : hex) {
    int v = -1;
    if (c >= '0' && c <= '9') v = c - '0';
    if (c >= 'a' && c <= 'f') v = c - 'a' + 10;
    if (c >= 'A' && c <= 'F') v = c - 'A' + 10;
    if (v < 0) continue;
    value = value << 4 | static_cast<unsigned>(v);
    if (++nibbles == 2) {
      out += static_cast<char>(value);
      value = 0;
      nibbles = 0;
    }
  }
  EXPECT_EQ(nibbles, 0) << hex;
  return out;
}

std::string to_hex(std::string_view bytes) {
  constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  for (const char c : bytes) {
    const auto b = static_cast<unsigned char>(c);
    if (!out.empty()) out += ' ';
    out += kHex[b >> 4];
    out += kHex[b & 0xF];
  }
  return out;
}

std::string read_protocol_document() {
  const auto doc = std::filesystem::path(PICONET_PROTOCOL_DOC);
  std::ifstream in(doc);
  EXPECT_TRUE(in) << "cannot open " << doc;
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

/// The text between the headings `from` and `to` ("\n## 4.", "\n## 5.").
std::string section(const std::string& doc, const std::string& from, const std::string& to) {
  const auto begin = doc.find(from);
  const auto end = doc.find(to, begin == std::string::npos ? 0 : begin + 1);
  EXPECT_NE(begin, std::string::npos) << from;
  if (begin == std::string::npos) return "";
  return doc.substr(begin, end == std::string::npos ? std::string::npos : end - begin);
}

/// The one-line examples (code blocks) of section 4: every message the
/// project sends, one of each kind.
std::vector<std::string> protocol_examples() {
  std::istringstream in(section(read_protocol_document(), "\n## 4.", "\n## 5."));
  std::vector<std::string> lines;
  std::string line;
  bool in_block = false;
  while (std::getline(in, line)) {
    if (line.starts_with("```")) {
      in_block = !in_block;
    } else if (in_block) {
      lines.push_back(line);
    }
  }
  return lines;
}

struct Vector {
  std::string name, text, hex;
};

/// The test vectors of section 12: "### Vector: NAME", then a code block of
/// the message in the string form and one of its bytes in hexadecimal.
std::vector<Vector> protocol_vectors() {
  std::istringstream in(section(read_protocol_document(), "\n### Test vectors", "\n## 13."));
  std::vector<Vector> vectors;
  std::string line;
  int block = -1;  // the code block being read in the current vector
  bool in_block = false;
  while (std::getline(in, line)) {
    if (line.starts_with("#### ")) {
      vectors.push_back({line.substr(5), "", ""});
      block = -1;
    } else if (line.starts_with("```")) {
      in_block = !in_block;
      if (in_block) ++block;
    } else if (in_block && !vectors.empty()) {
      (block == 0 ? vectors.back().text : vectors.back().hex) += line + (block == 0 ? "" : " ");
    }
  }
  return vectors;
}

void expect_round_trip(const Message& m) {
  const std::string bytes = encode_bit_efficient(m);
  ASSERT_TRUE(is_bit_efficient(bytes));
  const Message back = decode_bit_efficient(bytes);
  EXPECT_EQ(back, m);
  EXPECT_EQ(encode_bit_efficient(back), bytes);
  EXPECT_EQ(encode_message(back), encode_message(m));
}

TEST(BitEfficient, EveryMessageOfTheProtocolRoundTrips) {
  // join, agree (SSC and SBC), refuse, step, state, braking state, both
  // cancels, not-understood, and those of a handover (a candidate's join,
  // an agree with succession, the handover, its cancel): string -> Message -> bit-efficient ->
  // Message
  // -> string gives the example back, and is smaller.
  const auto examples = protocol_examples();
  ASSERT_EQ(examples.size(), 14u);
  for (const auto& line : examples) {
    SCOPED_TRACE(line);
    const Message m = parse_message(line);
    const std::string bytes = encode_bit_efficient(m);
    const Message back = decode_bit_efficient(bytes);
    EXPECT_EQ(back, m);
    EXPECT_EQ(encode_message(back), line);
    EXPECT_LT(bytes.size(), line.size());
    // The ontology reads it as it reads the string form.
    const auto a = ontology::decode_message(m);
    const auto b = ontology::decode_message(back);
    EXPECT_EQ(a.envelope, b.envelope);
    EXPECT_EQ(ontology::encode_content(a.content), ontology::encode_content(b.content));
  }
}

TEST(BitEfficient, NominalSizesAreThoseOfTheExamplesEncoded) {
  // link::nominal_message_size is the string form of section 4's step and
  // state; bit_efficient_message_size must be the same messages encoded.
  const auto examples = protocol_examples();
  ASSERT_EQ(examples.size(), 14u);
  std::size_t checked = 0;
  for (const auto& line : examples) {
    const Message m = parse_message(line);
    const auto r = ontology::decode_message(m);
    if (const auto* step = std::get_if<ontology::Step>(&r.content)) {
      for (std::size_t n = 1; n <= step->robots.size(); ++n) {
        ontology::Step fewer = *step;
        fewer.robots.resize(n);
        const Message mn = ontology::make_message(r.envelope, fewer);
        EXPECT_EQ(encode_message(mn).size(),
                  link::nominal_message_size(link::MessageKind::kStep, n));
        EXPECT_EQ(encode_bit_efficient(mn).size(),
                  bit_efficient_message_size(link::MessageKind::kStep, n));
        ++checked;
      }
    }
    const auto* state = std::get_if<ontology::StepReply>(&r.content);
    if (state && state->status == ontology::FollowerStatus::kTracking) {
      EXPECT_EQ(line.size(), link::nominal_message_size(link::MessageKind::kState, 1));
      EXPECT_EQ(encode_bit_efficient(m).size(),
                bit_efficient_message_size(link::MessageKind::kState, 1));
      ++checked;
    }
  }
  EXPECT_EQ(checked, 3u);
}

TEST(BitEfficient, TestVectorsOfTheProtocolDocument) {
  const auto vectors = protocol_vectors();
  ASSERT_GE(vectors.size(), 4u);
  for (const auto& v : vectors) {
    SCOPED_TRACE(v.name);
    const Message m = parse_message(v.text);
    EXPECT_EQ(to_hex(encode_bit_efficient(m)), to_hex(from_hex(v.hex)));
    const Message back = decode_bit_efficient(from_hex(v.hex));
    EXPECT_EQ(back, m);
    EXPECT_EQ(encode_message(back), v.text);
  }
}

TEST(BitEfficient, MessagesOfTheWholeStringGrammarRoundTrip) {
  using namespace std::string_literals;
  const std::string texts[] = {
      "(inform)",
      "(cfp :sender (agent-identifier :name a :addresses (sequence tcp://h:1 \"not a word\") "
      ":resolvers (sequence (agent-identifier :name r :X-depth 2)) :X-note \"n\") "
      ":receiver (set (agent-identifier :name b) (agent-identifier :name c)) "
      ":reply-to (set (agent-identifier :name d)) :content #3\"a\"b :language (sl 2) "
      ":encoding utf-8 :ontology \"o n\" :protocol p :conversation-id 12 :reply-with .5 "
      ":in-reply-to -2.5e+10 :reply-by +20261212T183000000 "
      ":X-a (f (g) () \"s\" 20261212T183000000Z 1e5 +7 +x) :X-b #4\""s +
          "\x01\x02\x00\xff)"s,
      "(request-whenever :content \"\" :X-empty ((()) x) :X-sign -0)",
  };
  for (const auto& text : texts) {
    SCOPED_TRACE(text);
    expect_round_trip(parse_message(text));
  }
}

TEST(BitEfficient, TheExponentLetterTravelsAsOneCode) {
  // SC00069 has one digit code for the exponent: 1E5 comes back as 1e5,
  // the same number (PROTOCOL.md section 12).
  const Message m = parse_message("(inform :X-n 1E5)");
  const Message back = decode_bit_efficient(encode_bit_efficient(m));
  ASSERT_EQ(back.user_params.size(), 1u);
  EXPECT_EQ(back.user_params[0].second, Expression::number("1e5"));
}

TEST(BitEfficient, DoublesComeBackBitForBit) {
  std::mt19937_64 rng(20261218);
  const int count = test::random_count(2000);
  const double special[] = {-0.0,
                            0.0,
                            DBL_MAX,
                            -DBL_MAX,
                            DBL_MIN,
                            -DBL_MIN,
                            std::numeric_limits<double>::denorm_min(),
                            -std::numeric_limits<double>::denorm_min(),
                            std::bit_cast<double>(std::uint64_t{0x000fffffffffffff})};
  std::vector<double> values(std::begin(special), std::end(special));
  while (values.size() < static_cast<std::size_t>(count)) {
    const double d = std::bit_cast<double>(rng());
    if (std::isfinite(d)) values.push_back(d);
    values.push_back(std::bit_cast<double>(rng() & 0x800fffffffffffffull));  // subnormal
    values.push_back(std::uniform_real_distribution<double>(-10.0, 10.0)(rng));
  }
  for (const double d : values) {
    Message m;
    m.user_params.emplace_back("X-v", Expression::number(format_double(d)));
    m.content = "(v " + format_double(d) + ")";
    const Message back = decode_bit_efficient(encode_bit_efficient(m));
    ASSERT_EQ(back, m) << format_double(d);
    EXPECT_EQ(std::bit_cast<std::uint64_t>(parse_double(back.user_params[0].second.text)),
              std::bit_cast<std::uint64_t>(d))
        << format_double(d);
  }
}

TEST(BitEfficient, RandomStepsRoundTripThroughTheOntology) {
  std::mt19937_64 rng(7);
  const int count = test::random_count(200);
  for (int n = 0; n < count; ++n) {
    auto r = [&] {
      for (;;) {
        const double d = std::bit_cast<double>(rng());
        if (std::isfinite(d)) return d;
      }
    };
    ontology::Step step;
    step.k = static_cast<std::int64_t>(rng() % 100000);
    step.t = r();
    step.sent = r();
    step.robots.push_back({"leader", Pose{r(), r(), r()}, Twist{r(), r()}});
    ontology::Envelope e;
    e.sender.name = "leader";
    e.receivers = {AgentIdentifier{"f1", {}, {}, {}}};
    e.conversation_id = "formation-f1";
    e.reply_with = ontology::step_reply_with(step.k);
    const Message m = ontology::make_message(e, step);
    const auto back = ontology::decode_message(decode_bit_efficient(encode_bit_efficient(m)));
    EXPECT_EQ(std::get<ontology::Step>(back.content), step);
    EXPECT_EQ(back.envelope, e);
  }
}

TEST(BitEfficient, RefusesWhatTheStringCodecRefusesToWrite) {
  Message m;
  m.user_params.emplace_back("X-v", Expression::number("nan"));
  EXPECT_THROW(encode_bit_efficient(m), EncodeError);
  m.user_params[0].second = Expression::number("inf");
  EXPECT_THROW(encode_bit_efficient(m), EncodeError);
  m.user_params[0].second = Expression::word("two words");
  EXPECT_THROW(encode_bit_efficient(m), EncodeError);
  m.user_params[0] = {"not-x", Expression::word("w")};
  EXPECT_THROW(encode_bit_efficient(m), EncodeError);
  Message p;
  p.protocol = Expression::string("fipa-request");
  EXPECT_THROW(encode_bit_efficient(p), EncodeError);
  Message a;
  a.sender = AgentIdentifier{"1a", {}, {}, {}};
  std::string out = "kept";
  EXPECT_THROW(encode_bit_efficient(a, out), EncodeError);
  EXPECT_EQ(out, "kept");  // nothing appended
}

struct Malformed {
  const char* hex;
  std::size_t offset;
  const char* says;
};

TEST(BitEfficient, MalformedInputIsRefusedAtTheByteThatBreaksTheRule) {
  const Malformed cases[] = {
      {"", 0, "expected a message id 0xFA, found end of input"},
      {"28", 0, "expected a bit-efficient message id 0xFA, found 0x28"},
      {"fb 10 08 01", 0, "uses code tables, which are not supported"},
      {"fc 10 08 01", 0, "uses code tables"},
      {"fa 11 08 01", 1, "version 0x11 is not supported"},
      {"fa 10", 2, "expected a message type, found end of input"},
      {"fa 10 17 01", 2, "unknown message type 0x17"},
      {"fa 10 00 10 66 6f 6f 00 01", 3, "unknown performative 'foo'"},
      {"fa 10 08", 3, "expected a message parameter or the end 0x01, found end of input"},
      {"fa 10 08 0e", 3, "unknown message parameter code 0x0E"},
      {"fa 10 08 01 00", 4, "1 bytes after the end of the message"},
      {"fa 10 08 04 16 05 61 01", 4, "claims 5 bytes but only 2 follow"},
      {"fa 10 08 04 17 ff", 4, "length of the byte sequence of :content cut off"},
      {"fa 10 08 04 15 01 01", 4, "code tables are not supported"},
      {"fa 10 08 04 10 61 00 01", 4, "expected a string (0x14, 0x16, 0x17 or 0x19) for :content"},
      {"fa 10 08 04 14 22 61 22 01", 8, "expected the end byte 0x00 of the string"},
      {"fa 10 08 04 14 22 61", 5, "unterminated string of :content"},
      {"fa 10 08 0d 10 61", 4, "word for :conversation-id without its end byte 0x00"},
      {"fa 10 08 0d 11 01 01", 4, "code tables are not supported"},
      {"fa 10 08 0d 12 2b 00 01", 5, "digit code 0xB is not defined"},
      {"fa 10 08 0d 12 f0 01", 4, "the digits '.' are not a number"},
      {"fa 10 08 0d 12 05 01", 5, "digit code after the end code 0"},
      {"fa 10 08 0d 12 22", 4, "digits of a number without their end"},
      {"fa 10 08 0d 13 22 00 01", 4, "hexadecimal number (0x13)"},
      {"fa 10 08 0d 60", 5, "end of input inside the list opened at offset 4"},
      {"fa 10 08 0d 60 50 61 00 01", 5, "a token after the closing byte"},
      {"fa 10 08 0d 65 40 01", 4, "expected an expression for :conversation-id, found 0x65"},
      {"fa 10 08 0d 10 31 78 00 01", 5, "not a word: '1x'"},
      {"fa 10 08 0c 10 61 00 0c 10 61 00 01", 7, "message parameter 0x0C given twice"},
      {"fa 10 08 0c 10 31 00 01", 5, "expected a word for :protocol, found '1'"},
      {"fa 10 08 02 02 10 31 00 01 01", 6, "expected a word for :sender :name, found '1'"},
      {"fa 10 08 02 03", 4, "expected an agent-identifier (0x02) for :sender, found 0x03"},
      {"fa 10 08 02 02 10 61 00 07 01", 8, "unknown agent-identifier part 0x07"},
      {"fa 10 08 02 02 10 61 00 02 01 02 01 01 01", 10, ":addresses given twice"},
      {"fa 10 08 03 02 10 61 00 01", 9, "expected an agent-identifier or 0x01, found end of input"},
      {"fa 10 08 00 10 61 62 00 12 20 00 01", 4, "user-defined parameter name 'ab' must be X-"},
      {"fa 10 08 00 10 58 2d 61 00 60 40 00 10 78 2d 41 00 60 40 01", 11,
       "parameter ':x-A' given twice"},
      {"fa 10 08 06 20 31 37 23 23 29 41 11 11", 4, "DateTime of :reply-by cut off"},
      {"fa 10 08 06 20 31 37 23 23 29 41 11 11 11 01", 13, "the 18th digit code must be 0"},
      {"fa 10 08 06 20 31 37 23 23 29 41 11 1f 10 01", 12, "digit code 15 is not a digit"},
      {"fa 10 08 06 23 01", 4, "expected a DateTime (0x20..0x22, 0x24..0x26) for :reply-by"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.hex);
    try {
      decode_bit_efficient(from_hex(c.hex));
      ADD_FAILURE() << "decoded";
    } catch (const ParseError& e) {
      EXPECT_EQ(e.offset(), c.offset) << e.what();
      EXPECT_THAT(e.what(), HasSubstr(c.says));
      EXPECT_THAT(e.what(), HasSubstr("offset " + std::to_string(c.offset) + ": "));
    }
  }
}

TEST(BitEfficient, TheLimitsOfTheStringCodec) {
  // Nesting: the message is level 1, each list one more; the 32nd list is
  // level 33, over the limit of 32, at its own byte.
  std::string deep = from_hex("fa 10 08 0d") + std::string(40, '\x60');
  try {
    decode_bit_efficient(deep);
    ADD_FAILURE();
  } catch (const ParseError& e) {
    EXPECT_EQ(e.offset(), 4u + 31u) << e.what();
    EXPECT_THAT(e.what(), HasSubstr("nesting deeper than the limit of 32"));
  }
  // The same depth is accepted by both codecs.
  const std::string nested31 = "(inform :X-d " + std::string(31, '(') + std::string(31, ')') + ")";
  EXPECT_NO_THROW(parse_message(nested31));
  EXPECT_NO_THROW(decode_bit_efficient(encode_bit_efficient(parse_message(nested31))));
  const std::string nested32 = "(inform :X-d " + std::string(32, '(') + std::string(32, ')') + ")";
  EXPECT_THROW(parse_message(nested32), ParseError);
  Message m32;
  Expression e = Expression::list({});
  for (int i = 1; i < 32; ++i) e = Expression::list({e});
  m32.user_params.emplace_back("X-d", e);
  EXPECT_THROW(decode_bit_efficient(encode_bit_efficient(m32)), ParseError);

  // Size: over max_message_bytes is refused before anything is read.
  const std::string big(64 * 1024 + 1, '\xfa');
  try {
    decode_bit_efficient(big);
    ADD_FAILURE();
  } catch (const ParseError& e) {
    EXPECT_EQ(e.offset(), 64u * 1024u);
    EXPECT_THAT(e.what(), HasSubstr("over the limit of 65536 bytes"));
  }
  // A length that claims more than is there allocates nothing.
  EXPECT_THROW(decode_bit_efficient(from_hex("fa 10 08 04 19 ff ff ff ff")), ParseError);
}

TEST(BitEfficient, DecodeAnyTellsTheTwoFormsApartByTheFirstByte) {
  const std::string text = "(inform :content \"x\")";
  const Message m = parse_message(text);
  EXPECT_FALSE(is_bit_efficient(text));
  EXPECT_FALSE(is_bit_efficient(""));
  EXPECT_TRUE(is_bit_efficient(encode_bit_efficient(m)));
  EXPECT_EQ(decode_any(text), m);
  EXPECT_EQ(decode_any(encode_bit_efficient(m)), m);
  EXPECT_THROW(decode_any(" (inform"), ParseError);
}

}  // namespace
}  // namespace piconet::acl
