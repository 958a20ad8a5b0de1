#pragma once
// Small text helpers shared by the codecs (string and bit-efficient) and the
// representation agreement: ASCII case folding, the digit and delimiter
// classes, the quoting of a token in an error message and the encoders'
// error. Internal to acl/.

#include <cstddef>
#include <string>
#include <string_view>
#include <unordered_set>
#include <utility>

#include "acl/codec.hpp"

namespace piconet::acl::text {

/// ASCII lower case; every other byte unchanged.
constexpr char to_lower(char c) { return (c >= 'A' && c <= 'Z') ? static_cast<char>(c + 32) : c; }

/// An ASCII decimal digit.
constexpr bool is_digit(char c) { return c >= '0' && c <= '9'; }

/// A byte that ends a word or number of the string representation (FIPA
/// SC00070): white space, a control character or a parenthesis.
constexpr bool is_delimiter(unsigned char c) { return c <= 0x20 || c == '(' || c == ')'; }

/// ASCII case-insensitive equality (FIPA's parameter names and keywords).
inline bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (to_lower(a[i]) != to_lower(b[i])) return false;
  }
  return true;
}

/// A token for an error message: printable ASCII kept, the rest as \xNN, cut
/// to a readable length (40 bytes, then "...").
inline std::string quote(std::string_view s) {
  constexpr std::size_t kMax = 40;
  std::string out = "'";
  const std::size_t n = s.size() < kMax ? s.size() : kMax;
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
    } else {
      constexpr char kHex[] = "0123456789abcdef";
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 0xf];
    }
  }
  if (n < s.size()) out += "...";
  return out + "'";
}

/// The names of one parameter list's user parameters, compared without
/// regard to ASCII case (SC00070's parameter names are case-insensitive). A
/// hash set: a frame of thousands of user parameters is checked in linear
/// time (scanning the list for each name took ~70 ms for the 6000 that fit
/// in a 64 KiB frame).
class CaseFoldedNames {
 public:
  /// false when `name` is there already.
  bool insert(std::string_view name) {
    std::string folded(name);
    for (char& c : folded) c = to_lower(c);
    return names_.insert(std::move(folded)).second;
  }

 private:
  std::unordered_set<std::string> names_;
};

/// Throws EncodeError "WHAT = VALUE: RULE" (VALUE quoted as above): what
/// both encoders say of a value they cannot write.
[[noreturn]] inline void encode_fail(std::string_view what, std::string_view value,
                                     std::string_view rule) {
  throw EncodeError(std::string(what) + " = " + quote(value) + ": " + std::string(rule));
}

}  // namespace piconet::acl::text
