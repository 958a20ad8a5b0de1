// Round trip on randomised messages: parse_message(encode_message(m)) == m,
// and the encoding is a fixed point (encoding the parsed message again gives
// the same bytes). Fixed seed; the count and the seed come from --count=N
// and --seed=N or PICONET_RANDOM_COUNT and PICONET_RANDOM_SEED (random_count.hpp).
#include <gtest/gtest.h>

#include <cctype>
#include <cstdint>
#include <cstdlib>
#include <optional>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include "acl/codec.hpp"
#include "random_count.hpp"

namespace piconet::acl {
namespace {

class Generator {
 public:
  explicit Generator(std::uint64_t seed) : rng_(seed) {}

  int uniform(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng_); }
  bool chance(int percent) { return uniform(1, 100) <= percent; }

  std::string digits(int lo, int hi) {
    std::string s;
    const int n = uniform(lo, hi);
    for (int i = 0; i < n; ++i) s += static_cast<char>('0' + uniform(0, 9));
    return s;
  }

  std::string sign() {
    switch (uniform(0, 2)) {
      case 0:
        return "+";
      case 1:
        return "-";
      default:
        return "";
    }
  }

  /// Every production of Integer and Float.
  std::string number() {
    std::string s = sign();
    switch (uniform(0, 4)) {
      case 0:  // Integer
        return s + digits(1, 12);
      case 1:  // Digit+ . Digit*
        s += digits(1, 6) + "." + digits(0, 6);
        break;
      case 2:  // Digit* . Digit+
        s += digits(0, 6) + "." + digits(1, 6);
        break;
      case 3:  // Digit+ Exponent
        s += digits(1, 4);
        break;
      default:  // shortest round-trip double
        s += std::to_string(uniform(0, 1000000)) + "." + digits(1, 3);
        break;
    }
    if (chance(40) || s.back() == '.' || s.find('.') == std::string::npos) {
      if (chance(60) || s.find('.') == std::string::npos) {
        s += chance(50) ? "e" : "E";
        s += sign() + digits(1, 3);
      }
    }
    return s;
  }

  std::string date_time() {
    std::string s = sign() + digits(8, 8) + "T" + digits(9, 9);
    if (chance(50))
      s += static_cast<char>(chance(50) ? 'A' + uniform(0, 25) : 'a' + uniform(0, 25));
    return s;
  }

  /// A word: legal first byte, then any non-delimiter bytes including
  /// quotes, '#', '@', '-', digits and multi-byte UTF-8.
  std::string word() {
    static constexpr std::string_view kFirst = "abcXYZ:+.!$%&*/<=>?^_~'`[]{}|\\,;";
    static constexpr std::string_view kRest = "abcXYZ019-@#\":+.!?_\\/";
    static const char* const kUtf8[] = {"\xc3\xa9", "\xe2\x82\xac", "\xf0\x9f\x98\x80"};
    for (;;) {
      std::string s;
      s += kFirst[static_cast<std::size_t>(uniform(0, static_cast<int>(kFirst.size()) - 1))];
      const int n = uniform(0, 10);
      for (int i = 0; i < n; ++i) {
        if (chance(10)) {
          s += kUtf8[uniform(0, 2)];
        } else {
          s += kRest[static_cast<std::size_t>(uniform(0, static_cast<int>(kRest.size()) - 1))];
        }
      }
      if (is_word_token(s)) return s;  // "+5", ".5e1" read as numbers
    }
  }

  /// Arbitrary bytes, biased to the ones that matter to the encoder.
  std::string bytes(int max_len) {
    static constexpr char kSpecialBytes[] = "\"\\\0\n\r\t ()#\x7f\xff\xc3\xa9";
    static constexpr std::string_view kSpecial{kSpecialBytes, sizeof kSpecialBytes - 1};
    std::string s;
    const int n = uniform(0, max_len);
    for (int i = 0; i < n; ++i) {
      if (chance(25)) {
        s += kSpecial[static_cast<std::size_t>(uniform(0, static_cast<int>(kSpecial.size()) - 1))];
      } else if (chance(10)) {
        s += static_cast<char>(uniform(0, 255));
      } else {
        s += static_cast<char>(uniform(0x20, 0x7e));
      }
    }
    return s;
  }

