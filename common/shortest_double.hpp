#pragma once
// The shortest round-trip text of a double, exactly as std::to_chars(first,
// last, value) writes it (no format given: the shortest digits that read
// back as the same double, in fixed notation unless scientific is shorter),
// only faster: the traces write 17 numbers a row, and libstdc++'s to_chars
// was most of the time it took to write them.
//
// The digits come from the Dragonbox algorithm (Jeon 2020) as {fmt} builds
// it (libfmt-dev, fmt::detail::dragonbox::to_decimal); the notation rule is
// std::to_chars's: with n significant digits D and D x 10^e the value,
//   fixed:      n + e (e >= 0), n + 1 (-n < e < 0), 2 - e (e <= -n) characters;
//   scientific: n (+ 1 for the point when n > 1) + "e", sign and at least two
//               exponent digits;
// fixed when it is not longer. 0 is "0", -0 "-0"; infinities, NaN and the
// integers past 2^53 in fixed notation (std::to_chars writes their exact
// digits, not the shortest padded with zeros) go to std::to_chars itself.
// tests/common/shortest_double_test.cpp compares both on every power of two, on random bit patterns
// and on random values.

namespace piconet {

/// Longest text write_shortest() writes ("-2.2250738585072014e-308": 24).
inline constexpr int kShortestDoubleMaxChars = 24;

/// Writes the text of `value` at `out` (at least kShortestDoubleMaxChars
/// free) and returns the end of it.
char* write_shortest(char* out, double value);

/// The text of the integer `value` (as std::to_chars); `out` has at least 20
/// characters free.
char* write_integer(char* out, long value);

}  // namespace piconet
