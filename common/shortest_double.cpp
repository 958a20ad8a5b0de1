#include "common/shortest_double.hpp"

#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>

#include <fmt/format.h>

namespace piconet {
namespace {

constexpr char kPairs[] =
    "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
    "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

constexpr std::uint64_t kPowers[] = {1ULL,
                                     10ULL,
                                     100ULL,
                                     1000ULL,
                                     10000ULL,
                                     100000ULL,
                                     1000000ULL,
                                     10000000ULL,
                                     100000000ULL,
                                     1000000000ULL,
                                     10000000000ULL,
                                     100000000000ULL,
                                     1000000000000ULL,
                                     10000000000000ULL,
                                     100000000000000ULL,
                                     1000000000000000ULL,
                                     10000000000000000ULL,
                                     100000000000000000ULL,
                                     1000000000000000000ULL,
                                     10000000000000000000ULL};

/// Number of decimal digits of n (1 for 0).
int digit_count(std::uint64_t n) {
  // bit_width * log10(2) (1233 / 4096) is the count or one more.
  const int guess = (std::bit_width(n) * 1233) >> 12;
  return n == 0 ? 1 : guess + 1 - (n < kPowers[guess] ? 1 : 0);
}

void put_pair(char* out, std::uint32_t pair) { std::memcpy(out, kPairs + 2 * pair, 2); }

/// The 8 digits of n < 10^8, zeros first, at out[0..8).
void write_eight(char* out, std::uint32_t n) {
  const std::uint32_t high = n / 10000;
  const std::uint32_t low = n % 10000;
  put_pair(out, high / 100);
  put_pair(out + 2, high % 100);
  put_pair(out + 4, low / 100);
  put_pair(out + 6, low % 100);
}

/// The `count` digits of n (< 10^count) at out[0..count).
void write_digits(char* out, std::uint64_t n, int count) {
  char* p = out + count;
  while (count > 8) {  // 8 digits at a time in 32-bit arithmetic
    const auto low = static_cast<std::uint32_t>(n % 100000000);
    n /= 100000000;
    p -= 8;
    count -= 8;
    write_eight(p, low);
  }
  auto m = static_cast<std::uint32_t>(n);
  while (m >= 100) {
    p -= 2;
    put_pair(p, m % 100);
    m /= 100;
  }
  if (m >= 10) {
    put_pair(p - 2, m);
  } else {
    p[-1] = static_cast<char>('0' + m);
  }
}

}  // namespace

char* write_integer(char* out, long value) {
  std::uint64_t n = static_cast<std::uint64_t>(value);
  if (value < 0) {
    *out++ = '-';
    n = 0 - n;
  }
  const int count = digit_count(n);
  write_digits(out, n, count);
  return out + count;
}

char* write_shortest(char* out, double value) {
  if (!std::isfinite(value)) {
    return std::to_chars(out, out + kShortestDoubleMaxChars, value).ptr;
  }
  if (std::signbit(value)) *out++ = '-';
  if (value == 0.0) {
    *out++ = '0';
    return out;
  }
  auto decimal = fmt::detail::dragonbox::to_decimal(std::fabs(value));
  std::uint64_t digits = decimal.significand;
  int e = decimal.exponent;
  while (digits % 10 == 0) {  // Dragonbox removes them already; cheap to be sure
    digits /= 10;
    ++e;
  }
  const int n = digit_count(digits);
  const int exp10 = e + n - 1;  // of the scientific form d.ddd x 10^exp10
  const int exp_abs = exp10 < 0 ? -exp10 : exp10;
  const int scientific = n + (n > 1 ? 1 : 0) + 2 + (exp_abs >= 100 ? 3 : 2);
  const int fixed = e >= 0 ? n + e : (n + e > 0 ? n + 1 : 2 - e);
  if (fixed <= scientific) {
    if (e > 0 && std::fabs(value) >= 0x1p53) {
      // An integer past 2^53: std::to_chars writes its exact digits, not
      // the shortest ones padded with zeros.
      return std::to_chars(out, out + kShortestDoubleMaxChars - 1, std::fabs(value)).ptr;
    }
    if (e >= 0) {
      write_digits(out, digits, n);
      std::memset(out + n, '0', static_cast<std::size_t>(e));
      return out + n + e;
    }
    if (n + e > 0) {
      const int whole = n + e;
      write_digits(out + 1, digits, n);  // then move the integer part left over the point
      for (int i = 0; i < whole; ++i) out[i] = out[i + 1];  // mostly 1 or 2 digits
      out[whole] = '.';
      return out + n + 1;
    }
    out[0] = '0';
    out[1] = '.';
    const int zeros = -(n + e);
    for (int i = 0; i < zeros; ++i) out[2 + i] = '0';  // mostly a few
    write_digits(out + 2 + zeros, digits, n);
    return out + 2 + zeros + n;
  }
  write_digits(out + 1, digits, n);
  out[0] = out[1];
  if (n > 1) {
    out[1] = '.';
    out += n + 1;
  } else {
    out += 1;
  }
  *out++ = 'e';
  *out++ = exp10 < 0 ? '-' : '+';
  if (exp_abs >= 100) {
    *out++ = static_cast<char>('0' + exp_abs / 100);
    std::memcpy(out, kPairs + 2 * (exp_abs % 100), 2);
  } else {
    std::memcpy(out, kPairs + 2 * exp_abs, 2);
  }
  return out + 2;
}

}  // namespace piconet
