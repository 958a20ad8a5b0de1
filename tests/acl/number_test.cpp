// Doubles as wire text: bit-identical round trip, shortest form, and typed
// refusals of NaN, infinity and malformed text with the byte offset.
#include "acl/number.hpp"
#include "random_count.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <bit>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <random>
#include <string>

namespace piconet::acl {
namespace {

using ::testing::HasSubstr;

using test::random_count;

std::uint64_t bits(double d) { return std::bit_cast<std::uint64_t>(d); }

void expect_round_trip(double d) {
  const std::string text = format_double(d);
  EXPECT_LE(text.size(), kMaxDoubleChars);
  EXPECT_EQ(bits(parse_double(text)), bits(d)) << text;
}

/// Significant decimal digits of a text such as "-1.25e-07" (leading zeros excluded).
int significant_digits(const std::string& text) {
  std::string digits;
  for (char c : text) {
    if (c == 'e' || c == 'E') break;
    if (c >= '0' && c <= '9') digits += c;
  }
  const auto first = digits.find_first_not_of('0');
  if (first == std::string::npos) return 1;
  const auto last = digits.find_last_not_of('0');
  return static_cast<int>(last - first + 1);
}

TEST(Number, RandomBitPatternsRoundTripBitIdentical) {
  std::mt19937_64 rng(42);
  const int count = random_count(20000);
  int finite = 0;
  for (int i = 0; i < count; ++i) {
    const double d = std::bit_cast<double>(rng());
    if (!std::isfinite(d)) continue;
    ++finite;
    expect_round_trip(d);
  }
  EXPECT_GT(finite, count * 9 / 10);
}

TEST(Number, TextIsShortest) {
  // Independent check with printf: with one significant digit fewer, the
  // nearest decimal no longer reads back to the same bits.
  std::mt19937_64 rng(7);
  for (int i = 0; i < 2000; ++i) {
    const double d = std::bit_cast<double>(rng());
    if (!std::isfinite(d)) continue;
    const std::string text = format_double(d);
    // Integers in plain form are written with all their digits (to_chars
    // picks plain over scientific when it is shorter): skip them.
    if (text.find_first_of(".e") == std::string::npos) continue;
    const int n = significant_digits(text);
    if (n <= 1) continue;
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*e", n - 2, d);  // n - 1 significant digits
    EXPECT_NE(bits(std::strtod(buf, nullptr)), bits(d)) << format_double(d) << " vs " << buf;
  }
}

TEST(Number, SpecialValues) {
  const double values[] = {0.0,
                           -0.0,
                           DBL_MAX,
                           -DBL_MAX,
                           DBL_MIN,
                           -DBL_MIN,
                           std::numeric_limits<double>::denorm_min(),
                           -std::numeric_limits<double>::denorm_min(),
                           std::nextafter(DBL_MIN, 0.0),  // largest subnormal
                           DBL_EPSILON,
                           1.0,
                           0.1,
                           1.0 / 3.0,
                           1e23,
                           9007199254740993.0,
                           std::numbers::pi};
  for (double d : values) expect_round_trip(d);
}

TEST(Number, RandomSubnormalsRoundTrip) {
  std::mt19937_64 rng(9);
  for (int i = 0; i < 2000; ++i) {
    const std::uint64_t mantissa = rng() & ((std::uint64_t{1} << 52) - 1);
    const std::uint64_t sign = (rng() & 1) << 63;
    const double d = std::bit_cast<double>(sign | mantissa);  // exponent field 0
    ASSERT_TRUE(d == 0.0 || std::fpclassify(d) == FP_SUBNORMAL);
    expect_round_trip(d);
  }
}

TEST(Number, NegativeZeroKeepsItsSign) {
  EXPECT_EQ(format_double(-0.0), "-0");
  EXPECT_EQ(format_double(0.0), "0");
  EXPECT_TRUE(std::signbit(parse_double("-0")));
  EXPECT_TRUE(std::signbit(parse_double("-0.0e5")));
  EXPECT_FALSE(std::signbit(parse_double("0")));
}

TEST(Number, ReadsOtherDecimalSpellings) {
  EXPECT_EQ(bits(parse_double("1.5E+2")), bits(150.0));
  EXPECT_EQ(bits(parse_double("0.000125")), bits(1.25e-4));
  EXPECT_EQ(bits(parse_double("12")), bits(12.0));
  EXPECT_EQ(bits(parse_double(".5")), bits(0.5));
  EXPECT_EQ(bits(parse_double("5.")), bits(5.0));
  EXPECT_EQ(bits(parse_double("+2.5e-1")), bits(0.25));  // SC00070 allows a '+' sign
  EXPECT_EQ(bits(parse_double("-.5")), bits(-0.5));
  EXPECT_EQ(bits(parse_double("2.50000000000000000000000000001")), bits(2.5));
}

TEST(Number, FormatRefusesNanAndInfinity) {
  try {
    (void)format_double(std::numeric_limits<double>::quiet_NaN());
    FAIL();
  } catch (const NumberError& e) {
    EXPECT_STREQ(e.what(), "cannot write NaN: only finite numbers travel");
  }
  try {
    (void)format_double(-std::numeric_limits<double>::infinity());
    FAIL();
  } catch (const NumberError& e) {
    EXPECT_STREQ(e.what(), "cannot write -infinity: only finite numbers travel");
  }
  std::string out = "x";
  EXPECT_THROW(append_double(std::numeric_limits<double>::infinity(), out), NumberError);
  EXPECT_EQ(out, "x");  // nothing appended
}

void expect_refused(std::string_view text, std::size_t offset, const std::string& message) {
  try {
    const double d = parse_double(text);
    ADD_FAILURE() << "parsed \"" << text << "\" as " << d;
  } catch (const NumberError& e) {
    EXPECT_EQ(e.offset(), offset) << text;
    EXPECT_EQ(std::string(e.what()), message);
  }
}

TEST(Number, ParseRefusesMalformedText) {
  expect_refused("", 0, "number \"\" at byte 0: expected a digit, got the end of the text");
  expect_refused("-", 1, "number \"-\" at byte 1: expected a digit, got the end of the text");
  expect_refused("1.5x", 3, "number \"1.5x\" at byte 3: unexpected 'x' after the number");
  expect_refused("1e", 2,
                 "number \"1e\" at byte 2: expected a digit of the exponent, got the end of the "
                 "text");
  expect_refused("1e+q", 3, "number \"1e+q\" at byte 3: expected a digit of the exponent, got 'q'");
  expect_refused(" 1", 0,
                 "number \" 1\" at byte 0: expected a digit, got ' ' (NaN, infinity and "
                 "hexadecimal are not numbers here)");
  expect_refused("+-1", 1,
                 "number \"+-1\" at byte 1: expected a digit, got '-' (NaN, infinity and "
                 "hexadecimal are not numbers here)");
  expect_refused("0x1p3", 1, "number \"0x1p3\" at byte 1: unexpected 'x' after the number");
  expect_refused(std::string_view("1\0", 2), 1,
                 "number \"1\\x00\" at byte 1: unexpected byte 0x00 after the number");
  expect_refused("1.2.3", 3, "number \"1.2.3\" at byte 3: unexpected '.' after the number");
}

TEST(Number, ParseRefusesNanAndInfinity) {
  const std::string why = " (NaN, infinity and hexadecimal are not numbers here)";
  expect_refused("nan", 0, "number \"nan\" at byte 0: expected a digit, got 'n'" + why);
  expect_refused("NaN", 0, "number \"NaN\" at byte 0: expected a digit, got 'N'" + why);
  expect_refused("inf", 0, "number \"inf\" at byte 0: expected a digit, got 'i'" + why);
  expect_refused("-infinity", 1, "number \"-infinity\" at byte 1: expected a digit, got 'i'" + why);
}

TEST(Number, ParseRefusesOutOfRange) {
  const std::string why = ": magnitude outside the range of a double (overflow or underflow)";
  expect_refused("1e309", 0, "number \"1e309\" at byte 0" + why);
  expect_refused("-2e308", 0, "number \"-2e308\" at byte 0" + why);
  expect_refused("1e-400", 0, "number \"1e-400\" at byte 0" + why);
  // The smallest subnormal is in range, and so is what rounds to it.
  EXPECT_EQ(parse_double("3e-324"), std::numeric_limits<double>::denorm_min());
}

TEST(Number, LongTextIsShortenedInTheMessage) {
  const std::string text = std::string(60, '1') + "z";
  try {
    (void)parse_double(text);
    FAIL();
  } catch (const NumberError& e) {
    EXPECT_EQ(e.offset(), 60u);
    EXPECT_THAT(e.what(), HasSubstr("...\" at byte 60: unexpected 'z' after the number"));
  }
}

}  // namespace
}  // namespace piconet::acl
