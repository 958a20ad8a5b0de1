#pragma once
// Checks shared by the formation laws' validate(): each throws
// std::invalid_argument with the message "<name> = <value>: <rule>", the
// value in shortest round-trip form (std::to_chars).

#include <charconv>
#include <cmath>
#include <stdexcept>
#include <string>
#include <string_view>

namespace piconet::formation::detail {

inline std::string format_number(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

[[noreturn]] inline void fail(std::string_view name, double value, std::string_view rule) {
  throw std::invalid_argument(std::string(name) + " = " + format_number(value) + ": " +
                              std::string(rule));
}

/// value > 0 and finite (NaN fails the first rule).
inline void require_positive(std::string_view name, double value) {
  if (!(value > 0.0)) fail(name, value, "must be > 0");
  if (!std::isfinite(value)) fail(name, value, "must be finite");
}

inline void require_finite(std::string_view name, double value) {
  if (!std::isfinite(value)) fail(name, value, "must be finite");
}

/// value >= 2d: the collision condition l > 2d of paper sections 2.1-2.2,
/// relaxed to equality because the paper's own experiments sit on it
/// (Eq. 47 and 49: l_d = 2, d = 1).
inline void require_at_least_two_d(std::string_view name, double value, double d) {
  if (!(value >= 2.0 * d)) fail(name, value, "must be >= 2d = " + format_number(2.0 * d));
  if (!std::isfinite(value)) fail(name, value, "must be finite");
}

}  // namespace piconet::formation::detail
