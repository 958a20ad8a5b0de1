#include "common/shortest_double.hpp"

#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <string_view>

#include <gtest/gtest.h>

#include "property_test_support.hpp"

namespace piconet {
namespace {

std::string reference(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

std::string shortest(double value) {
  char buffer[kShortestDoubleMaxChars + 8];
  char* end = write_shortest(buffer, value);
  EXPECT_LE(end - buffer, kShortestDoubleMaxChars) << reference(value);
  return std::string(buffer, end);
}

/// Counts the values whose text differs from std::to_chars' (and reports the
/// first few); also checks the text reads back as the same double.
class Agreement {
 public:
  void check(double value) {
    const std::string ours = shortest(value);
    const std::string theirs = reference(value);
    if (ours != theirs && ++mismatches_ <= 10) {
      ADD_FAILURE() << "bits " << std::bit_cast<std::uint64_t>(value) << ": to_chars " << theirs
                    << ", write_shortest " << ours;
    }
    if (std::isfinite(value)) {
      double back = 0.0;
      std::from_chars(ours.data(), ours.data() + ours.size(), back);
      EXPECT_EQ(std::bit_cast<std::uint64_t>(back), std::bit_cast<std::uint64_t>(value)) << ours;
    }
  }
  int mismatches() const { return mismatches_; }

 private:
  int mismatches_ = 0;
};

TEST(ShortestDouble, SpecialValuesAsToChars) {
  Agreement a;
  for (const double v : {0.0,
                         -0.0,
                         1.0,
                         -1.0,
                         0.1,
                         0.5,
                         2.5,
                         10.0,
                         100.0,
                         1e4,
                         1e5,
                         1e15,
                         1e16,
                         1e17,
                         1e21,
                         1e22,
                         1e23,
                         1e-4,
                         1e-5,
                         1.5e-5,
                         0.0001234,
                         123456789012345678.0,
                         5e-324,
                         2.2250738585072014e-308,
                         std::numeric_limits<double>::max(),
                         std::numeric_limits<double>::lowest(),
                         std::numeric_limits<double>::min(),
                         std::numeric_limits<double>::denorm_min(),
                         std::numeric_limits<double>::infinity(),
                         -std::numeric_limits<double>::infinity(),
                         std::numeric_limits<double>::quiet_NaN(),
                         0.3,
                         1.0 / 3.0,
                         2.0 / 3.0,
                         9007199254740993.0}) {
    a.check(v);
    a.check(-v);
  }
  EXPECT_EQ(shortest(0.0), "0");
  EXPECT_EQ(shortest(-0.0), "-0");
  EXPECT_EQ(shortest(0.1), "0.1");
  EXPECT_EQ(shortest(1e-5), "1e-05");
  EXPECT_EQ(a.mismatches(), 0);
}

TEST(ShortestDouble, EveryPowerOfTwoAndItsNeighboursAsToChars) {
  // Significand 0 is Dragonbox's shorter-interval case, the one that rounds
  // differently; its neighbours and the largest significand of each binade too.
  Agreement a;
  for (std::uint64_t exponent = 0; exponent < 2047; ++exponent) {
    for (const std::uint64_t significand :
         {std::uint64_t{0}, std::uint64_t{1}, (std::uint64_t{1} << 52) - 1}) {
      const std::uint64_t bits = exponent << 52 | significand;
      a.check(std::bit_cast<double>(bits));
      a.check(-std::bit_cast<double>(bits));
    }
  }
  EXPECT_EQ(a.mismatches(), 0);
}

TEST(ShortestDouble, RandomBitPatternsAsToChars) {
  std::mt19937_64 rng(13);
  Agreement a;
  for (int i = 0; i < test::cases(200000); ++i) a.check(std::bit_cast<double>(rng()));
  EXPECT_EQ(a.mismatches(), 0);
}

TEST(ShortestDouble, TraceLikeValuesAsToChars) {
  // What traces hold: poses and errors of a few metres, angles, times k dt,
  // errors that decay to 1e-300 and below, integers.
  std::mt19937_64 rng(44);
  std::uniform_real_distribution<double> metres(-20.0, 20.0);
  std::uniform_real_distribution<double> decade(-320.0, 20.0);
  Agreement a;
  const int n = test::cases(200000);
  for (int i = 0; i < n; ++i) {
    a.check(metres(rng));
    a.check(std::pow(10.0, decade(rng)));
    a.check(static_cast<double>(i) * 0.01);
    a.check(static_cast<double>(i) * 0.0005);
    a.check(static_cast<double>(i));
  }
  EXPECT_EQ(a.mismatches(), 0);
}

TEST(ShortestDouble, IntegersAsToChars) {
  int mismatches = 0;
  const auto check = [&](long v) {
    char ours[24];
    char theirs[24];
    const std::string_view a(ours, static_cast<std::size_t>(write_integer(ours, v) - ours));
    const std::string_view b(
        theirs, static_cast<std::size_t>(std::to_chars(theirs, theirs + 24, v).ptr - theirs));
    if (a != b && ++mismatches <= 10) ADD_FAILURE() << v << ": " << a << " against " << b;
  };
  for (const long v : {0L, 1L, -1L, 9L, 10L, 99L, 100L, 12345L, -50265L,
                       std::numeric_limits<long>::max(), std::numeric_limits<long>::min()}) {
    check(v);
  }
  // Either side of every power of ten (each digit count, and each place
  // where the 8-digit blocks begin).
  long p = 1;
  for (int digits = 1; digits <= 19; ++digits) {  // p = 10^(digits - 1), up to 10^18
    for (long d = -2; d <= 2; ++d) {
      check(p + d);
      check(-(p + d));
      check(9 * p + d);
    }
    if (digits < 19) p *= 10;
  }
  // The 8-digit blocks: every digit in every place, through a stride prime to
  // 10 over [0, 10^8), and random values of every length.
  for (long v = 0; v < 100'000'000L; v += 9973) check(v);
  std::mt19937_64 rng(71);
  for (int i = 0; i < test::cases(200000); ++i) {
    const auto bits = rng();
    check(static_cast<long>(bits >> (bits % 64)));
  }
  EXPECT_EQ(mismatches, 0);
}

}  // namespace
}  // namespace piconet