  Expression string_expression() {
    Expression e = Expression::string(bytes(20));
    e.byte_length_encoded = chance(30);
    return e;
  }

  Expression expression(int depth) {
    switch (uniform(0, depth > 0 ? 4 : 3)) {
      case 0:
        return Expression::word(word());
      case 1:
        return string_expression();
      case 2:
        return Expression::number(number());
      case 3:
        return Expression::date_time(date_time());
      default: {
        std::vector<Expression> items;
        const int n = uniform(0, 4);
        for (int i = 0; i < n; ++i) items.push_back(expression(depth - 1));
        return Expression::list(std::move(items));
      }
    }
  }

  std::vector<UserParameter> user_params() {
    std::vector<UserParameter> out;
    const int n = chance(50) ? uniform(1, 3) : 0;
    for (int i = 0; i < n; ++i) {
      std::string name = std::string(chance(50) ? "X-" : "x-") + word();
      bool duplicate = false;
      for (const auto& p : out) {
        bool same = p.first.size() == name.size();
        for (std::size_t k = 0; k < name.size() && same; ++k) {
          same = std::tolower(static_cast<unsigned char>(p.first[k])) ==
                 std::tolower(static_cast<unsigned char>(name[k]));
        }
        duplicate = duplicate || same;
      }
      if (!duplicate) out.emplace_back(std::move(name), expression(2));
    }
    return out;
  }

  AgentIdentifier aid(int depth) {
    AgentIdentifier a;
    a.name = word();
    const int n_addresses = chance(50) ? uniform(1, 3) : 0;
    for (int i = 0; i < n_addresses; ++i) a.addresses.push_back(chance(70) ? word() : bytes(12));
    if (depth > 0 && chance(20)) {
      const int n = uniform(1, 2);
      for (int i = 0; i < n; ++i) a.resolvers.push_back(aid(depth - 1));
    }
    a.user_params = user_params();
    return a;
  }

  std::vector<AgentIdentifier> aids() {
    std::vector<AgentIdentifier> out;
    const int n = uniform(0, 3);
    for (int i = 0; i < n; ++i) out.push_back(aid(2));
    return out;
  }

  std::optional<Expression> maybe(int percent) {
    if (!chance(percent)) return std::nullopt;
    return expression(3);
  }

  Message message() {
    Message m;
    m.performative =
        static_cast<Performative>(uniform(0, static_cast<int>(Performative::kSubscribe)));
    if (chance(70)) m.sender = aid(2);
    m.receivers = aids();
    if (chance(30)) m.reply_to = aids();
    if (chance(80)) m.content = bytes(60);
    m.language = maybe(50);
    m.encoding = maybe(20);
    m.ontology = maybe(50);
    if (chance(40)) m.protocol = Expression::word(word());
    m.conversation_id = maybe(40);
    m.reply_with = maybe(40);
    m.in_reply_to = maybe(40);
    if (chance(30)) m.reply_by = Expression::date_time(date_time());
    m.user_params = user_params();
    return m;
  }

 private:
  std::mt19937_64 rng_;
};

TEST(CodecRoundTrip, RandomMessages) {
  Generator gen(test::random_seed(20261212));
  for (std::uint64_t i = 0; i < static_cast<std::uint64_t>(test::random_count(1000)); ++i) {
    const Message m = gen.message();
    const std::string wire = encode_message(m);
    Message back;
    try {
      back = parse_message(wire);
    } catch (const ParseError& e) {
      FAIL() << "message " << i << ": " << e.what() << "\n" << wire;
    }
    ASSERT_EQ(back, m) << "message " << i << ":\n" << wire;
    ASSERT_EQ(encode_message(back), wire) << "message " << i;
  }
}

TEST(CodecRoundTrip, RandomExpressions) {
  Generator gen(test::random_seed(20261212) + 1);
  for (std::uint64_t i = 0; i < static_cast<std::uint64_t>(test::random_count(1000)); ++i) {
    const Expression e = gen.expression(6);
    const std::string wire = encode_expression(e);
    ASSERT_EQ(parse_expression(wire), e) << "expression " << i << ":\n" << wire;
  }
}

}  // namespace
}  // namespace piconet::acl
