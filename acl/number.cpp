#include "acl/number.hpp"

#include <charconv>
#include <cmath>
#include <system_error>

#include "acl/text.hpp"
#include "common/shortest_double.hpp"

namespace piconet::acl {
namespace {

using text::is_digit;

std::string quoted(std::string_view text) {
  constexpr std::size_t kShown = 40;
  std::string q = "\"";
  for (char c : text.substr(0, kShown)) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u >= 0x7f || c == '"' || c == '\\') {
      constexpr char kHex[] = "0123456789abcdef";
      q += "\\x";
      q += kHex[u >> 4];
      q += kHex[u & 0xf];
    } else {
      q += c;
    }
  }
  if (text.size() > kShown) q += "...";
  return q + "\"";
}

std::string describe(char c) {
  const auto u = static_cast<unsigned char>(c);
  if (u >= 0x20 && u < 0x7f) return std::string("'") + c + "'";
  constexpr char kHex[] = "0123456789abcdef";
  return std::string("byte 0x") + kHex[u >> 4] + kHex[u & 0xf];
}

[[noreturn]] void refuse(std::string_view text, std::size_t offset, const std::string& why) {
  throw NumberError(offset,
                    "number " + quoted(text) + " at byte " + std::to_string(offset) + ": " + why);
}

// Checks the decimal grammar  [+-]? digits ( . digits* )? ( [eE] [+-]? digits )?
// (also "-? . digits"), so that from_chars never sees "inf", "nan" or hex and
// every refusal names the byte that broke it.
void check_grammar(std::string_view s) {
  std::size_t i = 0;
  if (i < s.size() && (s[i] == '-' || s[i] == '+')) ++i;
  const std::size_t int_start = i;
  while (i < s.size() && is_digit(s[i])) ++i;
  std::size_t digits = i - int_start;
  if (i < s.size() && s[i] == '.') {
    ++i;
    const std::size_t frac_start = i;
    while (i < s.size() && is_digit(s[i])) ++i;
    digits += i - frac_start;
  }
  if (digits == 0) {
    if (i == s.size()) refuse(s, i, "expected a digit, got the end of the text");
    refuse(s, i,
           "expected a digit, got " + describe(s[i]) +
               " (NaN, infinity and hexadecimal are not numbers here)");
  }
  if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
    const std::size_t exp_start = i;
    while (i < s.size() && is_digit(s[i])) ++i;
    if (i == exp_start) {
      refuse(s, i,
             i == s.size() ? "expected a digit of the exponent, got the end of the text"
                           : "expected a digit of the exponent, got " + describe(s[i]));
    }
  }
  if (i != s.size()) refuse(s, i, "unexpected " + describe(s[i]) + " after the number");
}

}  // namespace

NumberError::NumberError(std::size_t offset, const std::string& what)
    : std::runtime_error(what), offset_(offset) {}

void append_double(double value, std::string& out) {
  if (std::isnan(value)) throw NumberError(0, "cannot write NaN: only finite numbers travel");
  if (std::isinf(value)) {
    throw NumberError(0, std::string("cannot write ") + (value > 0 ? "+" : "-") +
                             "infinity: only finite numbers travel");
  }
  // std::to_chars's text, from the traces' faster writer (the same
  // characters: common/shortest_double.hpp and its tests).
  static_assert(kMaxDoubleChars >= kShortestDoubleMaxChars);
  char buf[kMaxDoubleChars];
  out.append(buf, write_shortest(buf, value));
}

std::string format_double(double value) {
  std::string s;
  append_double(value, s);
  return s;
}

double parse_double(std::string_view text) {
  check_grammar(text);
  // from_chars takes no '+' sign; SC00070 numbers may have one.
  const std::size_t skip = (!text.empty() && text.front() == '+') ? 1 : 0;
  double value = 0.0;
  const auto [end, ec] = std::from_chars(text.data() + skip, text.data() + text.size(), value);
  if (ec == std::errc::result_out_of_range) {
    refuse(text, 0, "magnitude outside the range of a double (overflow or underflow)");
  }
  if (ec != std::errc() || end != text.data() + text.size()) {
    refuse(text, static_cast<std::size_t>(end - text.data()), "not a decimal number");
  }
  return value;
}

}  // namespace piconet::acl
