// Lexical rules of SC00070: which tokens are numbers, DateTimes and words.
#include "acl/expression.hpp"

#include <gtest/gtest.h>

#include <string>

namespace piconet::acl {
namespace {

TEST(NumberToken, AcceptsEveryFormOfTheGrammar) {
  for (const char* s :
       {"0",    "7",    "-12",  "+12",     "007",  "1.5",  "-1.5",
        "+1.5", "1.",   "-1.",  ".5",      "-.5",  "+.5",  "1e5",
        "1E5",  "1e+5", "1e-5", "-1.5e-3", ".5e3", "5.E2", "123456789012345678901234567890"}) {
    EXPECT_TRUE(is_number_token(s)) << s;
    EXPECT_EQ(classify_atom(s), AtomKind::kNumber) << s;
  }
}

TEST(NumberToken, RefusesWhatTheGrammarDoesNot) {
  for (const char* s : {"", "-", "+", ".", "-.", "1e", "1e+", "e5", ".e5", "1.2.3", "0x1F", "1_000",
                        "1,5", "--1", "+-1", "1e5.0", "inf", "nan", "1f"}) {
    EXPECT_FALSE(is_number_token(s)) << s;
  }
}

TEST(DateTimeToken, AcceptsSignAndTypeDesignator) {
  for (const char* s : {"20261212T183000000", "20261212T183000000Z", "+20261212T183000000a",
                        "-00010101T000000000"}) {
    EXPECT_TRUE(is_date_time_token(s)) << s;
    EXPECT_EQ(classify_atom(s), AtomKind::kDateTime) << s;
  }
  for (const char* s :
       {"20261212T18300000", "20261212T1830000000", "2026121T183000000", "20261212t183000000",
        "20261212T183000000ZZ", "20261212T183000000+", "2026-12-12T18:30:00"}) {
    EXPECT_FALSE(is_date_time_token(s)) << s;
  }
}

TEST(WordToken, FirstByteRules) {
  for (const char* s : {"inform", "fipa-sl", ":k", "a#b", "a-", "a@b", "x\"y", "+x", ".x",
                        "leader@host:1099/JADE", "\x7f", "caf\xc3\xa9"}) {
    EXPECT_TRUE(is_word_token(s)) << s;
  }
  // Words may not start with '#', a digit, '-' or '@' (SC00070), nor with '"'
  // (that starts a string literal); they hold no byte 0x00-0x20, '(' or ')'.
  for (const char* s :
       {"", "#a", "1a", "-a", "@a", "\"a", "a b", "a(b", "a)b", "a\tb", "+5", ".5"}) {
    EXPECT_FALSE(is_word_token(s)) << s;
  }
  EXPECT_FALSE(is_word_token(std::string("a\0b", 3)));
}

TEST(Utf8, FindsTheFirstInvalidByte) {
  EXPECT_EQ(find_invalid_utf8("plain"), std::string_view::npos);
  EXPECT_EQ(find_invalid_utf8("\xe2\x82\xac \xf0\x9f\x98\x80"), std::string_view::npos);
  EXPECT_EQ(find_invalid_utf8("ab\xff"), 2u);
  EXPECT_EQ(find_invalid_utf8("a\xc0\xaf"), 1u);         // overlong '/'
  EXPECT_EQ(find_invalid_utf8("\xe0\x80\xaf"), 0u);      // overlong, 3 bytes
  EXPECT_EQ(find_invalid_utf8("xy\xed\xa0\x80"), 2u);    // surrogate U+D800
  EXPECT_EQ(find_invalid_utf8("\xf4\x90\x80\x80"), 0u);  // above U+10FFFF
  EXPECT_EQ(find_invalid_utf8("abc\xe2\x82"), 3u);       // truncated
  EXPECT_EQ(find_invalid_utf8("\xc3\x28"), 0u);          // bad continuation
}

TEST(ByteLengthEncoding, NeededForQuotesBackslashControlAndNonAscii) {
  EXPECT_FALSE(needs_byte_length_encoding("(step :k 12 :t 0.12)"));
  EXPECT_FALSE(needs_byte_length_encoding(""));
  for (const std::string& s :
       {std::string("a\"b"), std::string("a\\b"), std::string("a\nb"), std::string("a\0b", 3),
        std::string("\x7f"), std::string("\xc3\xa9")}) {
    EXPECT_TRUE(needs_byte_length_encoding(s)) << s;
  }
}

TEST(ExpressionEquality, IgnoresHowAStringWasWritten) {
  Expression quoted = Expression::string("abc");
  Expression counted = Expression::string("abc");
  counted.byte_length_encoded = true;
  EXPECT_EQ(quoted, counted);
  EXPECT_NE(Expression::string("abc"), Expression::word("abc"));
  EXPECT_NE(Expression::number("1.0"), Expression::number("1.00"));
  EXPECT_NE(Expression::list({Expression::word("a")}), Expression::list({}));
}

}  // namespace
}  // namespace piconet::acl
