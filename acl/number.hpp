#pragma once
// Doubles as text on the wire: the shortest decimal form that reads back to
// the same bits (std::to_chars), read with std::from_chars. Only finite
// numbers travel: NaN and infinity are refused both ways.

#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>

namespace piconet::acl {

/// A double that can not be written (NaN, infinity) or text that is not one.
/// offset() is the byte of the text where reading failed (0 when writing).
class NumberError : public std::runtime_error {
 public:
  NumberError(std::size_t offset, const std::string& what);
  std::size_t offset() const noexcept { return offset_; }

 private:
  std::size_t offset_;
};

/// Longest text format_double can produce ("-2.2250738585072014e-308").
inline constexpr std::size_t kMaxDoubleChars = 32;

/// Shortest round-trip text of a finite double: "0.1", "-0", "5e-324",
/// "1.7976931348623157e+308". Throws NumberError for NaN and infinity.
std::string format_double(double value);
void append_double(double value, std::string& out);  ///< appends to out

/// Reads a whole text as a double: an optional sign, digits with an optional
/// '.' and fraction, an optional exponent (the forms format_double writes,
/// and any other decimal spelling of a finite double). Refuses empty or
/// malformed text, trailing bytes, hexadecimal, NaN, infinity and values
/// outside the range of a double, with the byte offset. Throws NumberError.
double parse_double(std::string_view text);

}  // namespace piconet::acl
