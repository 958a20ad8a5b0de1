#include "acl/expression.hpp"

#include <utility>

#include "acl/text.hpp"

namespace piconet::acl {

Expression Expression::word(std::string w) {
  Expression e;
  e.kind = Kind::kWord;
  e.text = std::move(w);
  return e;
}

Expression Expression::string(std::string s) {
  Expression e;
  e.kind = Kind::kString;
  e.text = std::move(s);
  return e;
}

Expression Expression::number(std::string n) {
  Expression e;
  e.kind = Kind::kNumber;
  e.text = std::move(n);
  return e;
}

Expression Expression::date_time(std::string d) {
  Expression e;
  e.kind = Kind::kDateTime;
  e.text = std::move(d);
  return e;
}

Expression Expression::list(std::vector<Expression> items) {
  Expression e;
  e.kind = Kind::kList;
  e.items = std::move(items);
  return e;
}

bool operator==(const Expression& a, const Expression& b) {
  return a.kind == b.kind && a.text == b.text && a.items == b.items;
}

namespace {

using text::is_delimiter;
using text::is_digit;

std::size_t count_digits(std::string_view s, std::size_t i) {
  std::size_t n = 0;
  while (i + n < s.size() && is_digit(s[i + n])) ++n;
  return n;
}

}  // namespace

bool is_number_token(std::string_view s) {
  std::size_t i = 0;
  if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
  const std::size_t int_digits = count_digits(s, i);
  i += int_digits;
  bool has_mantissa = int_digits > 0;
  if (i < s.size() && s[i] == '.') {
    ++i;
    const std::size_t frac_digits = count_digits(s, i);
    i += frac_digits;
    has_mantissa = int_digits > 0 || frac_digits > 0;
  }
  if (!has_mantissa) return false;
  if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
    const std::size_t exp_digits = count_digits(s, i);
    if (exp_digits == 0) return false;
    i += exp_digits;
  }
  return i == s.size();
}

bool is_date_time_token(std::string_view s) {
  std::size_t i = 0;
  if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
  if (count_digits(s, i) != 8) return false;
  i += 8;
  if (i >= s.size() || s[i] != 'T') return false;
  ++i;
  if (count_digits(s, i) != 9) return false;
  i += 9;
  if (i < s.size()) {
    const char c = s[i];
    if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z'))) return false;
    ++i;
  }
  return i == s.size();
}

std::size_t find_invalid_utf8(std::string_view text) {
  const auto* p = reinterpret_cast<const unsigned char*>(text.data());
  const std::size_t n = text.size();
  std::size_t i = 0;
  while (i < n) {
    const unsigned char c = p[i];
    if (c < 0x80) {
      ++i;
      continue;
    }
    std::size_t len = 0;
    unsigned char lo = 0x80, hi = 0xBF;  // allowed range of the second byte
    if (c >= 0xC2 && c <= 0xDF) {
      len = 2;
    } else if (c >= 0xE0 && c <= 0xEF) {
      len = 3;
      if (c == 0xE0) lo = 0xA0;  // no overlong
      if (c == 0xED) hi = 0x9F;  // no surrogates
    } else if (c >= 0xF0 && c <= 0xF4) {
      len = 4;
      if (c == 0xF0) lo = 0x90;  // no overlong
      if (c == 0xF4) hi = 0x8F;  // not above U+10FFFF
    } else {
      return i;
    }
    if (i + len > n) return i;
    if (p[i + 1] < lo || p[i + 1] > hi) return i;
    for (std::size_t k = 2; k < len; ++k) {
      if (p[i + k] < 0x80 || p[i + k] > 0xBF) return i;
    }
    i += len;
  }
  return std::string_view::npos;
}

AtomKind classify_atom(std::string_view s) {
  if (s.empty()) return AtomKind::kInvalid;
  const char c0 = s.front();
  if (is_digit(c0) || c0 == '+' || c0 == '-' || c0 == '.') {
    if (is_number_token(s)) return AtomKind::kNumber;
    if (is_date_time_token(s)) return AtomKind::kDateTime;
  }
  if (is_digit(c0) || c0 == '-' || c0 == '#' || c0 == '@' || c0 == '"') return AtomKind::kInvalid;
  for (const char c : s) {
    if (is_delimiter(static_cast<unsigned char>(c))) return AtomKind::kInvalid;
  }
  if (!is_valid_utf8(s)) return AtomKind::kInvalid;
  return AtomKind::kWord;
}

bool is_word_token(std::string_view token) { return classify_atom(token) == AtomKind::kWord; }

bool needs_byte_length_encoding(std::string_view s) {
  // No early exit: every message content passes here, and a loop without
  // branches on the data is several times faster on the usual answer (no).
  // The accumulator is a byte, not a bool: g++ -O3 then vectorises the loop
  // (16 bytes a step; with a bool it stays a byte at a time).
  unsigned char needs = 0;
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    needs |= static_cast<unsigned char>((c < 0x20) | (c >= 0x7f) | (c == '"') | (c == '\\'));
  }
  return needs != 0;
}

}  // namespace piconet::acl
