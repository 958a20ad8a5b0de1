#pragma once
// Checks of the formation targets' validate(), beside the gain checks of
// common/validation.hpp: each throws std::invalid_argument with the message
// "<name> = <value>: <rule>" (value in shortest round-trip form).

#include <cmath>
#include <stdexcept>
#include <string>
#include <string_view>

#include "common/validation.hpp"

namespace piconet::formation::detail {

[[noreturn]] inline void fail(std::string_view name, double value, std::string_view rule) {
  throw std::invalid_argument(std::string(name) + " = " + format_double(value) + ": " +
                              std::string(rule));
}

inline void require_finite(std::string_view name, double value) {
  if (!std::isfinite(value)) fail(name, value, "must be finite");
}

/// value >= 2d: the collision condition l > 2d of paper sections 2.1-2.2,
/// relaxed to equality because the paper's own experiments sit on it
/// (Eq. 47 and 49: l_d = 2, d = 1). Every desired separation obeys it: the
/// targets' and the schedule's ("l_d = 1.5: must be >= 2 d = 2 (collision
/// limit of paper section 2)").
inline void require_at_least_two_d(std::string_view name, double value, double d) {
  if (!(value >= 2.0 * d)) {
    fail(name, value,
         "must be >= 2 d = " + format_double(2.0 * d) + " (collision limit of paper section 2)");
  }
  require_finite(name, value);
}

}  // namespace piconet::formation::detail
